//! Setting up the integrator: render options plus a scene give a ready [`PathIntegrator`],
//! its dome sampling strategy built over the scene's portals and, for
//! [`DomeStrategy::Auto`], its mixture chosen by the pilot pass ([`mixture_tuning::tune`]).

use super::dome_sampling::{DomeSampling, DomeSamplingError, DomeStrategy, PortalPick};
use super::{mixture_tuning, PathIntegrator};
use crate::scene::Scene;

/// How to sample the dome, beyond what the scene file says.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IntegratorOptions {
    /// The dome sampling strategy (with no portals or no dome, the dome's own sampling).
    pub dome_sampling: DomeStrategy,
    /// How portal sampling picks among several portals.
    pub portal_pick: PortalPick,
    /// Probability of portal sampling in [`DomeStrategy::Mix`], in [0, 1].
    pub portal_weight: f32,
    /// Worker threads of the auto pilot pass (0 = all cores); the choice does not depend on it.
    pub threads: usize,
}

/// The path integrator `scene` asks for, sampling the dome as `options` say. For
/// [`DomeStrategy::Auto`] this runs the pilot pass on `options.threads` threads. Errors if a
/// technique's tables cannot be built or the pilot's threads cannot be started.
pub fn setup(scene: &Scene, options: &IntegratorOptions) -> Result<PathIntegrator, DomeSamplingError> {
    let mut integrator = PathIntegrator::from_desc(&scene.settings.integrator);
    let Some(dome) = scene.lights.dome.as_ref().filter(|_| options.dome_sampling.uses_portals() && !scene.portals.is_empty()) else {
        return Ok(integrator);
    };
    integrator.dome_sampling =
        DomeSampling::new(options.dome_sampling, scene.portals.clone(), dome, options.portal_pick, options.portal_weight)?;
    if options.dome_sampling == DomeStrategy::Auto {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(options.threads).build().map_err(|e| DomeSamplingError::Threads(e.to_string()))?;
        let tuning = pool.install(|| mixture_tuning::tune(scene, &integrator));
        integrator.dome_sampling = integrator.dome_sampling.with_tuning(tuning, dome)?;
    }
    Ok(integrator)
}
