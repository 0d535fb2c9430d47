//! Placing portals from the rays that leave a scene, and measuring how much of the escaping
//! light a set of portals covers. Renderer-independent: the renderer traces the rays and
//! finds where each leaves the enclosure ([`Escape::exit`]); this module clusters the exits
//! into openings and fits each with a rectangle.
//!
//! An opening is fitted in the plane, among planes perpendicular to a few candidate normals
//! (the building's axes and the opening's mean escape direction), across which its rays leave
//! through the smallest area. A ray bundle through a window or roof hole is narrowest where
//! the geometry bounds it, between the opening's inner and outer faces; the plane must lie
//! beyond the rays' origins (a ray that starts outside a portal's plane cannot be sampled
//! through it), so of the planes that hold all but `slack` of the opening's weight behind
//! them, the one where the crossings' rectangle is smallest wins. Where origins sit in the
//! reveal of a deep window, that pushes the plane out to the wall's outer face.

pub mod rectangle;

use std::collections::HashMap;

use glam::{DVec2, DVec3, Vec2, Vec3};

use crate::portal::Portal;
use rectangle::{smallest_box, weighted_quantile, WeightedPoint, ROTATION_GAIN};

/// A ray that left the scene for good.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Escape {
    /// Where it starts (a surface point).
    pub origin: Vec3,
    /// Unit direction.
    pub direction: Vec3,
    /// The light it carries (e.g. luminance of path throughput times the sky's radiance);
    /// non-negative. [`Coverage`] weighs by it.
    pub weight: f64,
    /// Its path throughput alone (the light it would carry under a uniform sky of radiance
    /// 1); non-negative. [`place_portals`] weighs by it, so that an opening's portal fits
    /// the opening, not the sun's beam through it.
    pub throughput: f64,
    /// Where it leaves the enclosure of the scene, `None` where it starts outside any
    /// enclosure (an outdoor point).
    pub exit: Option<Vec3>,
}

/// Settings of [`place_portals`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlacementOptions {
    /// The building's axes (orthonormal): candidate portal normals, and preferred directions
    /// of the rectangles' sides.
    pub axes: [Vec3; 3],
    /// Exit points closer than this (in each coordinate, cells of a grid) belong to the same
    /// opening.
    pub cluster_cell: f32,
    /// Share of an opening's weight that its portal may leave uncovered (origins beyond the
    /// plane, outliers at grazing angles).
    pub slack: f64,
    /// Openings carrying less than this share of all escaping light get no portal.
    pub min_share: f64,
    /// Below this share of escaping light from enclosed points the scene is outdoors: no
    /// portals.
    pub min_enclosed_share: f64,
}

impl PlacementOptions {
    /// Defaults for a scene with the given axes and size (its bounding box's diagonal):
    /// exits within 1.5% of the size are one opening, 0.2% slack, openings under 0.2% of the
    /// light get no portal, outdoors below half the light from enclosed points.
    pub fn new(axes: [Vec3; 3], scene_size: f32) -> Self {
        Self { axes, cluster_cell: 0.015 * scene_size, slack: 2e-3, min_share: 2e-3, min_enclosed_share: 0.5 }
    }
}

/// A portal placed over one opening.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlacedPortal {
    /// The rectangle, normal into the room.
    pub portal: Portal,
    /// Escapes of its opening.
    pub escapes: usize,
}

/// What [`place_portals`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct Placement {
    /// The portals, the opening with the most light first (empty outdoors).
    pub portals: Vec<PlacedPortal>,
    /// Share of the escaping light that starts at enclosed points.
    pub enclosed_share: f64,
    /// Whether the scene counts as outdoors (then `portals` is empty).
    pub outdoors: bool,
}

/// How much of the escaping light crosses each of a set of portals.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Coverage {
    /// Total weight of the escapes.
    pub total: f64,
    /// Weight that crosses each portal (an escape crossing several counts for the nearest).
    pub through: Vec<f64>,
    /// Weight that crosses no portal.
    pub uncovered: f64,
    /// Number of escapes measured.
    pub escapes: usize,
}

