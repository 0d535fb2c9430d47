//! Portal-masked environment sampling (Bitterli, Novák, Jarosz 2015): directions through a
//! portal with density proportional to the environment's luminance inside the portal's
//! window of the rectified map ([`crate::rectified`]), for one portal or several.

use crate::distribution::DistributionError;
use crate::float::unit_interval;
use crate::per_portal::PerPortal;
use crate::portal::{Portal, PortalSample, Viewpoint};
use crate::rectified::{jacobian, rectify, unrectify, RectifiedEnvMap};
use crate::summed_area::Window;
use glam::{Vec2, Vec3};
use std::f32::consts::PI;
use std::fmt;
use std::sync::Arc;

/// Why a masked environment sampler could not be built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MaskedEnvError {
    /// The table resolution is zero along an axis, or its texel count overflows.
    ZeroResolution,
    /// The frame is not orthonormal and right-handed (to 1e-4), or not finite.
    InvalidFrame,
    /// The luminance callback returned a negative, NaN or infinite value.
    InvalidLuminance {
        /// World direction it was evaluated at.
        direction: Vec3,
        /// What it returned.
        value: f32,
    },
    /// The tabulated values could not form a distribution (e.g. `L·J` overflowed).
    Table(DistributionError),
    /// The portal's orientation differs from the map's.
    OrientationMismatch,
}

impl fmt::Display for MaskedEnvError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::ZeroResolution => write!(f, "rectified map resolution must be positive"),
            Self::InvalidFrame => write!(f, "portal frame is not orthonormal and right-handed"),
            Self::InvalidLuminance { direction, value } => {
                write!(
                    f,
                    "luminance {value} towards {direction} is negative or not finite"
                )
            }
            Self::Table(error) => write!(f, "rectified table: {error}"),
            Self::OrientationMismatch => {
                write!(f, "portal orientation does not match the rectified map")
            }
        }
    }
}

impl std::error::Error for MaskedEnvError {}

/// A portal as seen from a shading point that faces it and sees tabulated energy through it.
#[derive(Clone, Copy, Debug, PartialEq)]
struct MaskedView {
    origin: Vec3,
    window: Window,
    /// `∫_window L J ds dt` over the table: proportional to the energy seen through the portal.
    energy: f64,
}

/// A portal sampled with density proportional to the tabulated environment luminance
/// visible through it. The rectified map may be shared with other portals of the same
/// orientation.
#[derive(Clone, Debug, PartialEq)]
pub struct MaskedEnvPortal {
    portal: Portal,
    map: Arc<RectifiedEnvMap>,
}

impl MaskedEnvPortal {
    /// Pairs a portal with a map of its orientation ([`RectifiedEnvMap::matches`]).
    pub fn new(portal: Portal, map: Arc<RectifiedEnvMap>) -> Result<Self, MaskedEnvError> {
        if map.matches(&portal) {
            Ok(Self { portal, map })
        } else {
            Err(MaskedEnvError::OrientationMismatch)
        }
    }

    /// Builds the portal's own map ([`RectifiedEnvMap::for_portal`]).
    pub fn build(
        portal: Portal,
        resolution: [usize; 2],
        luminance: impl Fn(Vec3) -> f32,
    ) -> Result<Self, MaskedEnvError> {
        let map = RectifiedEnvMap::for_portal(&portal, resolution, luminance)?;
        Self::new(portal, Arc::new(map))
    }

    /// The portal.
    pub fn portal(&self) -> &Portal {
        &self.portal
    }

    /// The rectified map it samples.
    pub fn map(&self) -> &Arc<RectifiedEnvMap> {
        &self.map
    }

    /// The portal's window in the map's rectified coordinates seen from `p`, if `p` faces it.
    pub fn window(&self, p: Vec3) -> Option<Window> {
        if !self.portal.faces(p) {
            return None;
        }
        self.map.window(&self.portal, p)
    }

    /// Tabulated energy visible through the portal from `p`: `∫_window L J ds dt`, which
    /// approximates `∫_portal L dω / π²`; 0 if `p` does not face the portal.
    pub fn window_energy(&self, p: Vec3) -> f64 {
        self.view(p).map_or(0.0, |view| view.energy)
    }

    fn view(&self, p: Vec3) -> Option<MaskedView> {
        let window = self.window(p)?;
        let energy = self.map.distribution().integral(&window);
        (energy > 0.0 && energy.is_finite()).then_some(MaskedView {
            origin: p,
            window,
            energy,
        })
    }

