//! Integrators. The unidirectional path tracer is the one integrator; the dome's sampling
//! strategy is a separate choice ([`DomeSampling`]) so that portals plug in as strategies.

pub mod dome_sampling;
pub mod mixture_tuning;
pub mod path;

pub use dome_sampling::{DomeSampling, DomeStrategy, MixtureWeights, PortalPick};
pub use path::{PathCounters, PathIntegrator};
