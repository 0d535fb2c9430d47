//! Setting up the integrator: render options plus a scene give a ready [`PathIntegrator`],
//! its dome sampling strategy built over the scene's portals, its learned dome trained
//! ([`guiding::train`]) where the strategy has one and, for [`DomeStrategy::Auto`], its
//! mixture chosen by the pilot pass ([`mixture_tuning::tune`]).

use std::sync::Arc;

use super::dome_sampling::{DomeSampling, DomeSamplingError, DomeStrategy, PortalPick};
use super::guiding::{self, GuidingOptions, Learn};
use super::{mixture_tuning, PathIntegrator};
use crate::sampler::SamplerKind;
use crate::scene::Scene;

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
}

impl IntegratorOptions {
    /// `strategy` with the default portal pick and weight, on all cores, a learned dome
    /// trained in [`guiding::TIME_BUDGET_ROUNDS`] rounds with seed 0 and the default sampler.
    pub fn new(strategy: DomeStrategy) -> Self {
        IntegratorOptions {
            dome_sampling: strategy,
            portal_pick: PortalPick::default(),
            portal_weight: super::dome_sampling::DEFAULT_PORTAL_WEIGHT,
            threads: 0,
            training_rounds: guiding::TIME_BUDGET_ROUNDS,
            seed: 0,
            sampler: SamplerKind::default(),
        }
    }
}

/// The path integrator `scene` asks for, sampling the dome as `options` say. For a strategy
/// with a learned dome this trains it, for [`DomeStrategy::Auto`] it runs the pilot pass,
/// both on `options.threads` threads. Errors if a technique's tables cannot be built or the
/// worker threads cannot be started.
pub fn setup(scene: &Scene, options: &IntegratorOptions) -> Result<PathIntegrator, DomeSamplingError> {
    let mut integrator = PathIntegrator::from_desc(&scene.settings.integrator);
    let Some(dome) = scene.lights.dome.as_ref() else {
        return Ok(integrator);
    };
    integrator.dome_sampling =
        DomeSampling::new(options.dome_sampling, scene.portals.clone(), dome, options.portal_pick, options.portal_weight)?;
    if integrator.dome_sampling.has_learned() {
        let training = GuidingOptions::new(Learn::Dome, options.training_rounds, options.seed, options.sampler, options.threads);
        let guide = guiding::train(scene, &integrator, &training).map_err(|e| DomeSamplingError::Threads(e.to_string()))?;
        integrator.dome_sampling = std::mem::take(&mut integrator.dome_sampling).with_learned_dome(Some(Arc::new(guide)));
    }
    if options.dome_sampling == DomeStrategy::Auto && integrator.dome_sampling.weights().members().count() > 1 {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(options.threads).build().map_err(|e| DomeSamplingError::Threads(e.to_string()))?;
        let tuning = pool.install(|| mixture_tuning::tune(scene, &integrator));
        integrator.dome_sampling = integrator.dome_sampling.with_tuning(tuning, dome)?;
    }
    Ok(integrator)
}
