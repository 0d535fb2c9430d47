//! How next-event estimation samples the dome. Every strategy returns a direction and its
//! solid-angle pdf, and evaluates that pdf for any direction, so that a BSDF-sampled ray that
//! escapes to the sky gets its MIS weight from the same strategy.
//!
//! A strategy is a named weight preset ([`DomeStrategy`]) over the dome techniques
//! ([`TechniqueKind`]: one file each, behind [`DomeTechnique`]), sampled as a one-sample
//! mixture (Veach 1997, sec. 9.2.4). Portals are sampling techniques only: the dome's
//! radiance is never masked, so light that enters where no portal is still arrives (through
//! BSDF sampling, or through the dome technique of a mixture). The learned dome needs no
//! portal: it is trained before the image ([`DomeSampling::with_learned_dome`]).

mod dome_own;
mod learned;
mod portal;
mod portal_masked;
mod technique;

use std::fmt;
use std::sync::Arc;

use glam::{Vec2, Vec3};
use portal_sampling::{MaskedEnvError, PortalSet};

use super::guiding::{Guide, GuideStats, GuidingError};
use super::mixture_tuning::MixtureTuning;
use crate::lights::dome::{DomeSample, SampleRadiance};
use crate::lights::{Dome, DomeDirection};
pub use portal::{portal_radiance_weights, PortalPick};
pub use technique::{DomeTechnique, ShadingContext, TechniqueContext, TechniqueCost, TechniqueKind, TECHNIQUE_COUNT};
use technique::{Technique, TechniqueView};

/// Why a dome sampling strategy cannot be set up.
#[derive(Debug, thiserror::Error)]
pub enum DomeSamplingError {
    /// Portal-masked sampling's rectified tables could not be built. The message includes
    /// the cause, so it is not also given as `source()` (an error chain would repeat it).
    #[error("cannot build the portal-masked sampling tables: {0}")]
    MaskedTables(MaskedEnvError),
    /// A mixture names more techniques than a shading point keeps views of.
    #[error("a mixture of {0} techniques is more than the {MAX_MIXTURE} a shading point keeps")]
    TooManyTechniques(usize),
    /// The auto pilot's worker threads could not be started.
    #[error("cannot start worker threads: {0}")]
    Threads(String),
    /// The learned dome's training could not run.
    #[error(transparent)]
    Training(#[from] GuidingError),
    /// `auto`'s search for the openings of a scene without portals failed.
    #[error("cannot look for the scene's openings: {0}")]
    PortalSearch(#[from] crate::openings::OpeningsError),
    /// A technique that samples portals was asked for in a scene without any.
    #[error("{0} sampling needs portals, and there are none")]
    NoPortals(&'static str),
}

/// The most techniques one mixture may have (each costs a slot of per-point views on the
/// stack at every shading point).
pub const MAX_MIXTURE: usize = 4;

/// The strategies by name (the CLI's `--dome-sampling`): named weight presets over the
/// techniques.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DomeStrategy {
    /// One technique alone (any but the learned dome, which is never alone).
    Technique(TechniqueKind),
    /// The learned dome in a defensive one-sample mixture with the dome's own sampling,
    /// [`LEARNED_DOME_FRACTION`] to the learned distribution; needs no portal.
    Learned,
    /// One-sample mixture: portal solid-angle sampling with probability `portal_weight`,
    /// the dome's own sampling otherwise; the pdf is the mixture's.
    Mix,
    /// A mixture of [`AUTO_CANDIDATES`] with probabilities chosen for the scene by a short
    /// pilot pass ([`super::mixture_tuning`]); without portals the learned dome and the
    /// dome's own sampling.
    Auto,
}

impl Default for DomeStrategy {
    fn default() -> Self {
        DomeStrategy::DOME
    }
}

/// The techniques [`DomeStrategy::Auto`] chooses among, in mixture order. Under a constant
/// dome portal-masked sampling is left out: under uniform radiance it is solid-angle
/// sampling, only dearer; without portals the portal techniques are.
pub const AUTO_CANDIDATES: [TechniqueKind; 4] =
    [TechniqueKind::PortalSolidAngle, TechniqueKind::PortalMasked, TechniqueKind::Learned, TechniqueKind::Dome];

/// Probability with which [`DomeStrategy::Learned`] draws from the learned distribution
/// rather than the dome's own sampling (the defensive share keeps every direction the dome
/// can light reachable by next-event estimation).
pub const LEARNED_DOME_FRACTION: f32 = 0.5;

impl DomeStrategy {
    /// The dome's own sampling.
    pub const DOME: DomeStrategy = DomeStrategy::Technique(TechniqueKind::Dome);
    /// Portal sampling by area.
    pub const PORTAL_AREA: DomeStrategy = DomeStrategy::Technique(TechniqueKind::PortalArea);
    /// Portal sampling by solid angle.
    pub const PORTAL_SOLID_ANGLE: DomeStrategy = DomeStrategy::Technique(TechniqueKind::PortalSolidAngle);
    /// Portal-masked environment sampling.
    pub const PORTAL_MASKED: DomeStrategy = DomeStrategy::Technique(TechniqueKind::PortalMasked);

    /// All strategies, in the CLI's order: the dome's own sampling (the baseline), the other
    /// techniques alone in mixture order, then the mixtures.
    pub const ALL: [DomeStrategy; TECHNIQUE_COUNT + 2] = {
        let mut all = [DomeStrategy::DOME; TECHNIQUE_COUNT + 2];
        let (mut i, mut k) = (0, 1);
        while i < TECHNIQUE_COUNT {
            if !matches!(TechniqueKind::ALL[i], TechniqueKind::Dome | TechniqueKind::Learned) {
                all[k] = DomeStrategy::Technique(TechniqueKind::ALL[i]);
                k += 1;
            }
            i += 1;
        }
        all[TECHNIQUE_COUNT - 1] = DomeStrategy::Learned;
        all[TECHNIQUE_COUNT] = DomeStrategy::Mix;
        all[TECHNIQUE_COUNT + 1] = DomeStrategy::Auto;
        all
    };

    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            DomeStrategy::Technique(kind) => kind.name(),
            DomeStrategy::Learned => "learned",
            DomeStrategy::Mix => "mix",
            DomeStrategy::Auto => "auto",
        }
    }

