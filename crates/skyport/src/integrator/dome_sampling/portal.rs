//! Portal sampling as a mixture technique, by area (a point uniform on the portal, pdf
//! `p_A |v|^3 / (v . n)`) or by solid angle (Urena et al. 2013): the two differ only in the
//! warp, which `portal_sampling::PortalStrategy` chooses. With several portals one is picked
//! per sample by [`PortalPick`], and the pdf of a direction is summed over every portal it
//! crosses ([`PortalSet::at`]).

use std::f32::consts::PI;

use glam::{Vec2, Vec3};
use portal_sampling::{PortalSelection, PortalSet, PortalStrategy, PortalViews};

use super::technique::{DomeTechnique, ShadingContext, TechniqueContext, TechniqueCost, TechniqueKind};
use super::DomeSamplingError;
use crate::lights::dome::EnvMap;
use crate::lights::{Dome, DomeDirection};
use crate::spectrum::luminance;

/// Least-squares fit to 4-spp 320x180 renders on one thread (least CPU s of three; dome /
/// portal solid angle / mix 50/50 / portal-masked): the living room (5 portals) under its own
/// sky 2.07 / 2.47 / 2.53 / 3.64 and under the sun 1.46 / 2.43 / 2.22 / 3.46, Sponza
/// (1 portal) under a constant dome 2.36 / 2.95 / 2.69 / 3.68 and under the sun 2.39 / 3.09 /
/// 2.98 / 3.87. The model is rough (the dome's own cost varies with the sky: 1.46 vs 2.07 s
/// in the same room; residuals up to 20%), but fixed numbers keep the choice deterministic
/// (timing the pilot would make it depend on the machine's load).
pub const SOLID_ANGLE_COST: TechniqueCost = TechniqueCost { per_portal: 0.047, per_vertex: 0.0, per_sample: 0.22 };

/// Not fitted (auto never chooses area sampling); solid angle's numbers, an upper bound: the
/// area warp is the cheaper of the two.
pub const AREA_COST: TechniqueCost = SOLID_ANGLE_COST;

/// How a portal is picked among those facing the shading point.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PortalPick {
    /// Uniformly among the facing portals (the baseline).
    Uniform,
    /// Proportionally to the solid angle each subtends.
    SolidAngle,
    /// Proportionally to solid angle times the mean dome radiance outside the portal.
    #[default]
    SolidAngleRadiance,
}

impl PortalPick {
    /// Every pick, in the CLI's order.
    pub const ALL: [PortalPick; 3] = [PortalPick::Uniform, PortalPick::SolidAngle, PortalPick::SolidAngleRadiance];

    /// The CLI name (`--portal-pick`).
    pub fn name(self) -> &'static str {
        match self {
            PortalPick::Uniform => "uniform",
            PortalPick::SolidAngle => "solid-angle",
            PortalPick::SolidAngleRadiance => "radiance",
        }
    }

    /// Parses a CLI name.
    pub fn from_name(name: &str) -> Option<PortalPick> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }
}

/// Portal sampling over a set of portals, by area or by solid angle.
#[derive(Clone, Debug, PartialEq)]
pub struct PortalTechnique {
    portals: PortalSet,
    strategy: PortalStrategy,
    pick: PortalPick,
    /// Per portal: mean dome luminance over the directions leaving the room through it
    /// (empty unless portals are picked by it).
    radiance_weights: Vec<f32>,
}

impl PortalTechnique {
    fn selection(&self) -> PortalSelection<'_> {
        match self.pick {
            PortalPick::Uniform => PortalSelection::Uniform,
            PortalPick::SolidAngle => PortalSelection::SolidAngle,
            PortalPick::SolidAngleRadiance => PortalSelection::SolidAngleWeighted(&self.radiance_weights),
        }
    }
}

impl DomeTechnique for PortalTechnique {
    type View<'a> = PortalViews<'a>;

    fn build(kind: TechniqueKind, context: &TechniqueContext<'_>) -> Result<Self, DomeSamplingError> {
        let strategy = match kind {
            TechniqueKind::PortalArea => PortalStrategy::Area,
            _ => PortalStrategy::SolidAngle,
        };
        let radiance_weights = if context.pick == PortalPick::SolidAngleRadiance {
            portal_radiance_weights(context.dome, context.portals)
        } else {
            Vec::new()
        };
        Ok(Self { portals: context.portals.clone(), strategy, pick: context.pick, radiance_weights })
    }

    fn view<'a>(&'a self, at: &ShadingContext) -> Option<PortalViews<'a>> {
        Some(self.portals.at(at.viewpoint(), self.strategy, self.selection())).filter(|views| !views.is_empty())
    }

    fn refill_view<'a>(&'a self, view: &mut PortalViews<'a>, at: &ShadingContext) -> bool {
        self.portals.refill(view, at.viewpoint(), self.strategy, self.selection());
        !view.is_empty()
    }

    fn sample(&self, view: &PortalViews<'_>, _dome: &Dome, u_select: f32, u: Vec2) -> Option<(Vec3, f32)> {
        view.sample(u_select, u).map(|s| (s.direction, s.pdf))
    }

    fn pdf(&self, view: &PortalViews<'_>, _dome: &Dome, d: &DomeDirection) -> f32 {
        view.pdf(d.d)
    }
}

/// The weights of [`PortalPick::SolidAngleRadiance`], one per portal: the mean dome
/// luminance over the directions that leave the room through the portal's plane.
pub fn portal_radiance_weights(dome: &Dome, portals: &PortalSet) -> Vec<f32> {
    let normals: Vec<Vec3> = portals.portals().iter().map(|p| p.normal()).collect();
    mean_luminance_outside(dome, &normals)
}

/// Per portal normal `n` (inward): mean luminance of the dome over the hemisphere of
/// directions leaving the room through it (directions `d` with `d . n < 0`). One pass over
/// the map serves every portal.
fn mean_luminance_outside(dome: &Dome, normals: &[Vec3]) -> Vec<f32> {
    match dome {
        Dome::Constant { radiance } => vec![luminance(*radiance); normals.len()],
        Dome::EnvMap(map) => {
            // Integrate over the map's texels: d omega = 2 pi^2 sin(theta) du dv.
            let (w, h) = map.resolution();
            let mut sums = vec![(0.0f64, 0.0f64); normals.len()];
            for y in 0..h {
                for x in 0..w {
                    let uv = Vec2::new((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
                    let d = map.to_world() * EnvMap::uv_to_direction(uv);
                    let dw = (2.0 * PI * PI * (uv.y * PI).sin()) as f64 / (w * h) as f64;
                    let mut radiance = None;
                    for ((sum, solid_angle), n) in sums.iter_mut().zip(normals) {
                        if d.dot(*n) < 0.0 {
                            *sum += *radiance.get_or_insert_with(|| luminance(map.radiance(d)) as f64) * dw;
                            *solid_angle += dw;
                        }
                    }
                }
            }
            sums.into_iter().map(|(sum, solid_angle)| if solid_angle > 0.0 { (sum / solid_angle) as f32 } else { 0.0 }).collect()
        }
    }
}