    /// Samples a direction from `p` through the portal with density proportional to the
    /// tabulated `L` inside its window. `None` if `p` does not face the portal, no energy
    /// is visible, or the direction misses the rectangle: rarely, within rounding of its
    /// border, or, for a portal slightly off its map's axes, in the corners of the window
    /// (the box around the portal's corners) that the portal does not cover. The
    /// returned pdf is exactly [`pdf`](Self::pdf) of the direction.
    pub fn sample(&self, p: Vec3, u: Vec2) -> Option<PortalSample> {
        self.sample_view(&self.view(p)?, u)
    }

    /// Solid-angle density with which [`sample`](Self::sample) produces the unit
    /// `direction` from `p`; 0 if it misses the portal or nothing is visible through it.
    pub fn pdf(&self, p: Vec3, direction: Vec3) -> f32 {
        self.view(p)
            .map_or(0.0, |view| self.pdf_view(&view, direction))
    }

    fn sample_view(&self, view: &MaskedView, u: Vec2) -> Option<PortalSample> {
        let (st, _) = self.map.distribution().sample(&view.window, u)?;
        let direction = self.map.to_world(unrectify(st)).normalize();
        let (distance, _) = self.portal.intersect(view.origin, direction)?;
        let pdf = self.pdf_hit(view, direction);
        (pdf > 0.0).then_some(PortalSample {
            direction,
            point: view.origin + direction * distance,
            distance,
            pdf,
        })
    }

    fn pdf_view(&self, view: &MaskedView, direction: Vec3) -> f32 {
        match self.portal.intersect(view.origin, direction) {
            Some(_) => self.pdf_hit(view, direction),
            None => 0.0,
        }
    }

    /// Density of a direction known to pass through the portal: the windowed density in
    /// `(s, t)` over `|dω / ds dt| = π² J` at the direction itself (the density is
    /// constant per texel in `(s, t)`, not in solid angle), evaluated at the nearest point
    /// of the window as rounding may put a direction through the border just outside.
    #[inline]
    fn pdf_hit(&self, view: &MaskedView, direction: Vec3) -> f32 {
        let local = self.map.to_local(direction);
        let Some(st) = rectify(local) else {
            return 0.0;
        };
        let density = self
            .map
            .distribution()
            .clamped_pdf(&view.window, st, view.energy);
        let pdf = density / (PI * PI * jacobian(local));
        if pdf.is_finite() {
            pdf
        } else {
            0.0
        }
    }
}

/// Several portals sampled with portal-masked environment sampling: one rectified map per
/// distinct orientation, shared by all portals with it; a portal is picked with
/// probability proportional to the energy visible through it ("portal visible energy
/// selection" of Bitterli et al. 2015).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MaskedEnvSet {
    portals: Vec<MaskedEnvPortal>,
    table_count: usize,
}

impl MaskedEnvSet {
    /// Builds the maps for `portals` (possibly none), tabulating `luminance(world direction)`
    /// once per orientation ([`RectifiedEnvMap::matches`]) at `resolution`.
    pub fn new(
        portals: Vec<Portal>,
        resolution: [usize; 2],
        luminance: impl Fn(Vec3) -> f32,
    ) -> Result<Self, MaskedEnvError> {
        let mut maps: Vec<Arc<RectifiedEnvMap>> = Vec::new();
        let mut masked = Vec::with_capacity(portals.len());
        for portal in portals {
            let map = match maps.iter().find(|map| map.matches(&portal)) {
                Some(map) => map.clone(),
                None => {
                    let map = Arc::new(RectifiedEnvMap::for_portal(
                        &portal, resolution, &luminance,
                    )?);
                    maps.push(map.clone());
                    map
                }
            };
            masked.push(MaskedEnvPortal::new(portal, map)?);
        }
        Ok(Self {
            portals: masked,
            table_count: maps.len(),
        })
    }

