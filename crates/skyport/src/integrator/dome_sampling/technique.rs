//! The interface every dome technique implements, and the list of techniques.
//!
//! A technique samples directions towards the dome from a shading point and evaluates the
//! solid-angle density of any direction. It is built once per render
//! ([`DomeTechnique::build`]), and seen once per shading point ([`DomeTechnique::view`]):
//! whatever the point's samples and pdfs share (each portal's spherical rectangle, a window
//! in a rectified table, the learned distribution of the point's region) is computed there,
//! once. Adding a technique is one file
//! implementing [`DomeTechnique`] (declared with `mod` in `dome_sampling/mod.rs`) and one line
//! in the list at the end of this module; the CLI's `--dome-sampling`, the strategy list and
//! the pilot's cost model pick it up from there.

use std::sync::Arc;

use glam::{Vec2, Vec3};
use portal_sampling::{PortalSet, Viewpoint};

use super::{DomeSamplingError, PortalPick};
use crate::integrator::guiding::Guide;
use crate::lights::{Dome, DomeDirection};

/// A shading point as the dome techniques see it (pbrt-v4's `LightSampleContext`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadingContext {
    /// The point.
    pub p: Vec3,
    /// Its geometric normal, turned to the side the path arrives from.
    pub n: Vec3,
    /// Whether the material there only reflects: then no light reaches the path from
    /// behind the tangent plane, and portal techniques leave out the portals wholly behind
    /// it (sampling them would only draw directions of zero contribution).
    pub reflects_only: bool,
}

impl ShadingContext {
    /// Where portals are seen from at this point.
    #[inline]
    pub fn viewpoint(&self) -> Viewpoint {
        if self.reflects_only {
            Viewpoint::on_reflector(self.p, self.n)
        } else {
            Viewpoint::point(self.p)
        }
    }
}

/// What a technique may use when it is built.
#[derive(Clone, Copy)]
pub struct TechniqueContext<'a> {
    /// The scene's valid portals (not empty where a technique that
    /// [`needs_portals`](TechniqueKind::needs_portals) is built).
    pub portals: &'a PortalSet,
    /// The dome.
    pub dome: &'a Dome,
    /// How portal techniques pick among several portals.
    pub pick: PortalPick,
    /// Resolution of tabulated techniques' tables (portal-masked sampling's rectified maps).
    pub table_resolution: [usize; 2],
    /// The learned dome, once trained (`None` before: the learned technique then samples
    /// nowhere).
    pub learned: Option<&'a Arc<Guide>>,
}

/// The cost model of [`DomeStrategy::Auto`](super::DomeStrategy::Auto)'s pilot, relative to
/// a path sample that uses the dome's own sampling (see `mixture_tuning`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TechniqueCost {
    /// Paid at every sample once the technique is in the mixture, per portal: every sample
    /// evaluates its pdf, which needs each portal's view of the shading point.
    pub per_portal: f64,
    /// Paid at every sample once the technique is in the mixture, whatever the portals (the
    /// learned dome's look-up of the point's region).
    pub per_vertex: f64,
    /// Paid by each sample the technique draws: its own work and its shadow ray's.
    pub per_sample: f64,
}

/// One way of sampling the dome for next-event estimation.
pub trait DomeTechnique: Sized {
    /// What the technique computes once per shading point.
    type View<'a>
    where
        Self: 'a;

    /// Builds the technique as `kind` for a scene. Errors if a table cannot be built.
    fn build(kind: TechniqueKind, context: &TechniqueContext<'_>) -> Result<Self, DomeSamplingError>;

    /// The technique at shading point `at`, or `None` where it cannot sample there (no
    /// portal faces the point or rises above its horizon, no energy shows through them,
    /// nothing was learned there).
    fn view<'a>(&'a self, at: &ShadingContext) -> Option<Self::View<'a>>;

