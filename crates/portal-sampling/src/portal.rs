//! Portals: rectangles over the openings (windows, doors) through which an environment
//! light reaches the inside of a room, and the two ways of sampling directions through them.

use crate::float::unit_interval;
use crate::spherical_rectangle::{is_well_conditioned, LocalRectangle, SphericalRectangle};
use glam::{Vec2, Vec3};
use std::fmt;
use std::f32::consts::PI;

/// Largest accepted `|cos|` of the angle between the two edges of a portal.
pub const PERPENDICULAR_TOLERANCE: f32 = 1e-4;

/// Points closer to the portal plane than this fraction of the longer edge do not face it.
const FACING_EPSILON_RELATIVE: f32 = 1e-5;

/// Slack granted to [`Portal::intersect`], in units of the modelled rounding error of the
/// hit point, so that a direction sampled towards the rectangle's border still hits it
/// (the largest excess seen over 1.4M samples of the tests' views was 0.43 units). The
/// slack widens the support by that error: ~1e-4 of the area for typical views, ~1e-3
/// for a view 0.1° above the plane.
pub const INTERSECT_SLACK_ULPS: f32 = 1.0;

/// Why a portal could not be built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PortalError {
    /// A coordinate is NaN or infinite.
    NonFinite,
    /// An edge or the area is zero, or too small to be resolved at the portal's position.
    Degenerate,
    /// The edges are not perpendicular (beyond [`PERPENDICULAR_TOLERANCE`]).
    NotPerpendicular {
        /// Cosine of the angle between the edges.
        cosine: f32,
    },
    /// The four corners do not form a parallelogram (`p2 ≠ p1 + p3 - p0`).
    NotRectangle,
}

impl fmt::Display for PortalError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite => write!(f, "portal coordinates must be finite"),
            Self::Degenerate => write!(f, "portal has a zero or unresolvably small edge or area"),
            Self::NotPerpendicular { cosine } => {
                write!(f, "portal edges are not perpendicular (cos = {cosine})")
            }
            Self::NotRectangle => write!(f, "portal corners do not form a rectangle"),
        }
    }
}

impl std::error::Error for PortalError {}

/// How a single portal turns a uniform sample into a direction.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum PortalStrategy {
    /// Uniform point on the rectangle; cheap, but noisy close to the portal or at grazing angles.
    Area,
    /// Uniform direction inside the solid angle the rectangle subtends (Ureña et al. 2013),
    /// falling back to [`Area`](Self::Area) where `f32` cannot resolve the parametrisation.
    #[default]
    SolidAngle,
}

/// A direction sampled towards a portal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PortalSample {
    /// Unit direction from the shading point towards `point`.
    pub direction: Vec3,
    /// Sampled point on the portal.
    pub point: Vec3,
    /// Distance from the shading point to `point`.
    pub distance: f32,
    /// Density of `direction` per unit solid angle.
    pub pdf: f32,
}

impl PortalSample {
    #[inline]
    fn towards(origin: Vec3, point: Vec3, pdf: f32) -> Self {
        let offset = point - origin;
        let distance = offset.length();
        Self {
            direction: offset / distance,
            point,
            distance,
            pdf,
        }
    }
}

/// Where portals are seen from: a point and, at a surface that only reflects, the normal
/// of its tangent plane (the horizon), turned to the side the light arrives on. No light
/// reaches such a surface from behind its horizon, so a portal wholly behind it is left
/// out, as pbrt-v4's light sampling context lets a light cull what lies below a surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Viewpoint {
    /// The point.
    pub p: Vec3,
    /// The horizon's normal, where directions behind it carry no light to the point.
    pub horizon: Option<Vec3>,
}

impl Viewpoint {
    /// A point in space (or on a surface that transmits): every direction counts.
    pub fn point(p: Vec3) -> Self {
        Self { p, horizon: None }
    }

    /// A point on a surface that only reflects, with normal `n` turned to the side the
    /// light arrives on.
    pub fn on_reflector(p: Vec3, n: Vec3) -> Self {
        Self { p, horizon: Some(n) }
    }

