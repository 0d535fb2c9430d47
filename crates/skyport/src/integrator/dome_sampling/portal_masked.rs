//! Portal-masked environment sampling as a mixture technique (Bitterli, Novak, Jarosz 2015):
//! directions through a portal with density proportional to the dome's luminance inside the
//! window the portal covers in its rectified map, a portal picked by its windowed energy
//! ([`MaskedEnvSet`]).

use glam::{Vec2, Vec3};
use portal_sampling::{MaskedEnvSet, MaskedEnvViews};

use super::technique::{DomeTechnique, ShadingContext, TechniqueContext, TechniqueCost, TechniqueKind};
use super::DomeSamplingError;
use crate::lights::{Dome, DomeDirection};
use crate::spectrum::luminance;

/// Fitted with the portal techniques' cost (see [`super::portal::SOLID_ANGLE_COST`]).
pub const COST: TechniqueCost = TechniqueCost { per_portal: 0.12, per_vertex: 0.0, per_sample: 0.47 };

/// The portals with the dome's rectified luminance tables (one per portal orientation).
#[derive(Clone, Debug, PartialEq)]
pub struct PortalMasked {
    set: MaskedEnvSet,
}

impl DomeTechnique for PortalMasked {
    type View<'a> = MaskedEnvViews<'a>;

    fn build(_kind: TechniqueKind, context: &TechniqueContext<'_>) -> Result<Self, DomeSamplingError> {
        let dome = context.dome;
        let table = |d: Vec3| luminance(dome.radiance(d)).max(0.0);
        let set = MaskedEnvSet::new(context.portals.portals().to_vec(), context.table_resolution, table).map_err(DomeSamplingError::MaskedTables)?;
        Ok(Self { set })
    }

    fn view<'a>(&'a self, at: &ShadingContext) -> Option<MaskedEnvViews<'a>> {
        (!self.set.is_empty()).then(|| self.set.at(at.viewpoint())).filter(|views| !views.is_empty())
    }

    fn sample(&self, view: &MaskedEnvViews<'_>, _dome: &Dome, u_select: f32, u: Vec2) -> Option<(Vec3, f32)> {
        view.sample(u_select, u).map(|s| (s.direction, s.pdf))
    }

    fn pdf(&self, view: &MaskedEnvViews<'_>, _dome: &Dome, d: &DomeDirection) -> f32 {
        view.pdf(d.d)
    }

    fn table_count(&self) -> usize {
        self.set.table_count()
    }
}