impl Coverage {
    /// Measures `escapes` against `portals`: an escape is covered by a portal it crosses
    /// from the inner side ([`Portal::intersect`]).
    pub fn measure(escapes: &[Escape], portals: &[Portal]) -> Self {
        let mut coverage = Self { through: vec![0.0; portals.len()], escapes: escapes.len(), ..Self::default() };
        for e in escapes.iter().filter(|e| e.weight > 0.0 && e.weight.is_finite()) {
            coverage.total += e.weight;
            match Self::crossed_portal(e, portals) {
                Some(i) => coverage.through[i] += e.weight,
                None => coverage.uncovered += e.weight,
            }
        }
        coverage
    }

    /// The portal the escape crosses first from its inner side ([`Portal::intersect`]), if
    /// any: what covers it.
    pub fn crossed_portal(escape: &Escape, portals: &[Portal]) -> Option<usize> {
        portals
            .iter()
            .enumerate()
            .filter_map(|(i, p)| p.intersect(escape.origin, escape.direction).map(|(t, _)| (i, t)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
    }

    /// Share of the escaping light that crosses no portal (0 without escapes).
    pub fn uncovered_share(&self) -> f64 {
        if self.total > 0.0 {
            self.uncovered / self.total
        } else {
            0.0
        }
    }

    /// Share of the escaping light through portal `i`.
    pub fn share(&self, i: usize) -> f64 {
        if self.total > 0.0 {
            self.through.get(i).copied().unwrap_or(0.0) / self.total
        } else {
            0.0
        }
    }
}

/// Escapes whose direction makes less than this cosine with a candidate normal are not
/// counted as crossing its planes (parallel to them). Grazing ones that cross far away are
/// left to the rectangle's trimming.
const MIN_CROSSING_COSINE: f64 = 1e-6;

/// A mean escape direction within 10° of an axis is that axis (not tried as a tilted plane).
const TILTED_MAX_COSINE: f64 = 0.985;

/// Planes tried per candidate normal between the nearest and farthest useful offset.
const PLANE_STEPS: usize = 32;

/// Clusters the enclosed escapes' exits into openings, fits a portal to each opening, and
/// returns them; none where the scene is outdoors. Weighs escapes by their throughput
/// ([`Escape::throughput`]). Deterministic.
pub fn place_portals(escapes: &[Escape], options: &PlacementOptions) -> Placement {
    let valid = |e: &&Escape| e.throughput > 0.0 && e.throughput.is_finite() && e.origin.is_finite() && e.direction.is_finite();
    let total: f64 = escapes.iter().filter(valid).map(|e| e.throughput).sum();
    let enclosed: Vec<&Escape> = escapes.iter().filter(valid).filter(|e| e.exit.is_some_and(|x| x.is_finite())).collect();
    let enclosed_weight: f64 = enclosed.iter().map(|e| e.throughput).sum();
    let enclosed_share = if total > 0.0 { enclosed_weight / total } else { 0.0 };
    if !(enclosed_share >= options.min_enclosed_share) {
        return Placement { portals: Vec::new(), enclosed_share, outdoors: true };
    }
    let mut portals: Vec<(f64, PlacedPortal)> = Vec::new();
    for cluster in clusters(&enclosed, options.cluster_cell) {
        let weight: f64 = cluster.iter().map(|e| e.throughput).sum();
        if weight < options.min_share * total {
            continue;
        }
        if let Some(portal) = fit_opening(&cluster, options) {
            portals.push((weight, PlacedPortal { portal, escapes: cluster.len() }));
        }
    }
    portals.sort_by(|a, b| b.0.total_cmp(&a.0));
    Placement { portals: portals.into_iter().map(|(_, p)| p).collect(), enclosed_share, outdoors: false }
}

/// Groups escapes whose exits lie in the same or neighbouring cells of a grid of `cell`
/// (connected components over the 26-neighbourhood), in a deterministic order.
fn clusters<'e>(escapes: &[&'e Escape], cell: f32) -> Vec<Vec<&'e Escape>> {
    let cell = f64::from(cell.max(f32::MIN_POSITIVE));
    let key = |p: Vec3| {
        let q = (p.as_dvec3() / cell).floor();
        (q.x as i64, q.y as i64, q.z as i64)
    };
    let mut cells: HashMap<(i64, i64, i64), usize> = HashMap::new();
    let mut order: Vec<(i64, i64, i64)> = Vec::new();
    let escape_cell: Vec<usize> = escapes
        .iter()
        .map(|e| {
            let k = key(e.exit.unwrap_or(e.origin));
            *cells.entry(k).or_insert_with(|| {
                order.push(k);
                order.len() - 1
            })
        })
        .collect();
    let mut parent: Vec<usize> = (0..order.len()).collect();
    fn find(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    for (i, &(x, y, z)) in order.iter().enumerate() {
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(&j) = cells.get(&(x + dx, y + dy, z + dz)) {
                        let (a, b) = (find(&mut parent, i), find(&mut parent, j));
                        if a != b {
                            parent[a.max(b)] = a.min(b);
                        }
                    }
                }
            }
        }
    }
    let mut groups: HashMap<usize, usize> = HashMap::new();
    let mut out: Vec<Vec<&Escape>> = Vec::new();
    for (e, &c) in escapes.iter().zip(&escape_cell) {
        let root = find(&mut parent, c);
        let g = *groups.entry(root).or_insert_with(|| {
            out.push(Vec::new());
            out.len() - 1
        });
        out[g].push(e);
    }
    out
}

