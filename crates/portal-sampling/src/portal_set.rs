//! Several portals: choosing one per sample and the combined density of a direction.

use crate::float::unit_interval;
use crate::portal::{Portal, PortalSample, PortalStrategy, PortalView};
use glam::{Vec2, Vec3};

/// How [`PortalSet`] picks the portal to sample at a shading point. Portals that do not
/// face the point always get probability 0, and probabilities are normalised over the
/// facing ones only (dividing by the total number of portals would lose energy).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PortalSelection<'a> {
    /// Equal probability for every facing portal: the simple baseline.
    Uniform,
    /// Probability proportional to the solid angle each facing portal subtends.
    SolidAngle,
    /// Probability proportional to `solid_angle_i × weights[i]`, e.g. with `weights[i]`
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

    /// Calls `f` with every portal's view from `p` (`None` where it does not face `p`),
    /// kept on the stack for small sets.
    fn with_views<R>(
        &self,
        p: Vec3,
        with_solid_angle: bool,
        f: impl FnOnce(&[Option<PortalView>]) -> R,
    ) -> R {
        const INLINE: usize = 8;
        let view = |portal: &Portal| portal.view(p, with_solid_angle);
        if self.portals.len() <= INLINE {
            let mut views = [None; INLINE];
            for (slot, portal) in views.iter_mut().zip(&self.portals) {
                *slot = view(portal);
            }
            f(&views[..self.portals.len()])
        } else {
            f(&self.portals.iter().map(view).collect::<Vec<_>>())
        }
    }

    /// Views from `p` with what `strategy` and `selection` need, their selection weights
    /// and total, passed to `f`; `None` if nothing can be selected.
    fn with_weighted_views<R>(
        &self,
        p: Vec3,
        strategy: PortalStrategy,
        selection: PortalSelection,
        f: impl FnOnce(&[Option<PortalView>], &dyn Fn(usize) -> f32, f32) -> Option<R>,
    ) -> Option<R> {
        if let PortalSelection::SolidAngleWeighted(weights) = selection {
            if weights.len() != self.portals.len() {
                return None;
            }
        }
        let with_solid_angle =
            strategy == PortalStrategy::SolidAngle || selection != PortalSelection::Uniform;
        self.with_views(p, with_solid_angle, |views| {
            let weight = |index: usize| selection_weight(selection, index, views[index].as_ref());
            let total: f32 = (0..views.len()).map(weight).sum();
            if total > 0.0 && total.is_finite() {
                f(views, &weight, total)
            } else {
                None
            }
        })
    }

    /// Probability of selecting portal `index` at `p` (the strategy does not matter).
    pub fn selection_probability(&self, p: Vec3, selection: PortalSelection, index: usize) -> f32 {
        if index >= self.portals.len() {
            return 0.0;
        }
        self.with_weighted_views(p, PortalStrategy::Area, selection, |_, weight, total| {
            Some(weight(index) / total)
        })
        .unwrap_or(0.0)
    }

    /// Picks a portal with `u_select` (by inverting the cumulative selection weights, so
    /// stratification of `u_select` carries over) and samples it with `u`. The returned pdf
    /// is the combined density of the direction, `Σ_i P(i | p) · pdf_i(direction)` over all
    /// portals it passes through, exactly as [`pdf`](Self::pdf) returns it. `None` if no
    /// portal can be selected at `p`.
    pub fn sample(
        &self,
        p: Vec3,
        strategy: PortalStrategy,
        selection: PortalSelection,
        u_select: f32,
        u: Vec2,
    ) -> Option<PortalSample> {
        self.with_weighted_views(p, strategy, selection, |views, weight, total| {
            let target = unit_interval(u_select) * total;
            let mut cumulative = 0.0;
            let mut chosen = None;
            for index in 0..views.len() {
                let w = weight(index);
                if w > 0.0 {
                    cumulative += w;
                    chosen = Some((index, w));
                    if target < cumulative {
                        break;
                    }
                }
            }
            let (chosen, chosen_weight) = chosen?;
            let mut sample = views[chosen]?.sample(&self.portals[chosen], strategy, u);
            // The chosen portal contributes its own (exact) sample pdf; the others if hit.
            let mut weighted_pdf = chosen_weight * sample.pdf;
            for (index, (view, portal)) in views.iter().zip(&self.portals).enumerate() {
                if let Some(view) = view.filter(|_| index != chosen) {
                    weighted_pdf += weight(index) * view.pdf(portal, sample.direction, strategy);
                }
            }
            sample.pdf = weighted_pdf / total;
            Some(sample)
        })
    }

    /// Combined solid-angle density with which [`sample`](Self::sample) produces the unit
    /// `direction` from `p`; 0 if it passes through no portal facing `p`.
    pub fn pdf(
        &self,
        p: Vec3,
        direction: Vec3,
        strategy: PortalStrategy,
        selection: PortalSelection,
    ) -> f32 {
        self.with_weighted_views(p, strategy, selection, |views, weight, total| {
            let weighted_pdf: f32 = views
                .iter()
                .zip(&self.portals)
                .enumerate()
                .filter_map(|(index, (view, portal))| {
                    Some(weight(index) * view.as_ref()?.pdf(portal, direction, strategy))
                })
                .sum();
            Some(weighted_pdf / total)
        })
        .unwrap_or(0.0)
    }
}

/// Unnormalised selection weight of portal `index` given its view (0 if it does not face
/// the point, and for zero, negative, NaN or infinite weights).
#[inline]
fn selection_weight(selection: PortalSelection, index: usize, view: Option<&PortalView>) -> f32 {
    let Some(view) = view else {
        return 0.0;
    };
    let weight = match selection {
        PortalSelection::Uniform => 1.0,
        PortalSelection::SolidAngle => view.solid_angle(),
        PortalSelection::SolidAngleWeighted(weights) => view.solid_angle() * weights[index],
    };
    if weight > 0.0 && weight.is_finite() {
        weight
    } else {
        0.0
    }
}