    /// The portals, in the order given.
    pub fn portals(&self) -> &[MaskedEnvPortal] {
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

    /// Number of distinct rectified maps (orientations).
    pub fn table_count(&self) -> usize {
        self.table_count
    }

    /// The portals as seen from `from` (a point, or a [`Viewpoint`] whose horizon leaves
    /// out the portals wholly behind it): computed once, then sampled and evaluated as often
    /// as needed (a renderer asks for the pdf of the same point's directions several times).
    pub fn at(&self, from: impl Into<Viewpoint>) -> MaskedEnvViews<'_> {
        let from = from.into();
        let views = PerPortal::collect(self.portals.len(), |index| {
            let portal = &self.portals[index];
            if from.hides(portal.portal()) {
                return None;
            }
            portal.view(from.p)
        });
        let total = views.as_slice().iter().flatten().map(|v| v.energy).sum();
        MaskedEnvViews {
            set: self,
            views,
            total,
        }
    }

    /// Probability of selecting portal `index` seen from `from`: its share of the visible
    /// energy.
    pub fn selection_probability(&self, from: impl Into<Viewpoint>, index: usize) -> f32 {
        self.at(from).selection_probability(index)
    }

    /// Picks a portal with `u_select` and samples it with `u` ([`MaskedEnvViews::sample`]).
    pub fn sample(&self, from: impl Into<Viewpoint>, u_select: f32, u: Vec2) -> Option<PortalSample> {
        self.at(from).sample(u_select, u)
    }

    /// Combined solid-angle density with which [`sample`](Self::sample) produces the unit
    /// `direction` from `from`; 0 if it passes through no portal that shows energy there.
    pub fn pdf(&self, from: impl Into<Viewpoint>, direction: Vec3) -> f32 {
        self.at(from).pdf(direction)
    }
}

/// The portals of a [`MaskedEnvSet`] seen from one shading point ([`MaskedEnvSet::at`]):
/// each portal's window and visible energy (none where it does not face the point or
/// shows no energy).
#[derive(Clone, Debug)]
pub struct MaskedEnvViews<'a> {
    set: &'a MaskedEnvSet,
    views: PerPortal<MaskedView>,
    total: f64,
}

impl MaskedEnvViews<'_> {
    fn views(&self) -> &[Option<MaskedView>] {
        self.views.as_slice()
    }

    /// Total tabulated energy visible through all portals (`Σ ∫_window L J ds dt`).
    pub fn total_energy(&self) -> f64 {
        self.total
    }

    /// Whether nothing can be sampled from this point (no portal faces it or none shows
    /// energy): then [`sample`](Self::sample) is `None` and every pdf is 0.
    pub fn is_empty(&self) -> bool {
        !(self.total > 0.0)
    }

    /// Probability of selecting portal `index`: its share of the visible energy.
    pub fn selection_probability(&self, index: usize) -> f32 {
        match self.views().get(index) {
            Some(Some(view)) if self.total > 0.0 => (view.energy / self.total) as f32,
            _ => 0.0,
        }
    }

    /// Picks a portal with `u_select` (inverting the cumulative energies, so stratification
    /// carries over) and samples it with `u`. The pdf is the combined density
    /// `Σ_i P(i | p) pdf_i(direction)` over every portal the direction passes through,
    /// exactly as [`pdf`](Self::pdf) returns it. `None` if no energy is visible.
    pub fn sample(&self, u_select: f32, u: Vec2) -> Option<PortalSample> {
        if self.is_empty() {
            return None;
        }
        let target = f64::from(unit_interval(u_select)) * self.total;
        // The last visible portal also catches a target that rounding left at the total.
        let mut chosen = None;
        let mut cumulative = 0.0;
        for (index, view) in self.views().iter().enumerate() {
            if let Some(view) = view {
                cumulative += view.energy;
                chosen = Some((index, view));
                if target < cumulative {
                    break;
                }
            }
        }
        let (index, view) = chosen?;
        let mut sample = self.set.portals[index].sample_view(view, u)?;
        sample.pdf = self.pdf(sample.direction);
        (sample.pdf > 0.0).then_some(sample)
    }

    /// Combined solid-angle density with which [`sample`](Self::sample) produces the unit
    /// `direction`; 0 if it passes through no portal that shows energy.
    pub fn pdf(&self, direction: Vec3) -> f32 {
        if self.is_empty() {
            return 0.0;
        }
        let weighted: f64 = self
            .views()
            .iter()
            .zip(&self.set.portals)
            .filter_map(|(view, portal)| {
                let view = view.as_ref()?;
                Some(view.energy * f64::from(portal.pdf_view(view, direction)))
            })
            .sum();
        (weighted / self.total) as f32
    }
}
