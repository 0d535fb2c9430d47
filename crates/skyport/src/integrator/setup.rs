//! Setting up the integrator: render options plus a scene give a ready [`PathIntegrator`],
//! its dome sampling strategy built over the scene's portals, its learned dome trained
//! ([`guiding::train`]) where the strategy has one and, for [`DomeStrategy::Auto`], its
//! mixture chosen by the pilot pass ([`mixture_tuning::tune`]).
//!
//! `auto` probes while it trains: after [`PROBE_ROUNDS`] rounds of the learned dome's
//! training (3 spp) it runs the pilot with that guide, and where the pilot gives it no weight
//! training stops there and auto keeps that choice (the full training would be wasted:
//! measured without the probe, 1.5x the time of a 64-spp render in the sunny living room and
//! 1.33x of a 32-spp one on Sponza with its roof portal, scenes where auto then chose what it
//! chooses without a learned dome); otherwise training goes on and the pilot runs again.
//! Where the render trains fewer rounds than that (renders under 12 spp by default), auto
//! leaves the learned dome out.

use std::sync::Arc;
use std::time::Instant;

use portal_sampling::PortalSet;

use super::dome_sampling::{DomeSampling, DomeSamplingError, DomeStrategy, PortalPick, PortalSearch, TechniqueKind};
use super::guiding::{self, GuidingOptions, Learn};
use super::mixture_tuning::MixtureTuning;
use super::{mixture_tuning, PathIntegrator};
use crate::cpu_time::{cpu_time_since, process_cpu_time};
use crate::openings::{find_portals, EscapeOptions};
use crate::sampler::SamplerKind;
use crate::scene::Scene;

/// Rounds of the learned dome's training after which `auto` asks its pilot whether the
/// learned dome is worth training on (1 + 2 spp: after one round the guide is not yet
/// refined, one quadtree root per orientation).
pub const PROBE_ROUNDS: u32 = 2;

/// How to sample the dome, beyond what the scene file says.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IntegratorOptions {
    /// The dome sampling strategy (with no dome, none; with no portals, its techniques
    /// that need none).
    pub dome_sampling: DomeStrategy,
    /// How portal sampling picks among several portals.
    pub portal_pick: PortalPick,
    /// Probability of portal sampling in [`DomeStrategy::Mix`], in [0, 1].
    pub portal_weight: f32,
    /// Worker threads of the pilot pass and the training (0 = all cores); neither depends
    /// on it.
    pub threads: usize,
    /// Training rounds of a learned dome ([`GuidingOptions::rounds`]).
    pub training_rounds: u32,
    /// The render's seed, from which the learned dome's training seeds derive.
    pub seed: u64,
    /// The random numbers of the training paths.
    pub sampler: SamplerKind,
    /// Whether [`DomeStrategy::Auto`] looks for the openings of a scene without portals
    /// ([`crate::openings::find_portals`]) and offers its pilot portals over them.
    pub find_portals: bool,
}

impl IntegratorOptions {
    /// `strategy` with the default portal pick and weight, on all cores, a learned dome
    /// trained in [`guiding::TIME_BUDGET_ROUNDS`] rounds with seed 0 and the default sampler,
    /// portals found where `auto` meets a scene without any.
    pub fn new(strategy: DomeStrategy) -> Self {
        IntegratorOptions {
            dome_sampling: strategy,
            portal_pick: PortalPick::default(),
            portal_weight: super::dome_sampling::DEFAULT_PORTAL_WEIGHT,
            threads: 0,
            training_rounds: guiding::TIME_BUDGET_ROUNDS,
            seed: 0,
            sampler: SamplerKind::default(),
            find_portals: true,
        }
    }
}

/// True when [`setup`] trains a learned dome for `options` in `scene`: a scene with a dome,
/// a strategy that [`learns`](DomeStrategy::learns) one and, for `auto`, at least
/// [`PROBE_ROUNDS`] training rounds (one round trains a guide that is never refined, which
/// auto would always reject).
pub fn trains_learned_dome(scene: &Scene, options: &IntegratorOptions) -> bool {
    let strategy = options.dome_sampling;
    scene.lights.dome.is_some() && strategy.learns() && !(strategy == DomeStrategy::Auto && options.training_rounds < PROBE_ROUNDS)
}

