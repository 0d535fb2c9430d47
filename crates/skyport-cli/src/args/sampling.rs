//! How next-event estimation samples the dome: `--dome-sampling`, `--portal-weight` and
//! `--portal-pick`, and which random numbers the samples draw: `--sampler`; the same in every
//! command. `bench` and `demo` compare several strategies
//! (a comma-separated list); `render` and `reference` take one (see [`one_strategy`]).

use anyhow::{bail, Result};
use clap::Args;
use skyport::experiment::RunSettings;
use skyport::integrator::dome_sampling::DEFAULT_PORTAL_WEIGHT;
use skyport::integrator::{DomeStrategy, PortalPick};
use skyport::sampler::SamplerKind;
use skyport::scene::Scene;

/// The dome sampling options.
#[derive(Args, Debug)]
pub struct SamplingArgs {
    /// How next-event estimation samples the dome, comma-separated: dome, portal-area,
    /// portal-solid-angle, portal-masked, mix or auto.
    #[arg(long, value_name = "STRATEGY", value_delimiter = ',', value_parser = parse_strategy)]
    pub dome_sampling: Vec<DomeStrategy>,
    /// Probability of portal sampling in `mix` (default: the scene's portal_weight, else the
    /// measured default).
    #[arg(long)]
    pub portal_weight: Option<f32>,
    /// How to pick among several portals: uniform, solid-angle or radiance (solid angle
    /// times the dome radiance seen through the portal).
    #[arg(long, default_value = "radiance", value_parser = parse_pick)]
    pub portal_pick: PortalPick,
    /// Random numbers of the samples: independent or sobol (Owen-scrambled Sobol, one
    /// dimension group per decision) (default: the scene's sampler, else independent).
    #[arg(long, value_parser = parse_sampler)]
    pub sampler: Option<SamplerKind>,
}

/// `--dome-sampling` of a command that renders with one strategy: one name, not a list, and
/// that command's `help`. For `#[command(mut_arg("dome_sampling", |a| one_strategy(a, ...)))]`.
pub fn one_strategy(arg: clap::Arg, help: &'static str) -> clap::Arg {
    arg.value_delimiter(None).action(clap::ArgAction::Set).help(help)
}

impl SamplingArgs {
    /// The strategies given, checked against the scene (a portal strategy needs portals) and
    /// without repeats; `default` when none is given.
    pub fn strategies(&self, scene: &Scene, default: impl FnOnce() -> Vec<DomeStrategy>) -> Result<Vec<DomeStrategy>> {
        if self.dome_sampling.is_empty() {
            return Ok(default());
        }
        let mut out = Vec::new();
        for &s in &self.dome_sampling {
            if s.uses_portals() && scene.portals.is_empty() {
                bail!("--dome-sampling {} samples portals, but the scene has none (use dome, or add --portal)", s.name());
            }
            if !out.contains(&s) {
                out.push(s);
            }
        }
        Ok(out)
    }

    /// The portal weight of `mix`: `--portal-weight`, else the scene's `portal_weight`, else
    /// [`DEFAULT_PORTAL_WEIGHT`]; in [0, 1].
    pub fn portal_weight(&self, scene: &Scene) -> Result<f32> {
        let given = self.portal_weight.map(|w| (w, "--portal-weight"));
        let Some((w, from)) = given.or(scene.settings.portal_weight.map(|w| (w, "the scene's portal_weight"))) else {
            return Ok(DEFAULT_PORTAL_WEIGHT);
        };
        if !(0.0..=1.0).contains(&w) {
            bail!("{from} {w} is outside [0, 1]");
        }
        Ok(w)
    }

    /// The sampler: `--sampler`, else the scene's, else independent.
    pub fn sampler(&self, scene: &Scene) -> SamplerKind {
        self.sampler.or(scene.settings.sampler).unwrap_or_default()
    }

    /// The settings of renders of `scene` with these options.
    pub fn run_settings(&self, scene: &Scene, spp: u32, seed: u64, threads: usize) -> Result<RunSettings> {
        let (pick, sampler) = (self.portal_pick, self.sampler(scene));
        Ok(RunSettings { spp, seed, threads, pick, portal_weight: self.portal_weight(scene)?, sampler })
    }
}

/// Parses a `--dome-sampling` name.
pub fn parse_strategy(s: &str) -> Result<DomeStrategy, String> {
    DomeStrategy::from_name(s.trim()).ok_or_else(|| {
        let names: Vec<_> = DomeStrategy::ALL.iter().map(|s| s.name()).collect();
        format!("unknown dome sampling '{s}' (one of: {})", names.join(", "))
    })
}

/// Parses a `--sampler` name.
pub fn parse_sampler(s: &str) -> Result<SamplerKind, String> {
    let names: Vec<&str> = SamplerKind::ALL.iter().map(|k| k.name()).collect();
    SamplerKind::from_name(s.trim()).ok_or_else(|| format!("unknown sampler '{s}' (one of: {})", names.join(", ")))
}

/// Parses a `--portal-pick` name.
pub fn parse_pick(s: &str) -> Result<PortalPick, String> {
    let names: Vec<&str> = PortalPick::ALL.iter().map(|p| p.name()).collect();
    PortalPick::from_name(s).ok_or_else(|| format!("unknown portal pick '{s}' (one of: {})", names.join(", ")))
}
