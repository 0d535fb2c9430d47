//! The dome's own sampling as a mixture technique: uniform over the sphere for a constant
//! dome, the image's luminance distribution for an env map ([`Dome::sample`]).

use glam::{Vec2, Vec3};

use super::technique::{DomeTechnique, ShadingContext, TechniqueContext, TechniqueCost, TechniqueKind};
use super::DomeSamplingError;
use crate::lights::{Dome, DomeDirection};

/// The baseline of the cost model: it costs nothing extra.
pub const COST: TechniqueCost = TechniqueCost { per_portal: 0.0, per_vertex: 0.0, per_sample: 0.0 };

/// The dome's own sampling (it needs nothing but the dome).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DomeOwn;

impl DomeTechnique for DomeOwn {
    type View<'a> = ();

    fn build(_kind: TechniqueKind, _context: &TechniqueContext<'_>) -> Result<Self, DomeSamplingError> {
        Ok(DomeOwn)
    }

    fn view(&self, _at: &ShadingContext) -> Option<()> {
        Some(())
    }

    fn sample(&self, _view: &(), dome: &Dome, _u_select: f32, u: Vec2) -> Option<(Vec3, f32)> {
        dome.sample(u).map(|s| (s.direction, s.pdf))
    }

    fn pdf(&self, _view: &(), dome: &Dome, d: &DomeDirection) -> f32 {
        dome.pdf_towards(d)
    }
}