/// The best plane and rectangle for one candidate normal.
struct Candidate {
    covered: f64,
    area: f64,
    portal: Portal,
}

/// Fits one opening: the candidate normal whose best plane covers the most weight (to within
/// the slack), the smallest rectangle among those.
fn fit_opening(cluster: &[&Escape], options: &PlacementOptions) -> Option<Portal> {
    let weight: f64 = cluster.iter().map(|e| e.throughput).sum();
    let mean = cluster.iter().map(|e| e.direction.as_dvec3() * e.throughput).sum::<DVec3>();
    let axes: Vec<Candidate> =
        options.axes.iter().flat_map(|a| [a.as_dvec3(), -a.as_dvec3()]).filter_map(|n| fit_plane(cluster, n, options)).collect();
    // The mean direction as a candidate only where it is not one of the axes already.
    let tilted = mean
        .try_normalize()
        .filter(|n| options.axes.iter().all(|a| n.dot(a.as_dvec3()).abs() < TILTED_MAX_COSINE))
        .and_then(|n| fit_plane(cluster, n, options));
    let best = axes.iter().chain(&tilted).map(|c| c.covered).fold(0.0, f64::max);
    let good = |c: &&Candidate| c.covered >= best - options.slack * weight;
    let aligned = axes.iter().filter(good).min_by(|a, b| a.area.total_cmp(&b.area));
    // A plane across the building's axes unless the tilted one saves a real share of area.
    match (aligned, tilted.as_ref().filter(good)) {
        (Some(a), Some(t)) if t.area < (1.0 - ROTATION_GAIN) * a.area => Some(t.portal),
        (Some(a), _) => Some(a.portal),
        (None, t) => t.map(|t| t.portal),
    }
}

/// An orthonormal basis `(t1, t2)` of the plane perpendicular to `n`, preferring the
/// building's axes that lie in it.
fn plane_basis(n: DVec3, axes: &[Vec3; 3]) -> (DVec3, DVec3) {
    let in_plane = axes.iter().map(|a| a.as_dvec3()).find(|a| a.dot(n).abs() < 1e-3);
    let t1 = match in_plane {
        Some(a) => (a - n * a.dot(n)).normalize(),
        None => n.any_orthonormal_vector(),
    };
    (t1, n.cross(t1))
}

