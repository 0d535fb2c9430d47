//! The learned dome as a mixture technique: directions from the directional quadtree that
//! training learned, for the shading point's region and orientation class, from the dome
//! radiance next-event and escaping BSDF samples found unoccluded there
//! ([`crate::integrator::guiding`], [`Learn::Dome`](crate::integrator::guiding::Learn::Dome)).
//! Vevoda et al. 2018 and LuxCore's visibility cache learn the same quantity. Where nothing
//! was learned the technique cannot sample and the mixture's other members take its share;
//! where the quadtree has no density (a direction training never saw lit) the dome's own
//! share of [`DomeStrategy::Learned`](super::DomeStrategy::Learned) and BSDF sampling still
//! reach it, so the estimate stays unbiased.

use std::sync::Arc;

use glam::{Vec2, Vec3};

use super::technique::{DomeTechnique, ShadingContext, TechniqueContext, TechniqueCost, TechniqueKind};
use super::DomeSamplingError;
use crate::integrator::guiding::quadtree::DirectionalQuadtree;
use crate::integrator::guiding::{orientation, Guide};
use crate::lights::{Dome, DomeDirection};

/// Not fitted as the portal techniques' are: the learned-dome bench
/// (docs/bench/learned-dome) measured 1.1-1.55x the dome's cost per sample at a learned
/// share of one half, most of it the dearer unoccluded shadow rays that any technique which
/// finds the sky pays; the look-up of the point's region is paid at every vertex.
pub const COST: TechniqueCost = TechniqueCost { per_portal: 0.0, per_vertex: 0.05, per_sample: 0.3 };

/// The learned dome (none before training).
#[derive(Clone, Debug, Default)]
pub struct LearnedDome {
    guide: Option<Arc<Guide>>,
}

impl PartialEq for LearnedDome {
    /// The same trained guide (guides are compared by identity: they are large and frozen).
    fn eq(&self, other: &Self) -> bool {
        match (&self.guide, &other.guide) {
            (Some(a), Some(b)) => Arc::ptr_eq(a, b),
            (None, None) => true,
            _ => false,
        }
    }
}

impl LearnedDome {
    /// The technique sampling `guide`.
    pub(crate) fn new(guide: Option<Arc<Guide>>) -> Self {
        Self { guide }
    }

    /// The trained guide, if any.
    pub(crate) fn guide(&self) -> Option<&Arc<Guide>> {
        self.guide.as_ref()
    }
}

impl DomeTechnique for LearnedDome {
    type View<'a> = &'a DirectionalQuadtree;

    fn build(_kind: TechniqueKind, context: &TechniqueContext<'_>) -> Result<Self, DomeSamplingError> {
        Ok(Self::new(context.learned.cloned()))
    }

    fn view(&self, at: &ShadingContext) -> Option<&DirectionalQuadtree> {
        self.guide.as_deref()?.at(at.p, orientation(at.n))
    }

    fn sample(&self, view: &&DirectionalQuadtree, _dome: &Dome, _u_select: f32, u: Vec2) -> Option<(Vec3, f32)> {
        view.sample(u)
    }

    fn pdf(&self, view: &&DirectionalQuadtree, _dome: &Dome, d: &DomeDirection) -> f32 {
        view.pdf(d.d)
    }
}