    /// Whether `portal` is wholly behind the horizon ([`Portal::is_behind`]).
    #[inline]
    pub(crate) fn hides(&self, portal: &Portal) -> bool {
        self.horizon.is_some_and(|n| portal.is_behind(self.p, n))
    }
}

impl From<Vec3> for Viewpoint {
    fn from(p: Vec3) -> Self {
        Self::point(p)
    }
}

/// A rectangle `corner + s·edge_u + t·edge_v`, `(s, t) ∈ [0, 1]^2`, whose unit normal
/// `normalize(edge_u × edge_v)` points into the room. Only points on the normal's side
/// see light through it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Portal {
    pub(crate) corner: Vec3,
    edge_u: Vec3,
    edge_v: Vec3,
    pub(crate) axis_u: Vec3,
    pub(crate) axis_v: Vec3,
    pub(crate) normal: Vec3,
    pub(crate) length_u: f32,
    pub(crate) length_v: f32,
    area: f32,
    inv_area: f32,
    facing_epsilon: f32,
}

impl Portal {
    /// Builds a portal from a corner and two perpendicular edges. Edges within the
    /// tolerance are made exactly perpendicular by projecting out of `edge_v` its
    /// component along `edge_u`, so every method sees the same exact rectangle.
    pub fn new(corner: Vec3, edge_u: Vec3, edge_v: Vec3) -> Result<Self, PortalError> {
        if !(corner.is_finite() && edge_u.is_finite() && edge_v.is_finite()) {
            return Err(PortalError::NonFinite);
        }
        let length_u = edge_u.length();
        let length_v = edge_v.length();
        // Edges shorter than a few ulps of the position cannot be represented by points on them.
        let resolvable = 16.0 * f32::EPSILON * corner.abs().max_element();
        let resolved = |length: f32| length.is_normal() && length > resolvable;
        if !(resolved(length_u) && resolved(length_v)) {
            return Err(PortalError::Degenerate);
        }
        let cosine = edge_u.dot(edge_v) / (length_u * length_v);
        if !cosine.is_finite() {
            return Err(PortalError::Degenerate);
        }
        if cosine.abs() > PERPENDICULAR_TOLERANCE {
            return Err(PortalError::NotPerpendicular { cosine });
        }
        let axis_u = edge_u / length_u;
        let normal = (axis_u.cross(edge_v / length_v)).normalize();
        let axis_v = normal.cross(axis_u);
        let length_v = edge_v.dot(axis_v);
        let area = length_u * length_v;
        if !(area.is_normal() && (1.0 / area).is_finite() && normal.is_finite()) {
            return Err(PortalError::Degenerate);
        }
        Ok(Self {
            corner,
            edge_u,
            edge_v: axis_v * length_v,
            axis_u,
            axis_v,
            normal,
            length_u,
            length_v,
            area,
            inv_area: 1.0 / area,
            facing_epsilon: FACING_EPSILON_RELATIVE * length_u.max(length_v),
        })
    }

    /// Builds a portal from corners `p0, p1, p2, p3`, counter-clockwise as seen from inside
    /// the room (`edge_u = p1 - p0`, `edge_v = p3 - p0`). Errors if `p2` is not
    /// `p1 + p3 - p0` to 1e-4 of the longer edge, or as [`new`](Self::new).
    pub fn from_corners(corners: [Vec3; 4]) -> Result<Self, PortalError> {
        let [p0, p1, p2, p3] = corners;
        if !corners.iter().all(|c| c.is_finite()) {
            return Err(PortalError::NonFinite);
        }
        let edge_u = p1 - p0;
        let edge_v = p3 - p0;
        let size = edge_u.length().max(edge_v.length());
        if (p0 + edge_u + edge_v - p2).length() > PERPENDICULAR_TOLERANCE * size {
            return Err(PortalError::NotRectangle);
        }
        Self::new(p0, edge_u, edge_v)
    }

    /// The corner `p0`.
    pub fn corner(&self) -> Vec3 {
        self.corner
    }

