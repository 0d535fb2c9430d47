//! How next-event estimation samples the dome. Every strategy returns a direction and its
//! solid-angle pdf, and evaluates that pdf for any direction, so that a BSDF-sampled ray that
//! escapes to the sky gets its MIS weight from the same strategy.
//!
//! A strategy is a one-sample mixture (Veach 1997, sec. 9.2.4) of up to three techniques: the
//! dome's own sampling, portal sampling (by area or solid angle) and portal-masked
//! environment sampling (Bitterli et al. 2015). Portals are sampling techniques only: the
//! dome's radiance is never masked, so light that enters where no portal is still arrives
//! (through BSDF sampling, or through the dome technique of a mixture).

use std::f32::consts::PI;

use glam::{Vec2, Vec3};
use portal_sampling::{MaskedEnvSet, MaskedEnvViews, PortalSelection, PortalSet, PortalStrategy, PortalViews};

use super::mixture_tuning::MixtureTuning;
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
    /// Directions through a portal with density proportional to the dome's luminance
    /// inside the portal's window of the rectified map (Bitterli et al. 2015).
    PortalMasked,
    /// One-sample mixture: portal solid-angle sampling with probability `portal_weight`,
    /// the dome's own sampling otherwise; the pdf is the mixture's.
    Mix,
    /// A mixture of the dome's own sampling, portal solid-angle sampling and (for an image
    /// dome) portal-masked sampling, with probabilities chosen for the scene by a short
    /// pilot pass ([`super::mixture_tuning`]).
    Auto,
}

impl DomeStrategy {
    /// All strategies, in the CLI's order.
    pub const ALL: [DomeStrategy; 6] = [
        DomeStrategy::Dome,
        DomeStrategy::PortalArea,
        DomeStrategy::PortalSolidAngle,
        DomeStrategy::PortalMasked,
        DomeStrategy::Mix,
        DomeStrategy::Auto,
    ];

    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            DomeStrategy::Dome => "dome",
            DomeStrategy::PortalArea => "portal-area",
            DomeStrategy::PortalSolidAngle => "portal-solid-angle",
            DomeStrategy::PortalMasked => "portal-masked",
            DomeStrategy::Mix => "mix",
            DomeStrategy::Auto => "auto",
        }
    }

    /// Parses a CLI name.
    pub fn from_name(name: &str) -> Option<DomeStrategy> {
        Self::ALL.into_iter().find(|s| s.name() == name)
    }

    /// The strategy used where none is asked for: the dome's own sampling without
    /// portals, [`DomeStrategy::Auto`] with them (see the README's measurements).
    pub fn default_for(has_portals: bool) -> DomeStrategy {
        if has_portals {
            DomeStrategy::Auto
        } else {
            DomeStrategy::Dome
        }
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

/// The techniques of a dome sampling mixture, in the order the mixture's random number
/// picks them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Technique {
    /// Portal sampling (by area for [`DomeStrategy::PortalArea`], else by solid angle).
    Portal = 0,
    /// Portal-masked environment sampling.
    Masked = 1,
    /// The dome's own sampling.
    Dome = 2,
}

impl Technique {
    /// All techniques, in mixture order.
    pub const ALL: [Technique; 3] = [Technique::Portal, Technique::Masked, Technique::Dome];
}

/// Probabilities of the techniques of a one-sample mixture. At a shading point where a
/// technique cannot sample (no portal faces it, or no energy shows through the facing
/// ones) the others share its probability; where none can, the dome's own sampling takes
/// over. Both depend on the point only, so sample and pdf agree.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MixtureWeights {
    /// Probability of portal sampling.
    pub portal: f32,
    /// Probability of portal-masked environment sampling.
    pub masked: f32,
    /// Probability of the dome's own sampling.
    pub dome: f32,
}

impl Default for MixtureWeights {
    fn default() -> Self {
        Self::DOME
    }
}

impl MixtureWeights {
    /// The dome's own sampling only.
    pub const DOME: MixtureWeights = MixtureWeights { portal: 0.0, masked: 0.0, dome: 1.0 };