    /// [`view`](Self::view) written over `view` (this technique's view of an earlier point),
    /// false where the technique cannot sample at `p` (then `view` is left unspecified).
    /// Techniques whose views are large refill them in place instead of building and moving
    /// a new one per shading point.
    fn refill_view<'a>(&'a self, view: &mut Self::View<'a>, at: &ShadingContext) -> bool {
        match self.view(at) {
            Some(v) => {
                *view = v;
                true
            }
            None => false,
        }
    }

    /// A direction and this technique's own solid-angle pdf of it; `u_select` chooses among
    /// parts (portals), `u` warps within one.
    fn sample(&self, view: &Self::View<'_>, dome: &Dome, u_select: f32, u: Vec2) -> Option<(Vec3, f32)>;

    /// This technique's solid-angle pdf of producing unit direction `d` (converted for the
    /// dome once, whatever the number of techniques) at the view's point.
    fn pdf(&self, view: &Self::View<'_>, dome: &Dome, d: &DomeDirection) -> f32;

    /// Number of tables the technique tabulated (for messages; 0 for analytic techniques).
    fn table_count(&self) -> usize {
        0
    }
}

/// Declares the technique list: the kinds, their names and costs, and enum dispatch over the
/// techniques and their per-point views.
macro_rules! dome_techniques {
    ($( $(#[$doc:meta])* $kind:ident: $ty:ty, $name:literal, $cost:expr, portals: $portals:literal; )*) => {
        /// The dome techniques, in mixture order: the order in which a mixture's random
        /// number picks them and sums their pdfs.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum TechniqueKind {
            $( $(#[$doc])* $kind, )*
        }

        /// Number of dome techniques.
        pub const TECHNIQUE_COUNT: usize = [$(TechniqueKind::$kind),*].len();

        impl TechniqueKind {
            /// Every technique, in mixture order.
            pub const ALL: [TechniqueKind; TECHNIQUE_COUNT] = [$(TechniqueKind::$kind),*];

            /// The name (the CLI's `--dome-sampling` for the technique alone).
            pub fn name(self) -> &'static str {
                match self { $( TechniqueKind::$kind => $name, )* }
            }

            /// The technique's cost in [`DomeStrategy::Auto`](super::DomeStrategy::Auto)'s model.
            pub fn cost(self) -> TechniqueCost {
                match self { $( TechniqueKind::$kind => $cost, )* }
            }

            /// True when the technique samples the scene's portals (so that without portals
            /// it is left out of every mixture).
            pub fn needs_portals(self) -> bool {
                match self { $( TechniqueKind::$kind => $portals, )* }
            }

            /// Position in [`TechniqueKind::ALL`].
            pub fn index(self) -> usize {
                self as usize
            }
        }

        /// A built technique.
        #[derive(Clone, Debug, PartialEq)]
        pub(crate) enum Technique {
            $( $kind($ty), )*
        }

        /// A technique seen from one shading point.
        pub(crate) enum TechniqueView<'a> {
            $( $kind(<$ty as DomeTechnique>::View<'a>), )*
        }

        impl Technique {
            pub(crate) fn build(kind: TechniqueKind, context: &TechniqueContext<'_>) -> Result<Technique, DomeSamplingError> {
                Ok(match kind { $( TechniqueKind::$kind => Technique::$kind(<$ty as DomeTechnique>::build(kind, context)?), )* })
            }

            pub(crate) fn kind(&self) -> TechniqueKind {
                match self { $( Technique::$kind(_) => TechniqueKind::$kind, )* }
            }

            pub(crate) fn table_count(&self) -> usize {
                match self { $( Technique::$kind(t) => t.table_count(), )* }
            }

            pub(crate) fn view(&self, at: &ShadingContext) -> Option<TechniqueView<'_>> {
                match self { $( Technique::$kind(t) => t.view(at).map(TechniqueView::$kind), )* }
            }

            /// [`Technique::view`] written into `slot`, in place where it already holds this
            /// technique's view (see [`DomeTechnique::refill_view`]).
            pub(crate) fn update_view<'a>(&'a self, slot: &mut Option<TechniqueView<'a>>, at: &ShadingContext) {
                let refilled = match (self, slot.as_mut()) {
                    $( (Technique::$kind(t), Some(TechniqueView::$kind(v))) => Some(t.refill_view(v, at)), )*
                    _ => None,
                };
                match refilled {
                    Some(true) => {}
                    Some(false) => *slot = None,
                    None => *slot = self.view(at),
                }
            }

            pub(crate) fn sample(&self, view: &TechniqueView<'_>, dome: &Dome, u_select: f32, u: Vec2) -> Option<(Vec3, f32)> {
                match (self, view) {
                    $( (Technique::$kind(t), TechniqueView::$kind(v)) => t.sample(v, dome, u_select, u), )*
                    _ => None,
                }
            }

            pub(crate) fn pdf(&self, view: &TechniqueView<'_>, dome: &Dome, d: &DomeDirection) -> f32 {
                match (self, view) {
                    $( (Technique::$kind(t), TechniqueView::$kind(v)) => t.pdf(v, dome, d), )*
                    _ => 0.0,
                }
            }
        }
    };
}

dome_techniques! {
    /// A point uniform on a portal's area, pdf `p_A |v|^3 / (v . n)`.
    PortalArea: super::portal::PortalTechnique, "portal-area", super::portal::AREA_COST, portals: true;
    /// Uniform in the solid angle of a portal (Urena et al. 2013).
    PortalSolidAngle: super::portal::PortalTechnique, "portal-solid-angle", super::portal::SOLID_ANGLE_COST, portals: true;
    /// Directions through a portal with density proportional to the dome's luminance inside
    /// the portal's window of the rectified map (Bitterli et al. 2015).
    PortalMasked: super::portal_masked::PortalMasked, "portal-masked", super::portal_masked::COST, portals: true;
    /// Directions from the distribution learned before the image of where the dome is seen
    /// unoccluded from the point's region and orientation ([`super::super::guiding`]).
    Learned: super::learned::LearnedDome, "learned", super::learned::COST, portals: false;
    /// The dome's own sampling: uniform sphere for a constant dome, the image distribution
    /// for an env map.
    Dome: super::dome_own::DomeOwn, "dome", super::dome_own::COST, portals: false;
}
