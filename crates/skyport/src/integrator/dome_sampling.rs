//! How next-event estimation samples the dome. Every strategy returns a direction and its
//! solid-angle pdf, and can evaluate that pdf for any direction, so that BSDF-sampled rays
//! that escape to the sky get their MIS weight from the same strategy.

use glam::{Vec2, Vec3};

use crate::lights::dome::DomeSample;
use crate::lights::Dome;

/// A strategy for sampling directions towards the dome from a shading point.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum DomeSampling {
    /// The dome's own sampling: uniform sphere for a constant dome, the image
    /// distribution for an env map.
    #[default]
    Dome,
}

impl DomeSampling {
    /// Samples a direction from shading point `p`.
    pub fn sample(&self, dome: &Dome, _p: Vec3, _u_select: f32, u: Vec2) -> Option<DomeSample> {
        match self {
            DomeSampling::Dome => dome.sample(u),
        }
    }

    /// Solid-angle pdf of [`DomeSampling::sample`] producing `d` at `p`.
    pub fn pdf(&self, dome: &Dome, _p: Vec3, d: Vec3) -> f32 {
        match self {
            DomeSampling::Dome => dome.pdf(d),
        }
    }
}