    /// Weights normalised to sum to one (negative or NaN entries count as 0); the dome's
    /// own sampling alone if all are 0.
    pub fn normalized(self) -> MixtureWeights {
        let clean = |w: f32| if w > 0.0 && w.is_finite() { w } else { 0.0 };
        let [portal, masked, dome] = [clean(self.portal), clean(self.masked), clean(self.dome)];
        let total = portal + masked + dome;
        if total > 0.0 {
            MixtureWeights { portal: portal / total, masked: masked / total, dome: dome / total }
        } else {
            Self::DOME
        }
    }

    /// The weights as an array in [`Technique`] order.
    pub fn to_array(self) -> [f32; 3] {
        [self.portal, self.masked, self.dome]
    }

    /// Weights from an array in [`Technique`] order.
    pub fn from_array([portal, masked, dome]: [f32; 3]) -> MixtureWeights {
        MixtureWeights { portal, masked, dome }
    }
}

/// Resolution of the rectified tables of portal-masked sampling (per portal orientation):
/// 0.35 degrees a texel, the angular resolution of a 1k lat-long sky.
pub const MASKED_TABLE_RESOLUTION: [usize; 2] = [512, 512];

/// Resolution of the rectified tables [`DomeStrategy::Auto`]'s pilot pass samples with
/// (a quarter of the cost to build); the full ones are built only if the pilot chooses
/// portal-masked sampling.
pub const PILOT_TABLE_RESOLUTION: [usize; 2] = [256, 256];

/// A dome sampling strategy with the portals it uses.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DomeSampling {
    strategy: DomeStrategy,
    portals: PortalSet,
    /// Per portal: mean dome luminance over the directions leaving the room through it (empty
    /// unless portal sampling picks portals by it).
    radiance_weights: Vec<f32>,
    pick: PortalPick,
    /// The portals with their rectified tables; empty unless a technique needs them.
    masked: MaskedEnvSet,
    /// Normalised technique probabilities.
    weights: MixtureWeights,
    /// How [`DomeStrategy::Auto`] chose its weights.
    tuning: Option<MixtureTuning>,
}

/// Portal probability of [`DomeStrategy::Mix`] when the scene sets none (see the README's
/// measurements).
pub const DEFAULT_PORTAL_WEIGHT: f32 = 0.75;

/// A strategy's techniques as seen from one shading point.
pub(crate) struct PointMixture<'a> {
    /// Effective technique probabilities at the point, in [`Technique`] order.
    pub probabilities: [f32; 3],
    /// The portals' views, if portal sampling can sample at the point.
    portal: Option<PortalViews<'a>>,
    /// The portal-masked views, if portal-masked sampling can sample at the point.
    masked: Option<MaskedEnvViews<'a>>,
}

impl DomeSampling {
    /// The dome's own sampling.
    pub fn dome() -> Self {
        Self::default()
    }

    /// A strategy over `portals` for `dome`. With no portals every strategy is the dome's
    /// own sampling. `portal_weight` (clamped to [0, 1]) is the portal probability of
    /// [`DomeStrategy::Mix`]. [`DomeStrategy::Auto`] starts with the pilot pass's mixture
    /// (every applicable technique equally likely) until [`with_tuning`](Self::with_tuning)
    /// sets the chosen one. Errors if a rectified table cannot be built.
    pub fn new(strategy: DomeStrategy, portals: PortalSet, dome: &Dome, pick: PortalPick, portal_weight: f32) -> Result<Self, String> {
        if portals.is_empty() || strategy == DomeStrategy::Dome {
            return Ok(Self::dome());
        }
        let portal_weight = if portal_weight.is_nan() { DEFAULT_PORTAL_WEIGHT } else { portal_weight.clamp(0.0, 1.0) };
        let weights = match strategy {
            DomeStrategy::Dome => MixtureWeights::DOME,
            DomeStrategy::PortalArea | DomeStrategy::PortalSolidAngle => MixtureWeights { portal: 1.0, masked: 0.0, dome: 0.0 },
            DomeStrategy::PortalMasked => MixtureWeights { portal: 0.0, masked: 1.0, dome: 0.0 },
            DomeStrategy::Mix => MixtureWeights { portal: portal_weight, masked: 0.0, dome: 1.0 - portal_weight },
            DomeStrategy::Auto => Self::pilot_weights(dome),
        };
        // Only portal sampling picks portals by radiance (portal-masked picks by windowed energy).
        let radiance_weights = if weights.portal > 0.0 && pick == PortalPick::SolidAngleRadiance {
            let normals: Vec<Vec3> = portals.portals().iter().map(|p| p.normal()).collect();
            mean_luminance_outside(dome, &normals)
        } else {
            Vec::new()
        };
        let masked = if weights.masked > 0.0 {
            let resolution = if strategy == DomeStrategy::Auto { PILOT_TABLE_RESOLUTION } else { MASKED_TABLE_RESOLUTION };
            masked_tables(&portals, dome, resolution)?
        } else {
            MaskedEnvSet::default()
        };
        Ok(Self { strategy, portals, radiance_weights, pick, masked, weights: weights.normalized(), tuning: None })
    }

