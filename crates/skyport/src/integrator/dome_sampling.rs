//! How next-event estimation samples the dome. Every strategy returns a direction and its
//! solid-angle pdf, and evaluates that pdf for any direction, so that a BSDF-sampled ray that
//! escapes to the sky gets its MIS weight from the same strategy.
//!
//! Portals are sampling strategies only: the dome's radiance is never masked, so light that
//! enters where no portal is still arrives (through BSDF sampling, or through the dome
//! sampling part of [`DomeStrategy::Mix`]).

use std::f32::consts::PI;

use glam::{Vec2, Vec3};
use portal_sampling::{PortalSelection, PortalSet, PortalStrategy};

use crate::lights::dome::{DomeSample, EnvMap};
use crate::lights::Dome;
use crate::spectrum::luminance;

/// The strategies by name (the CLI's `--dome-sampling`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DomeStrategy {
    /// The dome's own sampling: uniform sphere for a constant dome, the image distribution
    /// for an env map.
    #[default]
    Dome,
    /// A point uniform on a portal's area, pdf `p_A |v|^3 / (v . n)`.
    PortalArea,
    /// Uniform in the solid angle of a portal (Urena et al. 2013).
    PortalSolidAngle,
    /// One-sample mixture: portal solid-angle sampling with probability `portal_weight`,
    /// the dome's own sampling otherwise; the pdf is the mixture's.
    Mix,
}

impl DomeStrategy {
    /// All strategies, in the CLI's order.
    pub const ALL: [DomeStrategy; 4] = [DomeStrategy::Dome, DomeStrategy::PortalArea, DomeStrategy::PortalSolidAngle, DomeStrategy::Mix];

    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            DomeStrategy::Dome => "dome",
            DomeStrategy::PortalArea => "portal-area",
            DomeStrategy::PortalSolidAngle => "portal-solid-angle",
            DomeStrategy::Mix => "mix",
        }
    }

    /// Parses a CLI name.
    pub fn from_name(name: &str) -> Option<DomeStrategy> {
        Self::ALL.into_iter().find(|s| s.name() == name)
    }

    /// True when the strategy samples portals.
    pub fn uses_portals(self) -> bool {
        self != DomeStrategy::Dome
    }
}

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

/// A dome sampling strategy with the portals it uses.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DomeSampling {
    strategy: DomeStrategy,
    portals: PortalSet,
    /// Per portal: mean dome luminance over the directions leaving the room through it.
    radiance_weights: Vec<f32>,
    pick: PortalPick,
    /// Probability of the portal strategy in [`DomeStrategy::Mix`].
    portal_weight: f32,
}

/// Portal probability of [`DomeStrategy::Mix`] when the scene sets none (see the README's
/// measurements).
pub const DEFAULT_PORTAL_WEIGHT: f32 = 0.75;

impl DomeSampling {
    /// The dome's own sampling.
    pub fn dome() -> Self {
        Self::default()
    }

    /// A strategy over `portals` for `dome`. With no portals every strategy is the dome's
    /// own sampling. `portal_weight` is clamped to [0, 1].
    pub fn new(strategy: DomeStrategy, portals: PortalSet, dome: &Dome, pick: PortalPick, portal_weight: f32) -> Self {
        let radiance_weights = portals.portals().iter().map(|p| mean_luminance_outside(dome, p.normal())).collect();
        let strategy = if portals.is_empty() { DomeStrategy::Dome } else { strategy };
        Self { strategy, portals, radiance_weights, pick, portal_weight: portal_weight.clamp(0.0, 1.0) }
    }

    /// The strategy in use.
    pub fn strategy(&self) -> DomeStrategy {
        self.strategy
    }

    /// The portals.
    pub fn portals(&self) -> &PortalSet {
        &self.portals
    }

    fn selection(&self) -> PortalSelection<'_> {
        match self.pick {
            PortalPick::Uniform => PortalSelection::Uniform,
            PortalPick::SolidAngle => PortalSelection::SolidAngle,
            PortalPick::SolidAngleRadiance => PortalSelection::SolidAngleWeighted(&self.radiance_weights),
        }
    }

    fn portal_strategy(&self) -> PortalStrategy {
        match self.strategy {
            DomeStrategy::PortalArea => PortalStrategy::Area,
            _ => PortalStrategy::SolidAngle,
        }
    }

    /// The probability of sampling a portal at `p`: zero where no portal faces `p` (the
    /// dome's own sampling takes over there), which depends on `p` only, so sample and pdf
    /// agree.
    fn portal_probability(&self, p: Vec3) -> f32 {
        let facing = self.portals.portals().iter().any(|q| q.faces(p));
        match (self.strategy, facing) {
            (DomeStrategy::Dome, _) | (_, false) => 0.0,
            (DomeStrategy::Mix, true) => self.portal_weight,
            (_, true) => 1.0,
        }
    }

    /// Samples a direction towards the dome from shading point `p`.
    pub fn sample(&self, dome: &Dome, p: Vec3, u_select: f32, u: Vec2) -> Option<DomeSample> {
        let w = self.portal_probability(p);
        if w == 0.0 {
            return dome.sample(u);
        }
        if u_select < w {
            let s = self.portals.sample(p, self.portal_strategy(), self.selection(), u_select / w, u)?;
            let pdf = if w < 1.0 { w * s.pdf + (1.0 - w) * dome.pdf(s.direction) } else { s.pdf };
            Some(DomeSample { direction: s.direction, pdf, radiance: dome.radiance(s.direction) })
        } else {
            let mut s = dome.sample(u)?;
            s.pdf = w * self.portals.pdf(p, s.direction, self.portal_strategy(), self.selection()) + (1.0 - w) * s.pdf;
            Some(s)
        }
    }

    /// Solid-angle pdf of [`DomeSampling::sample`] producing `d` at `p`.
    pub fn pdf(&self, dome: &Dome, p: Vec3, d: Vec3) -> f32 {
        let w = self.portal_probability(p);
        if w == 0.0 {
            return dome.pdf(d);
        }
        let portal = self.portals.pdf(p, d, self.portal_strategy(), self.selection());
        if w < 1.0 {
            w * portal + (1.0 - w) * dome.pdf(d)
        } else {
            portal
        }
    }
}

/// Mean luminance of the dome over the hemisphere of directions leaving the room through a
/// portal of inward normal `n` (directions `d` with `d . n < 0`).
fn mean_luminance_outside(dome: &Dome, n: Vec3) -> f32 {
    match dome {
        Dome::Constant { radiance } => luminance(*radiance),
        Dome::EnvMap(map) => {
            // Integrate over the map's texels: d omega = 2 pi^2 sin(theta) du dv.
            let (w, h) = map.resolution();
            let mut sum = 0.0f64;
            let mut solid_angle = 0.0f64;
            for y in 0..h {
                for x in 0..w {
                    let uv = Vec2::new((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
                    let d = map.to_world() * EnvMap::uv_to_direction(uv);
                    if d.dot(n) < 0.0 {
                        let dw = (2.0 * PI * PI * (uv.y * PI).sin()) as f64 / (w * h) as f64;
                        sum += luminance(map.radiance(d)) as f64 * dw;
                        solid_angle += dw;
                    }
                }
            }
            if solid_angle > 0.0 {
                (sum / solid_angle) as f32
            } else {
                0.0
            }
        }
    }
}