    /// Parses a CLI name.
    pub fn from_name(name: &str) -> Option<DomeStrategy> {
        Self::ALL.into_iter().find(|s| s.name() == name)
    }

    /// The strategy a render uses where none is asked for: [`DomeStrategy::Auto`], which
    /// in a scene without portals looks for its openings first (see the README's
    /// measurements).
    pub const RENDER_DEFAULT: DomeStrategy = DomeStrategy::Auto;

    /// The strategy where none is asked for and the scene's own portals are all there is
    /// to sample (a reference, the most robust; the GPU backend, which has no learned dome):
    /// the dome's own sampling without portals, [`DomeStrategy::Auto`] with them.
    pub fn without_search_default(has_portals: bool) -> DomeStrategy {
        if has_portals {
            DomeStrategy::Auto
        } else {
            DomeStrategy::DOME
        }
    }

    /// True when the strategy samples nothing but portals and the dome: without portals it
    /// is the dome's own sampling ([`DomeStrategy::Learned`] and [`DomeStrategy::Auto`]
    /// need none).
    pub fn needs_portals(self) -> bool {
        match self {
            DomeStrategy::Technique(kind) => kind.needs_portals(),
            DomeStrategy::Mix => true,
            DomeStrategy::Learned | DomeStrategy::Auto => false,
        }
    }

    /// True when the strategy trains a learned dome before the image (in a scene with a
    /// dome).
    pub fn learns(self) -> bool {
        matches!(self, DomeStrategy::Learned | DomeStrategy::Auto)
    }