    /// The techniques [`DomeStrategy::Auto`] chooses among for `dome`, equally likely. A
    /// constant dome leaves out portal-masked sampling: under uniform radiance it is
    /// solid-angle sampling, only dearer.
    pub fn pilot_weights(dome: &Dome) -> MixtureWeights {
        match dome {
            Dome::Constant { .. } => MixtureWeights { portal: 0.5, masked: 0.0, dome: 0.5 },
            Dome::EnvMap(_) => MixtureWeights { portal: 1.0 / 3.0, masked: 1.0 / 3.0, dome: 1.0 / 3.0 },
        }
    }

    /// This strategy with the weights a pilot pass chose (only techniques this strategy
    /// has; see [`super::mixture_tuning::tune`]), and the full-resolution rectified tables
    /// for `dome` if it chose portal-masked sampling (none otherwise).
    pub fn with_tuning(mut self, tuning: MixtureTuning, dome: &Dome) -> Result<Self, String> {
        let mut weights = tuning.weights.normalized();
        if self.masked.is_empty() {
            weights.masked = 0.0;
        }
        self.weights = weights.normalized();
        self.masked = if self.weights.masked > 0.0 { masked_tables(&self.portals, dome, MASKED_TABLE_RESOLUTION)? } else { MaskedEnvSet::default() };
        self.tuning = Some(tuning);
        Ok(self)
    }

    /// The strategy in use.
    pub fn strategy(&self) -> DomeStrategy {
        self.strategy
    }

    /// The portals.
    pub fn portals(&self) -> &PortalSet {
        &self.portals
    }

    /// The technique probabilities (before a shading point's unavailable ones are left out).
    pub fn weights(&self) -> MixtureWeights {
        self.weights
    }

    /// How [`DomeStrategy::Auto`] chose its weights, once it has.
    pub fn tuning(&self) -> Option<&MixtureTuning> {
        self.tuning.as_ref()
    }

    /// Number of rectified tables portal-masked sampling uses (one per portal orientation).
    pub fn masked_table_count(&self) -> usize {
        self.masked.table_count()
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

    /// The techniques at `p`: which can sample there, and their probabilities.
    pub(crate) fn at(&self, p: Vec3) -> PointMixture<'_> {
        let weights = self.weights.to_array();
        let portal = (weights[0] > 0.0).then(|| self.portals.at(p, self.portal_strategy(), self.selection())).filter(|views| !views.is_empty());
        let masked = (weights[1] > 0.0 && !self.masked.is_empty()).then(|| self.masked.at(p)).filter(|views| !views.is_empty());
        let available = [portal.is_some(), masked.is_some(), true];
        let mut probabilities = [0.0; 3];
        for k in 0..3 {
            if available[k] {
                probabilities[k] = weights[k];
            }
        }
        let total: f32 = probabilities.iter().sum();
        if total > 0.0 {
            probabilities.iter_mut().for_each(|w| *w /= total);
        } else {
            probabilities = [0.0, 0.0, 1.0];
        }
        PointMixture { probabilities, portal, masked }
    }

    /// Samples technique `technique` alone at `point` (it must be available there): the
    /// direction and that technique's own pdf.
    pub(crate) fn sample_technique(&self, dome: &Dome, point: &PointMixture, technique: Technique, u_select: f32, u: Vec2) -> Option<(Vec3, f32)> {
        match technique {
            Technique::Portal => {
                let s = point.portal.as_ref()?.sample(u_select, u)?;
                Some((s.direction, s.pdf))
            }
            Technique::Masked => {
                let s = point.masked.as_ref()?.sample(u_select, u)?;
                Some((s.direction, s.pdf))
            }
            Technique::Dome => dome.sample(u).map(|s| (s.direction, s.pdf)),
        }
    }