    /// First edge, from `p0` to `p1`.
    pub fn edge_u(&self) -> Vec3 {
        self.edge_u
    }

    /// Second edge, from `p0` to `p3` (exactly perpendicular to [`edge_u`](Self::edge_u)).
    pub fn edge_v(&self) -> Vec3 {
        self.edge_v
    }

    /// Corners `p0, p1, p2, p3`, counter-clockwise seen from inside.
    pub fn corners(&self) -> [Vec3; 4] {
        let p0 = self.corner;
        [
            p0,
            p0 + self.edge_u,
            p0 + self.edge_u + self.edge_v,
            p0 + self.edge_v,
        ]
    }

    /// Area of the rectangle.
    pub fn area(&self) -> f32 {
        self.area
    }

    /// Unit vector along `edge_u`.
    pub fn axis_u(&self) -> Vec3 {
        self.axis_u
    }

    /// Unit vector along the (made perpendicular) `edge_v`.
    pub fn axis_v(&self) -> Vec3 {
        self.axis_v
    }

    /// Lengths of the two edges.
    pub fn lengths(&self) -> Vec2 {
        Vec2::new(self.length_u, self.length_v)
    }

    /// Least height above the plane at which a point faces the portal (1e-5 of the
    /// longer edge): what [`faces`](Self::faces) compares with.
    pub fn facing_epsilon(&self) -> f32 {
        self.facing_epsilon
    }

    /// Unit normal, pointing into the room.
    pub fn normal(&self) -> Vec3 {
        self.normal
    }

    /// Centre of the rectangle.
    pub fn center(&self) -> Vec3 {
        self.corner + 0.5 * (self.edge_u + self.edge_v)
    }

    /// Point at local coordinates `uv ∈ [0, 1]^2`.
    pub fn point_at(&self, uv: Vec2) -> Vec3 {
        self.corner + self.edge_u * uv.x + self.edge_v * uv.y
    }

    /// Signed distance of `p` from the portal plane, positive inside the room.
    #[inline]
    fn height(&self, p: Vec3) -> f32 {
        self.normal.dot(p - self.corner)
    }

    /// Height of `p` above the plane if `p` is strictly inside the room (by more than
    /// 1e-5 of the longer edge), else `None`.
    #[inline]
    fn facing_height(&self, p: Vec3) -> Option<f32> {
        let height = self.height(p);
        (height > self.facing_epsilon).then_some(height)
    }

    /// Whether light can reach `p` through the portal: `p` lies strictly on the inner side.
    pub fn faces(&self, p: Vec3) -> bool {
        self.facing_height(p).is_some()
    }

    /// Whether the whole rectangle lies strictly behind the plane through `p` with normal
    /// `n` (every corner below it), so that no direction from `p` above that plane crosses
    /// it. The highest corner is the lowest plus the edges that climb: three dot products.
    #[inline]
    pub fn is_behind(&self, p: Vec3, n: Vec3) -> bool {
        let highest = (self.corner - p).dot(n) + self.edge_u.dot(n).max(0.0) + self.edge_v.dot(n).max(0.0);
        highest < 0.0
    }

