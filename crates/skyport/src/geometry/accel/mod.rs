//! The acceleration structure behind one trait, so that every backend gives the same hits.
//!
//! Backends ([`AccelKind`]):
//! * `bvh` (default): our wide BVH over obvhs's binary build, eight SoA child boxes per node
//!   tested with AVX2 (four with SSE on a CPU without it), triangles tested four at a time;
//!   pure Rust. See [`WideBvh`].
//! * `obvhs`: obvhs's compressed wide BVH (CWBVH, 8-wide), pure Rust, the reference the
//!   others are tested against.
//!
//! Both pure-Rust backends use our triangle test (watertight, [`crate::geometry::triangle`]),
//! so they accept the same hits; they differ only where two triangles are hit at exactly the
//! same distance.
//! * `embree` (cargo feature `embree`, needs the system Embree 3): Intel Embree 3 in robust
//!   mode; 2-3x faster per core. See `EmbreeAccel` (with the `embree` feature).
//!
//! `cargo bench -p skyport --bench accel [--features embree]` compares them on Sponza.

mod obvhs;
mod wide;
#[cfg(feature = "embree")]
mod embree;

use std::fmt;
use std::str::FromStr;
use std::time::Duration;

use glam::Vec3;

use super::Ray;
#[cfg(feature = "embree")]
pub use self::embree::EmbreeAccel;
pub use self::obvhs::{ObvhsAccel, ObvhsPreset};
pub use self::wide::{NodeWidth, WideBvh};

/// A hit on a triangle of the soup.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    /// Index of the triangle in the [`crate::geometry::TriangleSoup`].
    pub prim: u32,
    /// Ray distance.
    pub t: f32,
    /// Barycentric weight of vertex 1.
    pub b1: f32,
    /// Barycentric weight of vertex 2.
    pub b2: f32,
}

/// Decides whether a candidate hit on a masked (alpha-tested) triangle counts.
pub type HitFilter<'a> = &'a dyn Fn(&TriangleHit) -> bool;

/// Which acceleration structure to build.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum AccelKind {
    /// skyport's wide SIMD BVH over obvhs's binary build (pure Rust; eight children per
    /// node with AVX2, four with SSE).
    #[default]
    Bvh,
    /// obvhs CWBVH (pure Rust).
    Obvhs,
    /// Intel Embree 3 (cargo feature `embree`).
    #[cfg(feature = "embree")]
    Embree,
}

impl AccelKind {
    /// The backends this build of skyport has, default first.
    pub const AVAILABLE: &'static [AccelKind] = &[
        AccelKind::Bvh,
        AccelKind::Obvhs,
        #[cfg(feature = "embree")]
        AccelKind::Embree,
    ];

    /// The name [`FromStr`] accepts: `bvh`, `obvhs` or `embree`.
    pub fn name(self) -> &'static str {
        match self {
            AccelKind::Obvhs => "obvhs",
            AccelKind::Bvh => "bvh",
            #[cfg(feature = "embree")]
            AccelKind::Embree => "embree",
        }
    }
}

impl fmt::Display for AccelKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An accelerator name that [`AccelKind::from_str`] does not know or that this build lacks.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParseAccelKindError(String);

impl fmt::Display for ParseAccelKindError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ParseAccelKindError {}

impl FromStr for AccelKind {
    type Err = ParseAccelKindError;

    /// Parses `bvh`, `obvhs` or `embree` (case-insensitive).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let s = s.trim().to_ascii_lowercase();
        if let Some(&k) = AccelKind::AVAILABLE.iter().find(|k| k.name() == s) {
            return Ok(k);
        }
        if s == "embree" {
            return Err(ParseAccelKindError(
                "the `embree` accelerator is not in this build: rebuild with `--features embree` (needs libembree-dev)".into(),
            ));
        }
        let names: Vec<&str> = AccelKind::AVAILABLE.iter().map(|k| k.name()).collect();
        Err(ParseAccelKindError(format!("unknown accelerator '{s}': expected one of {}", names.join(", "))))
    }
}