    /// The pdf of technique `technique` alone producing `d` at `point` (0 where unavailable).
    pub(crate) fn technique_pdf(&self, dome: &Dome, point: &PointMixture, technique: Technique, d: Vec3) -> f32 {
        match technique {
            Technique::Portal => point.portal.as_ref().map_or(0.0, |views| views.pdf(d)),
            Technique::Masked => point.masked.as_ref().map_or(0.0, |views| views.pdf(d)),
            Technique::Dome => dome.pdf(d),
        }
    }

    /// The mixture's pdf of `d` at `point`, with technique `skip` (if any) contributing
    /// `skip_pdf` instead of being evaluated.
    fn mixture_pdf(&self, dome: &Dome, point: &PointMixture, d: Vec3, skip: Option<(Technique, f32)>) -> f32 {
        Technique::ALL
            .into_iter()
            .map(|t| {
                let w = point.probabilities[t as usize];
                if w == 0.0 {
                    0.0
                } else if let Some((_, pdf)) = skip.filter(|(s, _)| *s == t) {
                    w * pdf
                } else {
                    w * self.technique_pdf(dome, point, t, d)
                }
            })
            .sum()
    }

    /// Samples a direction towards the dome from shading point `p`.
    pub fn sample(&self, dome: &Dome, p: Vec3, u_select: f32, u: Vec2) -> Option<DomeSample> {
        self.sample_at(dome, &self.at(p), u_select, u)
    }

    /// [`sample`](Self::sample) with the techniques at `p` already computed ([`at`](Self::at)).
    pub(crate) fn sample_at(&self, dome: &Dome, point: &PointMixture, u_select: f32, u: Vec2) -> Option<DomeSample> {
        if point.probabilities[Technique::Dome as usize] == 1.0 {
            return dome.sample(u);
        }
        // Pick a technique by inverting the cumulative probabilities; the rest of
        // `u_select` picks the portal within the technique.
        // (The last technique with a probability also catches what rounding leaves over.)
        let (mut start, mut chosen) = (0.0, (Technique::Dome, 0.0));
        for t in Technique::ALL {
            let w = point.probabilities[t as usize];
            if w > 0.0 {
                chosen = (t, start);
                if u_select < start + w {
                    break;
                }
                start += w;
            }
        }
        let (chosen, start) = chosen;
        let w = point.probabilities[chosen as usize];
        let u_rest = ((u_select - start) / w).clamp(0.0, 1.0 - f32::EPSILON / 2.0);
        let (direction, pdf) = self.sample_technique(dome, point, chosen, u_rest, u)?;
        let pdf = if w == 1.0 { pdf } else { self.mixture_pdf(dome, point, direction, Some((chosen, pdf))) };
        Some(DomeSample { direction, pdf, radiance: dome.radiance(direction) })
    }

    /// Solid-angle pdf of [`DomeSampling::sample`] producing `d` at `p`.
    pub fn pdf(&self, dome: &Dome, p: Vec3, d: Vec3) -> f32 {
        self.pdf_at(dome, &self.at(p), d)
    }

    /// [`pdf`](Self::pdf) with the techniques at `p` already computed ([`at`](Self::at)).
    pub(crate) fn pdf_at(&self, dome: &Dome, point: &PointMixture, d: Vec3) -> f32 {
        if point.probabilities[Technique::Dome as usize] == 1.0 {
            return dome.pdf(d);
        }
        self.mixture_pdf(dome, point, d, None)
    }
}

/// The rectified tables of `dome`'s luminance for `portals` at `resolution`.
fn masked_tables(portals: &PortalSet, dome: &Dome, resolution: [usize; 2]) -> Result<MaskedEnvSet, String> {
    let table = |d: Vec3| luminance(dome.radiance(d)).max(0.0);
    MaskedEnvSet::new(portals.portals().to_vec(), resolution, table).map_err(|e| format!("cannot build the portal-masked sampling tables: {e}"))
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