/// The smallest rectangle across which the cluster's rays leave along `n` (outwards), among
/// planes that hold all but the slack of the weight behind them.
fn fit_plane(cluster: &[&Escape], n: DVec3, options: &PlacementOptions) -> Option<Candidate> {
    let weight: f64 = cluster.iter().map(|e| e.throughput).sum();
    let slack = options.slack * weight;
    let crossing: Vec<&&Escape> = cluster.iter().filter(|e| e.direction.as_dvec3().dot(n) > MIN_CROSSING_COSINE).collect();
    let coverable: f64 = crossing.iter().map(|e| e.throughput).sum();
    if !(coverable > slack) {
        return None;
    }
    // The nearest plane with at most half the slack of weight starting beyond it, and the
    // farthest that the exits reach.
    let fraction = 1.0 - 0.5 * slack / coverable;
    let mut origins: Vec<(f64, f64)> = crossing.iter().map(|e| (e.origin.as_dvec3().dot(n), e.throughput)).collect();
    let near = weighted_quantile(&mut origins, fraction)?;
    let mut exits: Vec<(f64, f64)> = crossing.iter().map(|e| (e.exit.unwrap_or(e.origin).as_dvec3().dot(n), e.throughput)).collect();
    let far = weighted_quantile(&mut exits, fraction)?.max(near);
    let (t1, t2) = plane_basis(n, &options.axes);
    let preferred: Vec<Vec2> = options
        .axes
        .iter()
        .map(|a| a.as_dvec3())
        .filter(|a| a.dot(n).abs() < 1e-3)
        .map(|a| DVec2::new(a.dot(t1), a.dot(t2)).as_vec2())
        .collect();
    let steps = if far > near { PLANE_STEPS } else { 1 };
    let mut best: Option<(f64, f64, f64, rectangle::Rectangle2, usize)> = None;
    for k in 0..steps {
        // A hair beyond the offset, so that origins on the plane count as behind it.
        let c = near + (far - near) * k as f64 / (steps.max(2) - 1) as f64;
        let c = c + 1e-6 * c.abs().max(1e-3);
        let points: Vec<WeightedPoint> = crossing
            .iter()
            .filter_map(|e| {
                let (o, d) = (e.origin.as_dvec3(), e.direction.as_dvec3());
                let (h, cos) = (c - o.dot(n), d.dot(n));
                (h > 0.0).then(|| {
                    let x = o + d * (h / cos);
                    WeightedPoint { p: DVec2::new(x.dot(t1), x.dot(t2)), w: e.throughput }
                })
            })
            .collect();
        let behind: f64 = points.iter().map(|p| p.w).sum();
        let Some(rect) = smallest_box(&points, &preferred, 0.125 * slack) else { continue };
        let area = rect.area();
        if best.as_ref().is_none_or(|b| area < b.1) {
            best = Some((c, area, behind, rect, points.len()));
        }
    }
    let (c, _, behind, rect, count) = best?;
    // Samples do not reach the opening's border: widen each side by half the mean spacing
    // of the crossings, at most 2% of the side.
    let spacing = (rect.area() / count.max(1) as f64).sqrt();
    let half = DVec2::new(
        rect.half.x + (0.5 * spacing).min(0.02 * rect.half.x),
        rect.half.y + (0.5 * spacing).min(0.02 * rect.half.y),
    );
    let to_world = |q: DVec2| t1 * q.x + t2 * q.y;
    let center = n * c + to_world(rect.center);
    // Sides u, v with u x v = the inward normal -n.
    let u = to_world(rect.axis_u);
    let v = (-n).cross(u);
    // (v is ±to_world(rect.axis_v): its half size is half.y.)
    let corner = center - u * half.x - v * half.y;
    let portal = Portal::new(corner.as_vec3(), (u * 2.0 * half.x).as_vec3(), (v * 2.0 * half.y).as_vec3()).ok()?;
    Some(Candidate { covered: behind, area: f64::from(portal.area()), portal })
}