    /// Intersects the ray `origin + t·direction` leaving the room (`direction · n < 0`) with
    /// the rectangle. Returns `(t, local uv ∈ [0, 1]^2)`; `t` is the distance for a unit
    /// `direction`. A slack of one modelled rounding error around the border keeps
    /// directions sampled towards the border inside.
    pub fn intersect(&self, origin: Vec3, direction: Vec3) -> Option<(f32, Vec2)> {
        let cosine = direction.dot(self.normal);
        let offset = origin - self.corner;
        let height = offset.dot(self.normal);
        let t = height / -cosine;
        // Also rejects NaN.
        if !(cosine < 0.0 && height > 0.0 && t.is_finite()) {
            return None;
        }
        let hit = offset + direction * t;
        let s = hit.dot(self.axis_u) / self.length_u;
        let r = hit.dot(self.axis_v) / self.length_v;
        // Rounding of the positions and of t = height / cos, whose relative error grows
        // as 1 / |cos| towards grazing incidence. Hits inside the rectangle have
        // t ≤ reach and |cos| ≥ height / reach, which bounds the slack for any direction.
        let reach = offset.length() + self.length_u + self.length_v;
        let magnitude = origin
            .abs()
            .max_element()
            .max(self.corner.abs().max_element())
            + t.min(reach);
        let slack = INTERSECT_SLACK_ULPS * f32::EPSILON * magnitude / (-cosine).max(height / reach);
        let (slack_s, slack_r) = (slack / self.length_u, slack / self.length_v);
        let inside =
            (-slack_s..=1.0 + slack_s).contains(&s) && (-slack_r..=1.0 + slack_r).contains(&r);
        inside.then(|| (t, Vec2::new(s.clamp(0.0, 1.0), r.clamp(0.0, 1.0))))
    }

    /// What the portal looks like from `p`, if `p` faces it; the frame of the spherical
    /// rectangle only when `with_local` (its solid angle, four square roots and an
    /// `atan2`, is computed from it only where a sample or a pdf needs it).
    #[inline]
    pub(crate) fn view(&self, p: Vec3, with_local: bool) -> Option<PortalView> {
        let height = self.facing_height(p)?;
        let local = if with_local { Some(LocalRectangle::new(p, self)?) } else { None };
        Some(PortalView {
            origin: p,
            height,
            local,
        })
    }

    /// Solid angle the portal subtends at `p` (0 if `p` does not face it).
    pub fn solid_angle(&self, p: Vec3) -> f32 {
        self.view(p, true).map_or(0.0, |view| view.solid_angle())
    }

    /// An estimate of [`solid_angle`](Self::solid_angle) at `p` (0 if `p` does not face
    /// the portal), what [`crate::PortalSelection::SolidAngle`] weighs portals by: the solid
    /// angle of a disc seen along its axis, `2π (1 − 1/√(1 + a/π))`, whose area over distance
    /// squared is `a = A h / (d_near d_c²)`, `h` the height of `p` over the portal's plane,
    /// `d_near` and `d_c` its distances to the portal's nearest point and to its centre. It
    /// tends to the exact value far from the portal (`A cos θ / d²`) and to 2π close over it,
    /// and stays within 0.22-3.3x of it everywhere in front (measured), for two square roots
    /// where the exact solid angle costs four and an `atan2` (for every portal at every
    /// shading point); any positive weight keeps the selection unbiased.
    pub fn solid_angle_estimate(&self, p: Vec3) -> f32 {
        self.facing_height(p).map_or(0.0, |height| self.solid_angle_estimate_at(p, height))
    }

    /// [`solid_angle_estimate`](Self::solid_angle_estimate) at a point `height` above the
    /// plane.
    #[inline]
    fn solid_angle_estimate_at(&self, p: Vec3, height: f32) -> f32 {
        // How far `p` lies beyond the rectangle's edges, along each axis.
        let offset = p - self.corner;
        let beyond = |x: f32, length: f32| (-x).max(x - length).max(0.0);
        let (du, dv) = (beyond(offset.dot(self.axis_u), self.length_u), beyond(offset.dot(self.axis_v), self.length_v));
        let nearest = (height * height + du * du + dv * dv).sqrt();
        let center = (self.corner + 0.5 * (self.edge_u + self.edge_v) - p).length_squared();
        // 1 − 1/√(1 + x) = x / (s (1 + s)) with s = √(1 + x): exact also for tiny x.
        let a = self.area * height / (nearest * center);
        let s = (1.0 + a / PI).sqrt();
        2.0 * a / (s * (1.0 + s))
    }

    /// Whether [`PortalStrategy::SolidAngle`] falls back to area sampling at a facing `p`
    /// (solid angle below [`crate::spherical_rectangle::MIN_WELL_CONDITIONED_SOLID_ANGLE`]).
    /// The decision depends on `p` and the portal only, so sampling and pdf always agree.
    pub fn uses_area_fallback(&self, p: Vec3) -> bool {
        self.view(p, true)
            .is_some_and(|view| !is_well_conditioned(view.solid_angle()))
    }

