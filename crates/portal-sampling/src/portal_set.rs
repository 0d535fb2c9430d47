//! Several portals: choosing one per sample and the combined density of a direction.

use crate::float::unit_interval;
use crate::per_portal::PerPortal;
use crate::portal::{Portal, PortalSample, PortalStrategy, PortalView, Viewpoint};
use glam::{Vec2, Vec3};

/// How [`PortalSet`] picks the portal to sample at a shading point. Portals that do not
/// face the point always get probability 0, and probabilities are normalised over the
/// facing ones only (dividing by the total number of portals would lose energy).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PortalSelection<'a> {
    /// Equal probability for every facing portal: the simple baseline.
    Uniform,
    /// Probability proportional to the solid angle each facing portal subtends, as
    /// [`Portal::solid_angle_estimate`] estimates it: the exact one, for every portal at
    /// every shading point, took 13% of a living-room render with five portals, and the
    /// estimate raises the variance of its direct light by under 1%.
    SolidAngle,
    /// Probability proportional to `solid_angle_i × weights[i]` (the estimate, as for
    /// [`SolidAngle`](Self::SolidAngle)), e.g. with `weights[i]`
    /// the mean dome radiance seen through portal `i`. Needs one weight per portal
    /// (otherwise nothing is sampled and every pdf is 0); negative, NaN or infinite weights
    /// count as 0.
    SolidAngleWeighted(&'a [f32]),
}

/// A collection of portals sampled together.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PortalSet {
    portals: Vec<Portal>,
}

impl PortalSet {
    /// Wraps the portals (possibly none: then nothing is ever sampled).
    pub fn new(portals: Vec<Portal>) -> Self {
        Self { portals }
    }

    /// The portals, in the order weights refer to them.
    pub fn portals(&self) -> &[Portal] {
        &self.portals
    }

    /// Number of portals.
    pub fn len(&self) -> usize {
        self.portals.len()
    }

    /// Whether the set has no portals.
    pub fn is_empty(&self) -> bool {
        self.portals.is_empty()
    }

    /// The portals as seen from `from` (a point, or a [`Viewpoint`] whose horizon leaves
    /// out the portals wholly behind it) with what `strategy` and `selection` need:
    /// computed once, then sampled and evaluated as often as needed (a renderer asks for
    /// the pdf of the same point's directions several times).
    pub fn at(&self, from: impl Into<Viewpoint>, strategy: PortalStrategy, selection: PortalSelection) -> PortalViews<'_> {
        let mut views = PortalViews {
            set: self,
            strategy,
            views: PerPortal::collect(0, |_| None),
            total: 0.0,
        };
        self.refill(&mut views, from, strategy, selection);
        views
    }

    /// [`at`](Self::at), written into `views` (a view of this set, of an earlier point) in
    /// place: the views of every portal are hundreds of bytes, which building and moving a
    /// new [`PortalViews`] per shading point would copy several times.
    ///
    /// # Panics
    /// When `views` belongs to another set.
    pub fn refill<'a>(&'a self, views: &mut PortalViews<'a>, from: impl Into<Viewpoint>, strategy: PortalStrategy, selection: PortalSelection) {
        let from = from.into();
        assert!(std::ptr::eq(views.set, self), "PortalSet::refill: the views belong to another set");
        let usable = match selection {
            PortalSelection::SolidAngleWeighted(weights) => weights.len() == self.portals.len(),
            _ => true,
        };
        let with_local = strategy == PortalStrategy::SolidAngle;
        views.views.refill(if usable { self.portals.len() } else { 0 }, |index| {
            let portal = &self.portals[index];
            if from.hides(portal) {
                return None;
            }
            let view = portal.view(from.p, with_local)?;
            let weight = selection_weight(selection, index, portal, &view);
            (weight > 0.0).then_some((view, weight))
        });
        let total: f32 = views.views.as_slice().iter().flatten().map(|(_, w)| w).sum();
        views.strategy = strategy;
        views.total = if total > 0.0 && total.is_finite() { total } else { 0.0 };
    }

    /// Probability of selecting portal `index` seen from `from` (the strategy does not
    /// matter).
    pub fn selection_probability(&self, from: impl Into<Viewpoint>, selection: PortalSelection, index: usize) -> f32 {
        self.at(from, PortalStrategy::Area, selection).selection_probability(index)
    }

    /// Picks a portal with `u_select` and samples it with `u` ([`PortalViews::sample`]).
    pub fn sample(
        &self,
        from: impl Into<Viewpoint>,
        strategy: PortalStrategy,
        selection: PortalSelection,
        u_select: f32,
        u: Vec2,
    ) -> Option<PortalSample> {
        self.at(from, strategy, selection).sample(u_select, u)
    }

    /// Combined solid-angle density with which [`sample`](Self::sample) produces the unit
    /// `direction` from `from`; 0 if it passes through no portal facing it (and, with a
    /// horizon, rising above it).
    pub fn pdf(
        &self,
        from: impl Into<Viewpoint>,
        direction: Vec3,
        strategy: PortalStrategy,
        selection: PortalSelection,
    ) -> f32 {
        self.at(from, strategy, selection).pdf(direction)
    }
}