    /// The preset's weights for `dome`, over techniques that need portals only if
    /// `has_portals`; `portal_weight` is the portal probability of [`DomeStrategy::Mix`];
    /// [`DomeStrategy::Auto`] gives its pilot pass's mixture (every candidate equally
    /// likely). Not normalised: a technique left out leaves its weight out.
    pub fn preset(self, dome: &Dome, portal_weight: f32, has_portals: bool) -> TechniqueWeights {
        let weights = match self {
            DomeStrategy::Technique(TechniqueKind::Learned) | DomeStrategy::Learned => {
                TechniqueWeights::from_pairs(&[(TechniqueKind::Learned, LEARNED_DOME_FRACTION), (TechniqueKind::Dome, 1.0 - LEARNED_DOME_FRACTION)])
            }
            DomeStrategy::Technique(kind) => TechniqueWeights::only(kind),
            DomeStrategy::Mix => {
                let w = if portal_weight.is_nan() { DEFAULT_PORTAL_WEIGHT } else { portal_weight.clamp(0.0, 1.0) };
                TechniqueWeights::from_pairs(&[(TechniqueKind::PortalSolidAngle, w), (TechniqueKind::Dome, 1.0 - w)])
            }
            DomeStrategy::Auto => {
                let candidates: Vec<TechniqueKind> =
                    AUTO_CANDIDATES.into_iter().filter(|&k| k != TechniqueKind::PortalMasked || matches!(dome, Dome::EnvMap(_))).collect();
                let w = 1.0 / candidates.len() as f32;
                TechniqueWeights::from_pairs(&candidates.iter().map(|&k| (k, w)).collect::<Vec<_>>())
            }
        };
        TechniqueWeights(std::array::from_fn(|i| if has_portals || !TechniqueKind::ALL[i].needs_portals() { weights.0[i] } else { 0.0 }))
    }
}

/// Probabilities of the techniques of a one-sample mixture, indexed by [`TechniqueKind`].
/// At a shading point where a technique cannot sample (no portal faces it, or no energy shows
/// through the facing ones) the others share its probability; where none can, the dome's own
/// sampling takes over. Both depend on the point only, so sample and pdf agree.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TechniqueWeights(pub [f32; TECHNIQUE_COUNT]);

impl Default for TechniqueWeights {
    fn default() -> Self {
        Self::only(TechniqueKind::Dome)
    }
}

impl TechniqueWeights {
    /// One technique alone.
    pub fn only(kind: TechniqueKind) -> Self {
        Self::from_pairs(&[(kind, 1.0)])
    }

    /// Weights from `(technique, weight)` pairs; the others 0.
    pub fn from_pairs(pairs: &[(TechniqueKind, f32)]) -> Self {
        let mut w = [0.0; TECHNIQUE_COUNT];
        for &(kind, weight) in pairs {
            w[kind.index()] = weight;
        }
        Self(w)
    }

    /// The weight of `kind`.
    pub fn get(&self, kind: TechniqueKind) -> f32 {
        self.0[kind.index()]
    }

    /// Weights normalised to sum to one (negative or NaN entries count as 0); the dome's
    /// own sampling alone if all are 0.
    pub fn normalized(self) -> TechniqueWeights {
        let clean = self.0.map(|w| if w > 0.0 && w.is_finite() { w } else { 0.0 });
        let total: f32 = clean.iter().fold(0.0, |a, &w| a + w);
        if total > 0.0 {
            TechniqueWeights(clean.map(|w| w / total))
        } else {
            Self::default()
        }
    }

    /// The techniques with a non-zero weight, in mixture order.
    pub fn members(&self) -> impl Iterator<Item = (TechniqueKind, f32)> + '_ {
        TechniqueKind::ALL.into_iter().map(|k| (k, self.get(k))).filter(|&(_, w)| w > 0.0)
    }
}

impl fmt::Display for TechniqueWeights {
    /// `portal-solid-angle 0.25, dome 0.75`: the techniques with a weight, in mixture order.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let parts: Vec<String> = self.members().map(|(k, w)| format!("{} {w:.2}", k.name())).collect();
        if parts.is_empty() {
            write!(f, "none")
        } else {
            write!(f, "{}", parts.join(", "))
        }
    }
}