/// The path integrator `scene` asks for, sampling the dome as `options` say. For a strategy
/// with a learned dome this trains it, for [`DomeStrategy::Auto`] it runs the pilot pass,
/// both on `options.threads` threads. Errors if a technique's tables cannot be built or the
/// worker threads cannot be started.
pub fn setup(scene: &Scene, options: &IntegratorOptions) -> Result<PathIntegrator, DomeSamplingError> {
    let searches = options.find_portals && options.dome_sampling == DomeStrategy::Auto && scene.portals.is_empty() && scene.lights.dome.is_some();
    if !searches {
        return setup_over(scene, options, scene.portals.clone());
    }
    let (portals, search) = search_portals(scene, options)?;
    let mut integrator = setup_over(scene, options, portals)?;
    integrator.dome_sampling = integrator.dome_sampling.with_portal_search(Some(search));
    Ok(integrator)
}

/// Looks for the openings of `scene` (which has no portals) on `options.threads` threads,
/// with the search's fixed seed: the same portals for every render of the scene and film, so
/// that passes still merge.
fn search_portals(scene: &Scene, options: &IntegratorOptions) -> Result<(PortalSet, PortalSearch), DomeSamplingError> {
    let (start, cpu_start) = (Instant::now(), process_cpu_time());
    let found = worker_pool(options.threads)?.install(|| find_portals(scene, &EscapeOptions::default()))?;
    let portals = found.portals();
    let search = PortalSearch {
        found: portals.len(),
        uncovered: found.coverage.uncovered_share(),
        rays: found.rays,
        time: start.elapsed(),
        cpu_time: cpu_time_since(cpu_start),
    };
    Ok((PortalSet::new(portals), search))
}

/// The worker threads of the search, the pilot pass and the probe (0 = all cores).
fn worker_pool(threads: usize) -> Result<rayon::ThreadPool, DomeSamplingError> {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| DomeSamplingError::Threads(e.to_string()))
}

/// [`setup`] over `portals`.
fn setup_over(scene: &Scene, options: &IntegratorOptions, portals: PortalSet) -> Result<PathIntegrator, DomeSamplingError> {
    let mut integrator = PathIntegrator::from_desc(&scene.settings.integrator);
    let Some(dome) = scene.lights.dome.as_ref() else {
        return Ok(integrator);
    };
    integrator.dome_sampling = DomeSampling::new(options.dome_sampling, portals, dome, options.portal_pick, options.portal_weight)?;
    if !trains_learned_dome(scene, options) {
        integrator.dome_sampling = integrator.dome_sampling.without(TechniqueKind::Learned);
    }
    let auto = options.dome_sampling == DomeStrategy::Auto && integrator.dome_sampling.weights().members().count() > 1;
    let tune = |integrator: &PathIntegrator| -> Result<_, DomeSamplingError> {
        Ok(worker_pool(options.threads)?.install(|| mixture_tuning::tune(scene, integrator)))
    };
    if !integrator.dome_sampling.has_learned() {
        if auto {
            let tuning = tune(&integrator)?;
            integrator.dome_sampling = integrator.dome_sampling.with_tuning(tuning, dome)?;
        }
        return Ok(integrator);
    }
    let untuned = integrator.dome_sampling.clone();
    let mut probe: Option<Result<MixtureTuning, DomeSamplingError>> = None;
    let training = GuidingOptions::new(Learn::Dome, options.training_rounds, options.seed, options.sampler, options.threads);
    let guide = guiding::train_while(scene, &integrator, &training, &mut |round, guide| {
        if !auto || round + 1 != PROBE_ROUNDS {
            return true;
        }
        let probing = PathIntegrator {
            dome_sampling: untuned.clone().with_learned_dome(Some(guide.clone())),
            ..PathIntegrator::from_desc(&scene.settings.integrator)
        };
        let tuning = tune(&probing);
        let go_on = tuning.as_ref().is_ok_and(|t| t.weights.get(TechniqueKind::Learned) > 0.0);
        probe = Some(tuning);
        go_on
    })?;
    let stopped = guide.stats.rounds < options.training_rounds.max(1);
    integrator.dome_sampling = untuned.with_learned_dome(Some(Arc::new(guide)));
    if auto {
        let probe = probe.transpose()?;
        let tuning = match probe {
            // The pilot already saw this guide.
            Some(tuning) if stopped => tuning,
            probe => {
                let mut tuning = tune(&integrator)?;
                if let Some(probe) = probe {
                    tuning.time += probe.time;
                    tuning.cpu_time = tuning.cpu_time.zip(probe.cpu_time).map(|(a, b)| a + b);
                }
                tuning
            }
        };
        integrator.dome_sampling = integrator.dome_sampling.with_tuning(tuning, dome)?;
    }
    Ok(integrator)
}