    /// Area density converted to solid angle: `p_σ = p_A |v|^3 / |v · n|` with `|v · n|`
    /// the height of the shading point (pbrt-v4 eq. 4.9 with `cos θ = h / |v|`).
    #[inline]
    fn area_pdf(&self, height: f32, distance: f32) -> f32 {
        distance * distance * distance * self.inv_area / height
    }

    /// Samples a direction from `p` through the portal with the given strategy; `None` if
    /// `p` does not face the portal. `u` is clamped into `[0, 1)^2`.
    pub fn sample(&self, p: Vec3, strategy: PortalStrategy, u: Vec2) -> Option<PortalSample> {
        let view = self.view(p, strategy == PortalStrategy::SolidAngle)?;
        Some(view.sample(self, strategy, u))
    }

    /// Solid-angle density with which [`sample`](Self::sample) produces the unit direction
    /// `direction` from `p`; 0 if the ray misses the portal or `p` does not face it.
    pub fn pdf(&self, p: Vec3, direction: Vec3, strategy: PortalStrategy) -> f32 {
        self.view(p, strategy == PortalStrategy::SolidAngle)
            .map_or(0.0, |view| view.pdf(self, direction, strategy))
    }

    /// [`sample`](Self::sample) with [`PortalStrategy::Area`].
    pub fn sample_area(&self, p: Vec3, u: Vec2) -> Option<PortalSample> {
        self.sample(p, PortalStrategy::Area, u)
    }

    /// [`pdf`](Self::pdf) with [`PortalStrategy::Area`].
    pub fn pdf_area(&self, p: Vec3, direction: Vec3) -> f32 {
        self.pdf(p, direction, PortalStrategy::Area)
    }

    /// [`sample`](Self::sample) with [`PortalStrategy::SolidAngle`].
    pub fn sample_solid_angle(&self, p: Vec3, u: Vec2) -> Option<PortalSample> {
        self.sample(p, PortalStrategy::SolidAngle, u)
    }

    /// [`pdf`](Self::pdf) with [`PortalStrategy::SolidAngle`].
    pub fn pdf_solid_angle(&self, p: Vec3, direction: Vec3) -> f32 {
        self.pdf(p, direction, PortalStrategy::SolidAngle)
    }
}

/// A portal as seen from a shading point that faces it: computed once per point and
/// reused for selection weights, sampling and pdf evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PortalView {
    origin: Vec3,
    height: f32,
    /// Frame of the spherical rectangle, if requested.
    local: Option<LocalRectangle>,
}

impl PortalView {
    /// Subtended solid angle (0 if the view was made without its frame), computed anew.
    #[inline]
    pub(crate) fn solid_angle(&self) -> f32 {
        self.local.map_or(0.0, |local| local.solid_angle())
    }

    /// [`Portal::solid_angle_estimate`] of `portal` (the one viewed) at the point, from
    /// the height the view already holds; computed only where a selection weighs by it.
    #[inline]
    pub(crate) fn solid_angle_estimate(&self, portal: &Portal) -> f32 {
        portal.solid_angle_estimate_at(self.origin, self.height)
    }

    /// The solid-angle sampler's frame and solid angle if `strategy` uses it here (the
    /// solid angle is computed here: only for a portal that is sampled or that a direction
    /// whose pdf is asked for crosses).
    #[inline]
    fn spherical_sampler(&self, strategy: PortalStrategy) -> Option<(LocalRectangle, f32)> {
        match (strategy, self.local) {
            (PortalStrategy::SolidAngle, Some(local)) => {
                let solid_angle = local.solid_angle();
                is_well_conditioned(solid_angle).then_some((local, solid_angle))
            }
            _ => None,
        }
    }