/// Portal probability of [`DomeStrategy::Mix`] when the scene sets none (see the README's
/// measurements).
pub const DEFAULT_PORTAL_WEIGHT: f32 = 0.75;

/// Resolution of the rectified tables of portal-masked sampling (per portal orientation):
/// 0.35 degrees a texel, the angular resolution of a 1k lat-long sky.
pub const MASKED_TABLE_RESOLUTION: [usize; 2] = [512, 512];

/// Resolution of the rectified tables [`DomeStrategy::Auto`]'s pilot pass samples with
/// (a quarter of the cost to build); the full ones are built only if the pilot chooses
/// portal-masked sampling.
pub const PILOT_TABLE_RESOLUTION: [usize; 2] = [256, 256];

/// A dome sampling strategy with the techniques it mixes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DomeSampling {
    strategy: DomeStrategy,
    portals: PortalSet,
    pick: PortalPick,
    /// The built techniques with their normalised probabilities (> 0), in mixture order;
    /// empty for the dome's own sampling alone.
    members: Vec<(Technique, f32)>,
    /// How [`DomeStrategy::Auto`] chose its weights.
    tuning: Option<MixtureTuning>,
    /// What training the learned technique cost.
    learned_training: Option<GuideStats>,
    /// Where the portals came from when the scene had none and `auto` looked for them.
    portal_search: Option<PortalSearch>,
}

/// The openings [`DomeStrategy::Auto`] found for a scene without portals
/// ([`crate::openings::find_portals`]) and offered its pilot as portals.
#[derive(Clone, Debug, PartialEq)]
pub struct PortalSearch {
    /// Portals found (none outdoors, where the escapes cross no plane of the geometry).
    pub found: usize,
    /// Share of the sky light reaching camera-visible points that crosses none of them.
    pub uncovered: f64,
    /// Rays the search traced.
    pub rays: u64,
    /// Wall-clock time of the search.
    pub time: std::time::Duration,
    /// CPU time of the process during the search (`None` where unknown).
    pub cpu_time: Option<std::time::Duration>,
}

impl fmt::Display for PortalSearch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let plural = if self.found == 1 { "" } else { "s" };
        write!(f, "auto: the scene has no portals; found {} opening{plural} in {:.2} s", self.found, self.time.as_secs_f64())?;
        if let Some(cpu) = self.cpu_time {
            write!(f, " ({:.2} CPU s, {} rays)", cpu.as_secs_f64(), self.rays)?;
        }
        if self.found > 0 {
            write!(f, ", crossed by all but {:.1}% of the sky light reaching the camera, offered to the pilot as portals", 100.0 * self.uncovered)?;
        }
        Ok(())
    }
}

/// A strategy's techniques as seen from one shading point.
pub(crate) struct PointMixture<'a> {
    /// Effective probabilities at the point, one per member of the strategy.
    probabilities: [f32; MAX_MIXTURE],
    /// The members' views, where they can sample at the point.
    views: [Option<TechniqueView<'a>>; MAX_MIXTURE],
    /// Only the dome's own sampling is in effect at the point.
    dome_only: bool,
}

/// A direction sampled by [`DomeSampling::sample_deferred_at`], its pdf yet to complete.
#[derive(Clone, Copy, Debug)]
pub(crate) struct DeferredDomeSample {
    /// Unit direction towards the dome, world space.
    pub(crate) direction: Vec3,
    /// Radiance arriving from it.
    pub(crate) radiance: SampleRadiance,
    /// Its pdf, for [`DomeSampling::deferred_pdf`].
    pub(crate) pdf: DeferredPdf,
}

/// The pdf of a [`DeferredDomeSample`].
#[derive(Clone, Copy, Debug)]
pub(crate) enum DeferredPdf {
    /// Known already (one technique, or the dome's own sampling alone).
    Known(f32),
    /// The mixture's: member `chosen` drew the direction with its own pdf `chosen_pdf`; the
    /// others' densities of `toward` are still to be added.
    Mixture {
        /// The member that sampled.
        chosen: usize,
        /// Its own pdf of the direction.
        chosen_pdf: f32,
        /// The direction, converted for the dome.
        toward: DomeDirection,
    },
}

