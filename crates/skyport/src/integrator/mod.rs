//! Integrators. The unidirectional path tracer is the one integrator; the dome's sampling
//! strategy is a separate choice ([`DomeSampling`]) so that portals plug in as strategies;
//! [`setup()`](setup::setup) builds a ready integrator from options and a scene.

pub mod dome_sampling;
pub mod guiding;
mod light_sampler;
pub mod mixture_tuning;
pub mod path;
pub mod setup;

pub use dome_sampling::{portal_radiance_weights, DomeSampling, DomeSamplingError, DomeStrategy, PortalPick, TechniqueKind, TechniqueWeights};
pub use path::{PathCounters, PathIntegrator};
pub use setup::{setup, IntegratorOptions};
