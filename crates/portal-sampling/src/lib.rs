//! # portal-sampling
//!
//! Sampling maths for a physically based path tracer, independent of any renderer types:
//! random numbers ([`Pcg32`]), Owen-scrambled Sobol points ([`sobol`]), shading frames ([`Frame`]), warps from the unit square
//! ([`warp`]), tabulated distributions ([`Distribution1D`], [`Distribution2D`]), MIS weights
//! ([`mis`]), and sampling of environment light through rectangular portals
//! ([`Portal`], [`SphericalRectangle`], [`PortalSet`]), and portal-masked environment
//! sampling ([`MaskedEnvPortal`], [`MaskedEnvSet`] over a [`RectifiedEnvMap`] with
//! [`WindowedDistribution`]s on [`SummedAreaTable`]s). [`placement`] fits portals to the rays that leave a scene and measures their coverage. [`chi2`] holds the chi-square test
//! used to verify every sampler and is meant for other crates' tests too.
//!
//! Conventions: `f32` and [`glam`] vectors throughout, `f64` where sums need it; sample
//! inputs `u` live in `[0, 1)`; directional densities are per unit solid angle and are 0
//! outside their support; constructors validate and return `Result`, and nothing panics on
//! bad input.

#![deny(missing_docs)]

pub mod cache;
pub mod chi2;
pub mod distribution;
mod float;
pub mod frame;
pub mod masked_env;
pub mod mis;
mod per_portal;
pub mod placement;
pub mod portal;
pub mod portal_set;
pub mod rectified;
pub mod rng;
pub mod sobol;
pub mod spherical_rectangle;
pub mod summed_area;
pub mod warp;

pub use distribution::{Distribution1D, Distribution2D, DistributionError};
pub use frame::Frame;
pub use masked_env::{MaskedEnvError, MaskedEnvPortal, MaskedEnvSet, MaskedEnvViews};
pub use mis::{balance_heuristic, power_heuristic};
pub use portal::{Portal, PortalError, PortalSample, PortalStrategy, Viewpoint};
pub use placement::{place_portals, Coverage, Escape, PlacedPortal, Placement, PlacementOptions};
pub use portal_set::{PortalSelection, PortalSet, PortalViews};
pub use rectified::RectifiedEnvMap;
pub use rng::{hash_u64s, Pcg32};
pub use spherical_rectangle::SphericalRectangle;
pub use summed_area::{SummedAreaTable, Window, WindowedDistribution};