impl DeferredPdf {
    /// Whether the completed pdf will be positive (the sampling member's is, and the
    /// mixture only adds to it).
    pub(crate) fn is_positive(&self) -> bool {
        match *self {
            DeferredPdf::Known(pdf) | DeferredPdf::Mixture { chosen_pdf: pdf, .. } => pdf > 0.0,
        }
    }
}

impl PointMixture<'_> {
    /// A mixture with no technique (the dome's own sampling alone), to be filled by
    /// [`DomeSampling::update`].
    pub(crate) fn empty() -> Self {
        Self { probabilities: [0.0; MAX_MIXTURE], views: std::array::from_fn(|_| None), dome_only: true }
    }
}

impl DomeSampling {
    /// The dome's own sampling.
    pub fn dome() -> Self {
        Self::default()
    }

    /// A strategy over `portals` for `dome`. With no portals the techniques that need them
    /// are left out (a strategy of nothing else is the dome's own sampling). `portal_weight`
    /// (clamped to [0, 1]) is the portal probability of [`DomeStrategy::Mix`].
    /// [`DomeStrategy::Auto`] starts with the pilot pass's mixture until
    /// [`with_tuning`](Self::with_tuning) sets the chosen one; a learned technique samples
    /// nowhere until [`with_learned_dome`](Self::with_learned_dome) gives it its training.
    pub fn new(strategy: DomeStrategy, portals: PortalSet, dome: &Dome, pick: PortalPick, portal_weight: f32) -> Result<Self, DomeSamplingError> {
        let weights = strategy.preset(dome, portal_weight, !portals.is_empty()).normalized();
        if weights == TechniqueWeights::only(TechniqueKind::Dome) {
            return Ok(Self::dome());
        }
        let resolution = if strategy == DomeStrategy::Auto { PILOT_TABLE_RESOLUTION } else { MASKED_TABLE_RESOLUTION };
        let context = TechniqueContext { portals: &portals, dome, pick, table_resolution: resolution, learned: None };
        let members = build_members(weights, &context, &mut |_| None)?;
        Ok(Self { strategy, portals, pick, members, tuning: None, learned_training: None, portal_search: None })
    }

    /// This strategy with its learned technique (if it has one) sampling `guide`.
    pub fn with_learned_dome(mut self, guide: Option<Arc<Guide>>) -> Self {
        self.learned_training = guide.as_ref().map(|g| g.stats);
        for (technique, _) in &mut self.members {
            if let Technique::Learned(learned) = technique {
                *learned = learned::LearnedDome::new(guide.clone());
            }
        }
        self
    }

    /// This strategy without technique `kind`, the others' probabilities scaled up to sum
    /// to one (the dome's own sampling alone if nothing else is left).
    pub fn without(mut self, kind: TechniqueKind) -> Self {
        if !self.members.iter().any(|(t, _)| t.kind() == kind) {
            return self;
        }
        self.members.retain(|(t, _)| t.kind() != kind);
        let total: f32 = self.members.iter().map(|(_, w)| w).sum();
        if total > 0.0 {
            self.members.iter_mut().for_each(|(_, w)| *w /= total);
        }
        if self.members.iter().all(|(t, _)| t.kind() == TechniqueKind::Dome) {
            self.members.clear();
        }
        self
    }

    /// True when the strategy has a learned technique (trained or not).
    pub fn has_learned(&self) -> bool {
        self.members.iter().any(|(t, _)| t.kind() == TechniqueKind::Learned)
    }

    /// What the learned dome's training built and cost, whether or not `auto`'s pilot then
    /// kept it in the mixture (the training is part of the strategy's set-up either way).
    pub fn learned_training(&self) -> Option<GuideStats> {
        self.learned_training
    }