    pub(crate) fn sample(
        &self,
        portal: &Portal,
        strategy: PortalStrategy,
        u: Vec2,
    ) -> PortalSample {
        let u = Vec2::new(unit_interval(u.x), unit_interval(u.y));
        let spherical = self
            .spherical_sampler(strategy)
            .and_then(|(local, solid_angle)| {
                SphericalRectangle::from_local(portal, local, solid_angle)
            });
        match spherical {
            Some(rectangle) => PortalSample::towards(
                self.origin,
                rectangle.sample(u),
                1.0 / rectangle.solid_angle(),
            ),
            None => {
                let point = portal.point_at(u);
                let distance = (point - self.origin).length();
                PortalSample::towards(self.origin, point, portal.area_pdf(self.height, distance))
            }
        }
    }

    pub(crate) fn pdf(&self, portal: &Portal, direction: Vec3, strategy: PortalStrategy) -> f32 {
        let Some((distance, _)) = portal.intersect(self.origin, direction) else {
            return 0.0;
        };
        match self.spherical_sampler(strategy) {
            Some((_, solid_angle)) => 1.0 / solid_angle,
            None => portal.area_pdf(self.height, distance),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_rectangles() {
        let p = Vec3::ZERO;
        assert_eq!(
            Portal::new(Vec3::NAN, Vec3::X, Vec3::Y),
            Err(PortalError::NonFinite)
        );
        assert_eq!(
            Portal::new(p, Vec3::ZERO, Vec3::Y),
            Err(PortalError::Degenerate)
        );
        assert_eq!(
            Portal::new(p, Vec3::X, Vec3::X * 2.0),
            Err(PortalError::NotPerpendicular { cosine: 1.0 })
        );
        assert_eq!(
            Portal::new(p, Vec3::X * 1e-30, Vec3::Y * 1e-30),
            Err(PortalError::Degenerate)
        );
        assert_eq!(
            Portal::new(Vec3::splat(1e6), Vec3::X * 1e-3, Vec3::Y),
            Err(PortalError::Degenerate)
        );
        assert!(matches!(
            Portal::new(p, Vec3::X, Vec3::new(0.01, 1.0, 0.0)),
            Err(PortalError::NotPerpendicular { .. })
        ));
        assert!(Portal::new(p, Vec3::X, Vec3::new(1e-5, 1.0, 0.0)).is_ok());
        let skewed = [Vec3::ZERO, Vec3::X, Vec3::new(1.2, 1.0, 0.0), Vec3::Y];
        assert_eq!(Portal::from_corners(skewed), Err(PortalError::NotRectangle));
    }

    #[test]
    fn orientation_and_geometry() {
        // Counter-clockwise seen from +z, so the room is at z > 0.
        let corners = [
            Vec3::ZERO,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(2.0, 1.0, 0.0),
            Vec3::Y,
        ];
        let portal = Portal::from_corners(corners).unwrap();
        assert_eq!(portal.normal(), Vec3::Z);
        assert_eq!(portal.area(), 2.0);
        assert_eq!(portal.center(), Vec3::new(1.0, 0.5, 0.0));
        assert_eq!(portal.corners(), corners);
        assert!(portal.faces(Vec3::new(0.5, 0.5, 1.0)));
        assert!(!portal.faces(Vec3::new(0.5, 0.5, -1.0)));
        assert!(!portal.faces(Vec3::new(0.5, 0.5, 1e-7)));
        let (t, uv) = portal
            .intersect(Vec3::new(1.5, 0.25, 2.0), -Vec3::Z)
            .unwrap();
        assert_eq!((t, uv), (2.0, Vec2::new(0.75, 0.25)));
        assert!(portal
            .intersect(Vec3::new(1.5, 0.25, 2.0), Vec3::Z)
            .is_none());
        assert!(portal
            .intersect(Vec3::new(2.5, 0.25, 2.0), -Vec3::Z)
            .is_none());
        assert!(portal
            .intersect(Vec3::new(1.5, 0.25, -2.0), Vec3::Z)
            .is_none());
        assert!(portal
            .sample_area(Vec3::new(0.5, 0.5, -1.0), Vec2::splat(0.5))
            .is_none());
    }
}