/// The portals of a [`PortalSet`] seen from one shading point ([`PortalSet::at`]): each
/// selectable portal's view and selection weight (none where a portal does not face the
/// point or has weight 0).
#[derive(Clone, Debug)]
pub struct PortalViews<'a> {
    set: &'a PortalSet,
    strategy: PortalStrategy,
    views: PerPortal<(PortalView, f32)>,
    /// Sum of the selection weights (0 if nothing can be selected).
    total: f32,
}

impl PortalViews<'_> {
    /// Whether nothing can be sampled from this point: then [`sample`](Self::sample) is
    /// `None` and every pdf is 0.
    pub fn is_empty(&self) -> bool {
        self.total <= 0.0
    }

    /// Probability of selecting portal `index`.
    pub fn selection_probability(&self, index: usize) -> f32 {
        match self.views.as_slice().get(index) {
            Some(Some((_, weight))) if !self.is_empty() => weight / self.total,
            _ => 0.0,
        }
    }

    /// Picks a portal with `u_select` (by inverting the cumulative selection weights, so
    /// stratification of `u_select` carries over) and samples it with `u`. The returned pdf
    /// is the combined density of the direction, `Σ_i P(i | p) · pdf_i(direction)` over all
    /// portals it passes through, exactly as [`pdf`](Self::pdf) returns it. `None` if no
    /// portal can be selected.
    pub fn sample(&self, u_select: f32, u: Vec2) -> Option<PortalSample> {
        if self.is_empty() {
            return None;
        }
        let views = self.views.as_slice();
        let target = unit_interval(u_select) * self.total;
        let mut cumulative = 0.0;
        let mut chosen = None;
        for (index, entry) in views.iter().enumerate() {
            if let Some((view, weight)) = entry {
                cumulative += weight;
                chosen = Some((index, view, *weight));
                if target < cumulative {
                    break;
                }
            }
        }
        let (chosen, view, chosen_weight) = chosen?;
        let portals = &self.set.portals;
        let mut sample = view.sample(&portals[chosen], self.strategy, u);
        // The chosen portal contributes its own (exact) sample pdf; the others if hit.
        let mut weighted_pdf = chosen_weight * sample.pdf;
        for (index, (entry, portal)) in views.iter().zip(portals).enumerate() {
            if let Some((view, weight)) = entry.as_ref().filter(|_| index != chosen) {
                weighted_pdf += weight * view.pdf(portal, sample.direction, self.strategy);
            }
        }
        sample.pdf = weighted_pdf / self.total;
        Some(sample)
    }

    /// Combined solid-angle density with which [`sample`](Self::sample) produces the unit
    /// `direction`; 0 if it passes through no selectable portal.
    pub fn pdf(&self, direction: Vec3) -> f32 {
        if self.is_empty() {
            return 0.0;
        }
        let weighted_pdf: f32 = self
            .views
            .as_slice()
            .iter()
            .zip(&self.set.portals)
            .filter_map(|(entry, portal)| {
                let (view, weight) = entry.as_ref()?;
                Some(weight * view.pdf(portal, direction, self.strategy))
            })
            .sum();
        weighted_pdf / self.total
    }
}

/// Unnormalised selection weight of portal `index` given its view (0 for zero, negative,
/// NaN or infinite weights).
#[inline]
fn selection_weight(selection: PortalSelection, index: usize, portal: &Portal, view: &PortalView) -> f32 {
    let weight = match selection {
        PortalSelection::Uniform => 1.0,
        PortalSelection::SolidAngle => view.solid_angle_estimate(portal),
        PortalSelection::SolidAngleWeighted(weights) => view.solid_angle_estimate(portal) * weights[index],
    };
    if weight > 0.0 && weight.is_finite() {
        weight
    } else {
        0.0
    }
}