    /// The learned dome the strategy samples, once trained and while it is in the mixture.
    pub fn learned_dome(&self) -> Option<&Arc<Guide>> {
        self.members.iter().find_map(|(t, _)| match t {
            Technique::Learned(learned) => learned.guide(),
            _ => None,
        })
    }

    /// This strategy with the weights a pilot pass chose (only techniques this strategy
    /// has; see [`super::mixture_tuning::tune`]). The chosen techniques that tabulated
    /// something are built again at full resolution; the others are kept as the pilot built
    /// them (they do not depend on the resolution).
    pub fn with_tuning(mut self, tuning: MixtureTuning, dome: &Dome) -> Result<Self, DomeSamplingError> {
        let mut weights = tuning.weights.normalized();
        for kind in TechniqueKind::ALL {
            if !self.members.iter().any(|(t, _)| t.kind() == kind) {
                weights.0[kind.index()] = 0.0;
            }
        }
        let mut pilot: Vec<Option<Technique>> = std::mem::take(&mut self.members).into_iter().map(|(t, _)| Some(t)).collect();
        let mut reuse = |kind: TechniqueKind| pilot.iter_mut().find(|t| t.as_ref().is_some_and(|t| t.kind() == kind && t.table_count() == 0))?.take();
        let context = TechniqueContext { portals: &self.portals, dome, pick: self.pick, table_resolution: MASKED_TABLE_RESOLUTION, learned: None };
        self.members = build_members(weights.normalized(), &context, &mut reuse)?;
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

    /// How the portal techniques pick a portal among those facing a point.
    pub fn portal_pick(&self) -> PortalPick {
        self.pick
    }

    /// The technique probabilities (before a shading point's unavailable ones are left out).
    pub fn weights(&self) -> TechniqueWeights {
        if self.members.is_empty() {
            return TechniqueWeights::default();
        }
        TechniqueWeights::from_pairs(&self.members.iter().map(|(t, w)| (t.kind(), *w)).collect::<Vec<_>>())
    }

    /// How [`DomeStrategy::Auto`] chose its weights, once it has.
    pub fn tuning(&self) -> Option<&MixtureTuning> {
        self.tuning.as_ref()
    }

    /// The portal search of `auto` in a scene without portals, where one ran.
    pub fn portal_search(&self) -> Option<&PortalSearch> {
        self.portal_search.as_ref()
    }

    /// This strategy, recording that its portals come from `search`.
    pub fn with_portal_search(mut self, search: Option<PortalSearch>) -> Self {
        self.portal_search = search;
        self
    }

    /// Number of tables the techniques tabulated (portal-masked sampling's rectified maps,
    /// one per portal orientation).
    pub fn table_count(&self) -> usize {
        self.members.iter().map(|(t, _)| t.table_count()).sum()
    }

    /// The kind of each member, in the order of a [`PointMixture`]'s slots.
    pub(crate) fn member_kinds(&self) -> impl Iterator<Item = TechniqueKind> + '_ {
        self.members.iter().map(|(t, _)| t.kind())
    }

