//! How next-event estimation samples the dome: `--dome-sampling`, `--portal-weight` and
//! `--portal-pick`, which random numbers the samples draw: `--sampler`, and path guiding of
//! the bounces: `--guiding`, `--guiding-rounds`; the same in every command. `bench` compares
//! several strategies, samplers and guiding settings, `demo` several strategies (each a
//! comma-separated list); `render` and `reference` take one of each (see [`one_strategy`],
//! [`one_value`]).

use anyhow::{bail, Result};
use clap::Args;
use skyport::experiment::RunSettings;
use skyport::integrator::dome_sampling::DEFAULT_PORTAL_WEIGHT;
use skyport::integrator::guiding::Guiding;
use skyport::integrator::{DomeStrategy, PortalPick};
use skyport::sampler::SamplerKind;
use skyport::scene::Scene;

/// The dome sampling options.
#[derive(Args, Debug)]
pub struct SamplingArgs {
    /// How next-event estimation samples the dome, comma-separated: dome, portal-area,
    /// portal-solid-angle, portal-masked, learned, mix or auto.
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
    /// dimension group per decision) (default: the scene's sampler, else sobol).
    #[arg(long, value_delimiter = ',', value_parser = parse_sampler)]
    pub sampler: Vec<SamplerKind>,
    /// Path guiding of the bounces: off or on (an SD-tree trained before the image, sampled
    /// 50/50 with the BSDF at diffuse and rough vertices) (default: off).
    #[arg(long, value_delimiter = ',', value_parser = parse_guiding)]
    pub guiding: Vec<Guiding>,
    /// Training rounds of the guide and of the learned dome of `learned` and `auto` (round r
    /// renders 2^r spp; default: as many as keep training within a quarter of the render's
    /// samples, 1 to 6).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=10))]
    pub guiding_rounds: Option<u32>,
    /// Whether `auto` looks for the openings of a scene that has no portals (as `skyport
    /// portals` does, a fixed seed) and offers its pilot portals over them: on or off.
    #[arg(long, value_name = "on|off", default_value = "on", action = clap::ArgAction::Set, value_parser = parse_on_off)]
    pub find_portals: bool,
}

/// `--dome-sampling` of a command that renders with one strategy: one name, not a list, and
/// that command's `help`. For `#[command(mut_arg("dome_sampling", |a| one_strategy(a, ...)))]`.
pub fn one_strategy(arg: clap::Arg, help: &'static str) -> clap::Arg {
    one_value(arg).help(help)
}

/// An option of [`SamplingArgs`] that takes a list in `bench` and one value elsewhere. For
/// `#[command(mut_arg("sampler", one_value), mut_arg("guiding", one_value))]`.
pub fn one_value(arg: clap::Arg) -> clap::Arg {
    arg.value_delimiter(None).action(clap::ArgAction::Set)
}

impl SamplingArgs {
    /// The strategies given, checked against the scene (a strategy of portals alone needs
    /// portals) and without repeats; `default` when none is given.
    pub fn strategies(&self, scene: &Scene, default: impl FnOnce() -> Vec<DomeStrategy>) -> Result<Vec<DomeStrategy>> {
        if self.dome_sampling.is_empty() {
            return Ok(default());
        }
        let mut out = Vec::new();
        for &s in &self.dome_sampling {
            if s.needs_portals() && scene.portals.is_empty() {
                bail!("--dome-sampling {} samples portals, but the scene has none (use dome, learned or auto, or add --portal)", s.name());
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

    /// The samplers: `--sampler` (without repeats), else the scene's, else Sobol.
    pub fn samplers(&self, scene: &Scene) -> Vec<SamplerKind> {
        match self.sampler.is_empty() {
            true => vec![scene.settings.sampler.unwrap_or_default()],
            false => without_repeats(&self.sampler),
        }
    }

    /// The guiding settings: `--guiding` (without repeats), else off.
    pub fn guidings(&self) -> Vec<Guiding> {
        on_off(&self.guiding)
    }

    /// The settings of renders of `scene` with these options (the first sampler and guiding
    /// setting given).
    pub fn run_settings(&self, scene: &Scene, spp: u32, seed: u64, threads: usize) -> Result<RunSettings> {
        let (pick, sampler, guiding) = (self.portal_pick, self.samplers(scene)[0], self.guidings()[0]);
        let portal_weight = self.portal_weight(scene)?;
        Ok(RunSettings { spp, seed, threads, pick, portal_weight, sampler, guiding, guiding_rounds: self.guiding_rounds, find_portals: self.find_portals })
    }
}

/// The settings given, without repeats, else off.
fn on_off(given: &[Guiding]) -> Vec<Guiding> {
    match given.is_empty() {
        true => vec![Guiding::Off],
        false => without_repeats(given),
    }
}

fn without_repeats<T: Copy + PartialEq>(values: &[T]) -> Vec<T> {
    let mut out = Vec::new();
    for &v in values {
        if !out.contains(&v) {
            out.push(v);
        }
    }
    out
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

/// Parses a `--guiding` setting.
pub fn parse_guiding(s: &str) -> Result<Guiding, String> {
    Guiding::from_name(s.trim()).ok_or_else(|| format!("unknown guiding '{s}' (off or on)"))
}

/// Parses a `--portal-pick` name.
pub fn parse_pick(s: &str) -> Result<PortalPick, String> {
    let names: Vec<&str> = PortalPick::ALL.iter().map(|p| p.name()).collect();
    PortalPick::from_name(s).ok_or_else(|| format!("unknown portal pick '{s}' (one of: {})", names.join(", ")))
}

/// Parses `on` or `off`.
fn parse_on_off(text: &str) -> Result<bool, String> {
    match text.trim().to_ascii_lowercase().as_str() {
        "on" => Ok(true),
        "off" => Ok(false),
        other => Err(format!("'{other}': expected on or off")),
    }
}