/// Why an acceleration structure could not be built.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum AccelError {
    /// The BVH came out deeper than its traversal can handle (typically many coincident
    /// triangles).
    #[error("the geometry makes a BVH {depth} levels deep, more than the traversal handles ({max}): are many triangles coincident? (--accel embree may cope)")]
    TooDeep {
        /// Depth of the built BVH.
        depth: u32,
        /// The deepest BVH obvhs traverses.
        max: u32,
    },
    /// Embree failed to create its device, scene or geometry (only with the `embree`
    /// feature); the message names the call and Embree's error code.
    #[error("Embree: {0}")]
    Embree(String),
}

/// Closest-hit and occlusion queries over a fixed set of triangles.
pub trait Accel: Send + Sync {
    /// Backend name for reports.
    fn name(&self) -> &'static str;
    /// The closest hit with t in (0, t_max). Triangles flagged as masked at build time are
    /// only accepted when `filter` says so; a rejected hit lets the ray continue.
    fn intersect(&self, ray: &Ray, t_max: f32, filter: HitFilter<'_>) -> Option<TriangleHit>;
    /// True when any accepted hit lies in (0, t_max).
    fn occluded(&self, ray: &Ray, t_max: f32, filter: HitFilter<'_>) -> bool;
    /// Time the build took.
    fn build_time(&self) -> Duration;
}

/// Builds the chosen acceleration structure over `triangles`; `masked[i]` marks triangles
/// whose hits must pass the query's filter.
///
/// # Panics
/// When Embree fails to create its device or scene (see [`try_build`]).
pub fn build(kind: AccelKind, triangles: &[[Vec3; 3]], masked: &[bool]) -> Box<dyn Accel> {
    try_build(kind, triangles, masked).unwrap_or_else(|e| panic!("{e}"))
}

/// [`build`], returning the backend's error instead of panicking (only Embree can fail).
pub fn try_build(kind: AccelKind, triangles: &[[Vec3; 3]], masked: &[bool]) -> Result<Box<dyn Accel>, AccelError> {
    Ok(match kind {
        AccelKind::Obvhs => {
            let accel = ObvhsAccel::new(triangles, masked);
            let depth = accel.depth();
            if depth > obvhs::MAX_DEPTH {
                return Err(AccelError::TooDeep { depth, max: obvhs::MAX_DEPTH });
            }
            Box::new(accel)
        }
        AccelKind::Bvh => Box::new(WideBvh::new(triangles, masked)?),
        #[cfg(feature = "embree")]
        AccelKind::Embree => Box::new(EmbreeAccel::new(triangles, masked)?),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use portal_sampling::rng::hash_u64s;
    use portal_sampling::Pcg32;

    fn floor() -> Vec<[Vec3; 3]> {
        let q = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(4.0, 0.0, 0.0), Vec3::new(4.0, 0.0, 4.0), Vec3::new(0.0, 0.0, 4.0)];
        vec![[q[0], q[1], q[2]], [q[0], q[2], q[3]]]
    }

    fn accept_all(_: &TriangleHit) -> bool {
        true
    }

    type Builder = Box<dyn Fn(&[[Vec3; 3]], &[bool]) -> Box<dyn Accel>>;

    fn builders() -> Vec<(&'static str, Builder)> {
        let b: Vec<(&'static str, Builder)> =
            vec![("obvhs", Box::new(|t, m| Box::new(ObvhsAccel::new(t, m)))), ("bvh4", Box::new(|t, m| Box::new(bvh(t, m, NodeWidth::Four)))), ("bvh8", Box::new(|t, m| Box::new(bvh(t, m, NodeWidth::Eight))))];
        #[cfg(feature = "embree")]
        let b = {
            let mut b = b;
            b.push(("embree", Box::new(|t, m| Box::new(EmbreeAccel::new(t, m).unwrap()))));
            b.push(("embree-fast", Box::new(|t, m| Box::new(EmbreeAccel::with_options(t, m, false).unwrap()))));
            b
        };
        b
    }

    #[test]
    fn axis_aligned_rays_hit_flat_geometry() {
        for (name, build) in builders() {
            let accel = build(&floor(), &[false, false]);
            for d in [Vec3::new(0.0, -1.0, 0.0), -Vec3::Y, Vec3::new(1e-3, -1.0, 0.0).normalize()] {
                let ray = Ray::new(Vec3::new(1.5, 1.0, 2.0), d);
                let hit = accel.intersect(&ray, f32::INFINITY, &accept_all);
                assert!(hit.is_some_and(|h| (h.t - 1.0).abs() < 1e-3), "{name} {d}: {hit:?}");
                assert!(accel.occluded(&ray, f32::INFINITY, &accept_all), "{name}");
                assert!(accel.intersect(&ray, 0.5, &accept_all).is_none(), "{name}: t_max is respected");
                assert!(!accel.occluded(&ray, 0.5, &accept_all), "{name}");
            }
            // Behind the origin: t must be positive.
            let up = Ray::new(Vec3::new(1.5, 1.0, 2.0), Vec3::Y);
            assert!(accel.intersect(&up, f32::INFINITY, &accept_all).is_none(), "{name}");
            // Empty soups work.
            let empty = build(&[], &[]);
            assert!(empty.intersect(&up, f32::INFINITY, &accept_all).is_none());
            assert!(!empty.occluded(&up, f32::INFINITY, &accept_all));
        }
    }

    /// Five parallel unit-square quads (2 triangles each) at z = 1..=5, facing the ray.
    /// Quads 1 and 3 (z = 2 and 4) are masked.
    fn quad_stack() -> (Vec<[Vec3; 3]>, Vec<bool>) {
        let mut tris = Vec::new();
        let mut masked = Vec::new();
        for k in 0..5 {
            let z = (k + 1) as f32;
            let q = [Vec3::new(-1.0, -1.0, z), Vec3::new(1.0, -1.0, z), Vec3::new(1.0, 1.0, z), Vec3::new(-1.0, 1.0, z)];
            tris.push([q[0], q[1], q[2]]);
            tris.push([q[0], q[2], q[3]]);
            masked.extend([k % 2 == 1; 2]);
        }
        // Reverse so the nearest quad is not triangle 0 (ids must be mapped back correctly).
        tris.reverse();
        masked.reverse();
        (tris, masked)
    }

    #[test]
    fn masked_triangles_consult_the_filter_and_rejected_hits_continue() {
        let (tris, masked) = quad_stack();
        let quad_of = |prim: u32| 4 - prim as usize / 2; // after the reverse
        for (name, build) in builders() {
            let accel = build(&tris, &masked);
            // From z = 1.5 towards +z: the first quad in front is the masked one at z = 2.
            let ray = Ray::new(Vec3::new(0.3, -0.2, 1.5), Vec3::Z);
            let seen = std::cell::RefCell::new(Vec::new());
            let reject = |h: &TriangleHit| {
                seen.borrow_mut().push(*h);
                false
            };
            let h = accel.intersect(&ray, f32::INFINITY, &reject).expect("hit");
            assert_eq!(quad_of(h.prim), 2, "{name}: rejected masked z=2 ray continues to z=3: {h:?}");
            assert!((h.t - 1.5).abs() < 1e-5, "{name}");
            let seen = seen.into_inner();
            assert!(!seen.is_empty(), "{name}: the filter was asked");
            for s in &seen {
                assert!(masked[s.prim as usize], "{name}: filter only sees masked triangles");
                let p = tris[s.prim as usize];
                let q = p[0] * (1.0 - s.b1 - s.b2) + p[1] * s.b1 + p[2] * s.b2;
                assert!((q - ray.at(s.t)).length() < 1e-4, "{name}: filter hit is consistent: {s:?}");
            }
            let h = accel.intersect(&ray, f32::INFINITY, &accept_all).expect("hit");
            assert_eq!(quad_of(h.prim), 1, "{name}: accepted masked hit is the closest");
            assert!((h.t - 0.5).abs() < 1e-5, "{name}");
            // Occlusion: only the masked quad lies in (0, 1): rejecting it clears the path.
            assert!(!accel.occluded(&ray, 1.0, &|_| false), "{name}");
            assert!(accel.occluded(&ray, 1.0, &accept_all), "{name}");
            assert!(accel.occluded(&ray, 2.0, &|_| false), "{name}: the opaque z=3 quad blocks");
            // A filter that accepts only the second masked quad (z = 4).
            let only_far = |h: &TriangleHit| quad_of(h.prim) == 3;
            let from_back = Ray::new(Vec3::new(0.3, -0.2, 0.5), Vec3::Z);
            assert_eq!(accel.intersect(&from_back, f32::INFINITY, &only_far).map(|h| quad_of(h.prim)), Some(0), "{name}");
            let between = Ray::new(Vec3::new(0.3, -0.2, 3.5), Vec3::Z);
            assert_eq!(accel.intersect(&between, f32::INFINITY, &only_far).map(|h| quad_of(h.prim)), Some(3), "{name}");
            assert_eq!(accel.intersect(&between, f32::INFINITY, &|_| false).map(|h| quad_of(h.prim)), Some(4), "{name}");
        }
    }

    /// Random soup like the survey's scene B: small triangles in [-1, 1]^3.
    fn soup(n: usize, seed: u64) -> Vec<[Vec3; 3]> {
        let mut rng = Pcg32::new(seed, 1);
        let mut u = || rng.next_f32() * 2.0 - 1.0;
        (0..n)
            .map(|_| {
                let c = Vec3::new(u(), u(), u());
                let mut v = || c + Vec3::new(u(), u(), u()) * 0.03;
                [v(), v(), v()]
            })
            .collect()
    }

    /// Incoherent rays: origins in [-1.5, 1.5]^3, uniform directions, t_max in (0, 3) for
    /// occlusion queries.
    fn random_rays(n: usize, seed: u64) -> Vec<(Ray, f32)> {
        let mut rng = Pcg32::new(seed, 2);
        (0..n)
            .map(|_| {
                let o = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 3.0 - 1.5;
                let d = portal_sampling::warp::sample_uniform_sphere(rng.next_vec2());
                (Ray::new(o, d), rng.next_f32() * 3.0)
            })
            .collect()
    }

    #[cfg(feature = "embree")]
    fn close(a: f32, b: f32) -> bool {
        (a - b).abs() <= 1e-4 * a.abs().max(b.abs())
    }

    /// Masked filter used by the comparisons: accepts a deterministic half of the triangles
    /// (by hash), so both backends face the same decisions.
    fn half_filter(h: &TriangleHit) -> bool {
        hash_u64s(&[7, h.prim as u64]) & 1 == 0
    }

    #[test]
    fn obvhs_matches_brute_force() {
        let tris = soup(2000, 3);
        let masked: Vec<bool> = (0..tris.len()).map(|i| i % 3 == 0).collect();
        matches_brute_force(&ObvhsAccel::new(&tris, &masked), &tris, &masked);
    }

    fn bvh(tris: &[[Vec3; 3]], masked: &[bool], width: NodeWidth) -> WideBvh {
        WideBvh::with_params(tris, masked, ::obvhs::BvhBuildParams::fast_build(), width).unwrap()
    }

    #[test]
    fn bvh_matches_brute_force_at_both_widths() {
        for width in [NodeWidth::Four, NodeWidth::Eight] {
            for (n, seed) in [(1, 5), (3, 6), (5, 7), (2000, 3), (20_000, 8)] {
                let tris = soup(n, seed);
                let masked: Vec<bool> = (0..tris.len()).map(|i| i % 3 == 0).collect();
                let accel = bvh(&tris, &masked, width);
                if width == NodeWidth::Eight {
                    assert_eq!(accel.width(), NodeWidth::best(), "eight-wide where the CPU has AVX2");
                }
                matches_brute_force(&accel, &tris, &masked);
            }
        }
    }

    /// Every closest hit and occlusion answer of `accel` is the brute-force one (the same
    /// watertight test over every triangle; ties in t are not possible in a random soup).
    fn matches_brute_force(accel: &dyn Accel, tris: &[[Vec3; 3]], masked: &[bool]) {
        for (ray, t_max) in random_rays(3000, 4) {
            let wray = crate::geometry::triangle::WatertightRay::new(ray.o, ray.d);
            let mut best: Option<TriangleHit> = None;
            let mut any = false;
            for (i, t) in tris.iter().enumerate() {
                let Some(h) = wray.intersect(t[0], t[1], t[2], 0.0, f32::INFINITY) else { continue };
                let h = TriangleHit { prim: i as u32, t: h.t, b1: h.b1, b2: h.b2 };
                if masked[i] && !half_filter(&h) {
                    continue;
                }
                any |= h.t < t_max;
                if best.is_none_or(|b| h.t < b.t) {
                    best = Some(h);
                }
            }
            assert_eq!(accel.intersect(&ray, f32::INFINITY, &half_filter), best);
            assert_eq!(accel.occluded(&ray, t_max, &half_filter), any);
        }
    }

    #[test]
    fn accel_kind_names() {
        for &k in AccelKind::AVAILABLE {
            assert_eq!(k.name().parse::<AccelKind>(), Ok(k));
            assert_eq!(k.to_string(), k.name());
        }
        assert_eq!(" OBVHS ".parse::<AccelKind>(), Ok(AccelKind::Obvhs));
        assert!("bvh2".parse::<AccelKind>().unwrap_err().to_string().contains("unknown accelerator"));
        #[cfg(not(feature = "embree"))]
        assert!("embree".parse::<AccelKind>().unwrap_err().to_string().contains("--features embree"));
        #[cfg(feature = "embree")]
        assert_eq!("embree".parse::<AccelKind>(), Ok(AccelKind::Embree));
        assert!(build(AccelKind::default(), &floor(), &[false; 2]).name().starts_with("skyport-bvh"));
    }

    /// Embree against obvhs on the same random soup and 100k random rays: same closest
    /// primitive and t (relative 1e-4), same occlusion answers, same filter decisions.
    ///
    /// A ray may legitimately differ where it grazes an edge: the two triangle tests round
    /// differently (ours is Woop et al.'s watertight test, Embree's robust mode its own), so
    /// a ray passing within rounding distance of an edge can hit in one backend and miss in
    /// the other, or hit the next triangle behind. Soup triangles also cross each other; at a
    /// crossing two triangles have the same t, so there the primitive may differ while t
    /// agrees, which we count as agreement. We require under 1e-3 of the rays to differ.
    #[cfg(feature = "embree")]
    #[test]
    fn embree_matches_obvhs_on_random_soup() {
        let tris = soup(50_000, 11);
        let masked: Vec<bool> = (0..tris.len()).map(|i| hash_u64s(&[3, i as u64]) % 10 < 3).collect();
        let rays = random_rays(100_000, 12);
        for robust in [true, false] {
            let reference = ObvhsAccel::new(&tris, &masked);
            let embree = EmbreeAccel::with_options(&tris, &masked, robust).unwrap();
            for (filter_name, filter) in [("accept", &accept_all as HitFilter<'_>), ("half", &half_filter)] {
                let (mut hit_diff, mut occ_diff, mut hits, mut same_prim, mut bary_off) = (0usize, 0usize, 0usize, 0usize, 0usize);
                for (ray, t_max) in &rays {
                    let a = reference.intersect(ray, f32::INFINITY, filter);
                    let b = embree.intersect(ray, f32::INFINITY, filter);
                    match (a, b) {
                        (None, None) => {}
                        (Some(a), Some(b)) if a.prim == b.prim || close(a.t, b.t) => {
                            assert!(close(a.t, b.t), "same prim, different t: {a:?} {b:?}");
                            hits += 1;
                            if a.prim == b.prim {
                                same_prim += 1;
                                if (a.b1 - b.b1).abs() > 1e-3 || (a.b2 - b.b2).abs() > 1e-3 {
                                    bary_off += 1;
                                }
                            }
                            if masked[b.prim as usize] {
                                assert!(filter(&b), "embree returned a rejected masked hit");
                            }
                        }
                        _ => hit_diff += 1,
                    }
                    if reference.occluded(ray, *t_max, filter) != embree.occluded(ray, *t_max, filter) {
                        occ_diff += 1;
                    }
                }
                let n = rays.len() as f64;
                eprintln!(
                    "embree robust={robust} filter={filter_name}: {hits} hits agree ({same_prim} same prim, {bary_off} barycentrics off), \
                     {hit_diff} closest-hit and {occ_diff} occlusion differences of {n}"
                );
                assert!(hits > 20_000, "the soup is hit often enough to test anything: {hits}");
                assert!((hit_diff as f64) < 1e-3 * n, "robust={robust} {filter_name}: {hit_diff} closest hits differ");
                assert!((occ_diff as f64) < 1e-3 * n, "robust={robust} {filter_name}: {occ_diff} occlusion answers differ");
                assert!((bary_off as f64) < 1e-3 * n, "robust={robust} {filter_name}: {bary_off} barycentrics differ");
            }
        }
    }

    #[cfg(feature = "embree")]
    #[test]
    #[should_panic(expected = "filter panicked")]
    fn embree_filter_panic_reaches_the_caller() {
        let (tris, masked) = quad_stack();
        let accel = EmbreeAccel::new(&tris, &masked).unwrap();
        accel.intersect(&Ray::new(Vec3::new(0.3, -0.2, 1.5), Vec3::Z), f32::INFINITY, &|_| panic!("filter panicked"));
    }

    /// Found by fuzzing: many coincident triangles made obvhs build a chain deeper than its
    /// traversal stack. Repeats and zero-area triangles are skipped per mesh; what remains
    /// (coincident copies in different meshes) is an error, not a wrong traversal.
    #[test]
    fn coincident_triangles_never_make_an_untraversable_bvh() {
        use crate::geometry::mesh::TriangleSoup;
        use crate::description::MeshDesc;
        let tri = [Vec3::ZERO, Vec3::X, Vec3::Y];
        let mesh = MeshDesc {
            name: "repeats".into(),
            positions: (0..400).flat_map(|_| tri).chain([Vec3::ONE; 3]).collect(),
            normals: None,
            uvs: None,
            indices: (0..401).map(|k| [3 * k, 3 * k + 1, 3 * k + 2]).collect(),
            material: 0,
            emission: None,
        };
        let mut soup = TriangleSoup::default();
        let skipped = soup.push_mesh(&mesh, crate::geometry::mesh::NO_EMITTER);
        assert_eq!((skipped.invalid, skipped.degenerate), (0, 400), "399 repeats and one point skipped");
        assert_eq!(soup.len(), 1);
        for kind in [AccelKind::Obvhs, AccelKind::Bvh] {
            // Copies are a chain in the binary tree (PLOC cannot separate them); collapsing
            // it to wide nodes divides the depth by two or three, so more copies are needed.
            for copies in [600, 3000] {
                let copies = vec![tri; copies];
                match try_build(kind, &copies, &vec![false; copies.len()]) {
                    Err(e) => assert!(matches!(e, AccelError::TooDeep { .. }) && e.to_string().contains("levels deep"), "{kind}: {e}"),
                    Ok(accel) => {
                        let ray = Ray::new(Vec3::new(0.2, 0.2, 1.0), -Vec3::Z);
                        assert_eq!(accel.intersect(&ray, f32::INFINITY, &accept_all).map(|h| h.t), Some(1.0), "{kind}: {} copies", copies.len());
                    }
                }
            }
            let e = try_build(kind, &vec![tri; 3000], &vec![false; 3000]).err().expect("3000 coincident triangles are refused");
            assert!(matches!(e, AccelError::TooDeep { .. }), "{kind}: {e}");
            let accel = try_build(kind, &floor(), &[false, false]).unwrap();
            assert!(accel.intersect(&Ray::new(Vec3::new(1.0, 1.0, 1.0), -Vec3::Y), f32::INFINITY, &accept_all).is_some());
        }
    }
}