    /// The techniques at shading point `at`: which can sample there, and their
    /// probabilities.
    pub(crate) fn at(&self, at: &ShadingContext) -> PointMixture<'_> {
        let mut point = PointMixture::empty();
        self.update(&mut point, at);
        point
    }

    /// [`at`](Self::at), written into `point` (in place: a mixture is large).
    pub(crate) fn update<'a>(&'a self, point: &mut PointMixture<'a>, at: &ShadingContext) {
        let PointMixture { probabilities, views, dome_only } = point;
        *probabilities = [0.0; MAX_MIXTURE];
        for (i, (technique, weight)) in self.members.iter().enumerate() {
            technique.update_view(&mut views[i], at);
            if views[i].is_some() {
                probabilities[i] = *weight;
            }
        }
        let total: f32 = probabilities.iter().sum();
        *dome_only = if total > 0.0 {
            probabilities.iter_mut().for_each(|w| *w /= total);
            self.members.iter().zip(probabilities.iter()).any(|((t, _), &w)| t.kind() == TechniqueKind::Dome && w == 1.0)
        } else {
            // Where no technique can sample, the dome's own sampling takes over.
            if let Some(i) = self.members.iter().position(|(t, _)| t.kind() == TechniqueKind::Dome) {
                probabilities[i] = 1.0;
            }
            true
        };
    }

    /// Samples member `i` alone at `point` (if it can sample there): the direction and
    /// that technique's own pdf.
    pub(crate) fn sample_member(&self, dome: &Dome, point: &PointMixture, i: usize, u_select: f32, u: Vec2) -> Option<(Vec3, f32)> {
        self.members[i].0.sample(point.views[i].as_ref()?, dome, u_select, u)
    }

    /// The pdf of member `i` alone producing `d` at `point` (0 where it cannot sample).
    pub(crate) fn member_pdf(&self, dome: &Dome, point: &PointMixture, i: usize, d: &DomeDirection) -> f32 {
        point.views[i].as_ref().map_or(0.0, |view| self.members[i].0.pdf(view, dome, d))
    }

    /// The mixture's pdf of `d` at `point`, with member `skip` (if any) contributing
    /// `skip_pdf` instead of being evaluated.
    fn mixture_pdf(&self, dome: &Dome, point: &PointMixture, d: &DomeDirection, skip: Option<(usize, f32)>) -> f32 {
        (0..self.members.len())
            .map(|i| {
                let w = point.probabilities[i];
                if w == 0.0 {
                    0.0
                } else if let Some((_, pdf)) = skip.filter(|(s, _)| *s == i) {
                    w * pdf
                } else {
                    w * self.member_pdf(dome, point, i, d)
                }
            })
            .sum()
    }

    /// Samples a direction towards the dome from shading point `at`.
    pub fn sample(&self, dome: &Dome, at: &ShadingContext, u_select: f32, u: Vec2) -> Option<DomeSample> {
        self.sample_at(dome, &self.at(at), u_select, u)
    }

    /// Starts loading what the dome's own sampling with `u` reads first into the cache (a
    /// hint: no effect on any result), where this strategy may use it.
    #[inline]
    pub(crate) fn prefetch(&self, dome: &Dome, u: Vec2) {
        if self.uses_dome_sampling() {
            dome.prefetch_sample(u);
        }
    }

    /// The second step of [`prefetch`](Self::prefetch), once its loads have arrived.
    #[inline]
    pub(crate) fn prefetch_cells(&self, dome: &Dome, u: Vec2) {
        if self.uses_dome_sampling() {
            dome.prefetch_sample_cells(u);
        }
    }

    /// Whether the dome's own sampling is one of this strategy's techniques.
    #[inline]
    fn uses_dome_sampling(&self) -> bool {
        self.members.is_empty() || self.members.iter().any(|(t, _)| matches!(t, Technique::Dome(_)))
    }

    /// [`sample`](Self::sample) with the techniques at `p` already computed ([`at`](Self::at)).
    pub(crate) fn sample_at(&self, dome: &Dome, point: &PointMixture, u_select: f32, u: Vec2) -> Option<DomeSample> {
        let s = self.sample_deferred_at(dome, point, u_select, u)?;
        Some(DomeSample { direction: s.direction, pdf: self.deferred_pdf(dome, point, &s.pdf), radiance: s.radiance })
    }

    /// [`sample_at`](Self::sample_at) with the pdf left for [`deferred_pdf`](Self::deferred_pdf)
    /// to complete: next-event estimation needs it only where the sample's shadow ray is
    /// free, and the other techniques' densities read tables (the dome's) that load while
    /// the shadow ray is traced.
    pub(crate) fn sample_deferred_at(&self, dome: &Dome, point: &PointMixture, u_select: f32, u: Vec2) -> Option<DeferredDomeSample> {
        if point.dome_only {
            return dome.sample(u).map(|s| DeferredDomeSample { direction: s.direction, radiance: s.radiance, pdf: DeferredPdf::Known(s.pdf) });
        }
        // Pick a member by inverting the cumulative probabilities; the rest of `u_select`
        // picks the portal within the technique.
        // (The last member with a probability also catches what rounding leaves over.)
        let (mut start, mut chosen) = (0.0, (0, 0.0));
        for (i, &w) in point.probabilities.iter().enumerate().take(self.members.len()) {
            if w > 0.0 {
                chosen = (i, start);
                if u_select < start + w {
                    break;
                }
                start += w;
            }
        }
        let (chosen, start) = chosen;
        let w = point.probabilities[chosen];
        let u_rest = ((u_select - start) / w).clamp(0.0, 1.0 - f32::EPSILON / 2.0);
        let (direction, pdf) = self.sample_member(dome, point, chosen, u_rest, u)?;
        if w == 1.0 {
            // Converted only if the shadow ray is free.
            return Some(DeferredDomeSample { direction, radiance: SampleRadiance::Towards(direction), pdf: DeferredPdf::Known(pdf) });
        }
        // The other members' pdfs need the direction's map coordinates (the dome's), and so
        // will its radiance: converted once, and both look-ups started now.
        let toward = dome.towards(direction);
        dome.prefetch_towards(&toward);
        Some(DeferredDomeSample { direction, radiance: dome.sample_radiance(&toward), pdf: DeferredPdf::Mixture { chosen, chosen_pdf: pdf, toward } })
    }

    /// The mixture's pdf of a [`sample_deferred_at`](Self::sample_deferred_at) at `point`
    /// (the same point).
    pub(crate) fn deferred_pdf(&self, dome: &Dome, point: &PointMixture, pdf: &DeferredPdf) -> f32 {
        match *pdf {
            DeferredPdf::Known(pdf) => pdf,
            DeferredPdf::Mixture { chosen, chosen_pdf, toward } => self.mixture_pdf(dome, point, &toward, Some((chosen, chosen_pdf))),
        }
    }

    /// Solid-angle pdf of [`DomeSampling::sample`] producing `d` at shading point `at`.
    pub fn pdf(&self, dome: &Dome, at: &ShadingContext, d: Vec3) -> f32 {
        self.pdf_at(dome, &self.at(at), d)
    }

    /// [`pdf`](Self::pdf) with the techniques at `p` already computed ([`at`](Self::at)).
    pub(crate) fn pdf_at(&self, dome: &Dome, point: &PointMixture, d: Vec3) -> f32 {
        self.pdf_towards_at(dome, point, &dome.towards(d))
    }

    /// [`pdf_at`](Self::pdf_at) of a direction converted for the dome.
    pub(crate) fn pdf_towards_at(&self, dome: &Dome, point: &PointMixture, d: &DomeDirection) -> f32 {
        if point.dome_only {
            return dome.pdf_towards(d);
        }
        self.mixture_pdf(dome, point, d, None)
    }
}

impl PointMixture<'_> {
    /// The effective probability of member `i` at the point.
    pub(crate) fn probability(&self, i: usize) -> f32 {
        self.probabilities[i]
    }
}

/// The techniques of `weights` (normalised) built for `context`, in mixture order, taking
/// those `reuse` gives instead of building them; none for the dome's own sampling alone.
fn build_members(
    weights: TechniqueWeights,
    context: &TechniqueContext<'_>,
    reuse: &mut dyn FnMut(TechniqueKind) -> Option<Technique>,
) -> Result<Vec<(Technique, f32)>, DomeSamplingError> {
    let members: Vec<(TechniqueKind, f32)> = weights.members().collect();
    if let Some(&(kind, _)) = members.iter().find(|(k, _)| k.needs_portals() && context.portals.is_empty()) {
        return Err(DomeSamplingError::NoPortals(kind.name()));
    }
    if members.len() > MAX_MIXTURE {
        return Err(DomeSamplingError::TooManyTechniques(members.len()));
    }
    if members == [(TechniqueKind::Dome, 1.0)] {
        return Ok(Vec::new());
    }
    members.into_iter().map(|(kind, w)| Ok((reuse(kind).map_or_else(|| Technique::build(kind, context), Ok)?, w))).collect()
}
