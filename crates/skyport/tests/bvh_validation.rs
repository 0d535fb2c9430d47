//! Fuzzed glTF scenes whose corrupted buffer views put slivers reaching 1e8 to 1e12 beside the
//! box room's 4 m walls: obvhs's debug-build validation (`CwBvh::validate`) rejected their
//! BVHs ("primitive does not fit in parent"), and in release builds rays missed walls. Since
//! vertices beyond `MAX_COORDINATE` are skipped, traversal finds exactly the brute-force
//! closest hit for every ray (breaking it once: with the old limit of 1e15, crash-13 fails),
//! with every pure-Rust backend.

use std::path::Path;

use glam::Vec3;
use portal_sampling::rng::Pcg32;
use portal_sampling::warp::sample_uniform_sphere;
use skyport::geometry::accel::{self, AccelKind};
use skyport::geometry::triangle::WatertightRay;
use skyport::geometry::Ray;
use skyport_loaders::load::{load_scene, SceneLoadOptions};
use skyport::scene::{BuildOptions, Scene};

#[test]
fn every_backend_finds_the_closest_hit_where_obvhs_debug_validation_objects() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/regressions/gltf");
    let mut checked = 0;
    for name in ["crash-13.glb", "crash-14.glb", "crash-15.glb", "crash-16.glb"] {
        let path = dir.join(name);
        let Ok(desc) = load_scene(&path, &SceneLoadOptions::default()) else { continue };
        let Ok(scene) = Scene::build(desc, &BuildOptions::default()) else { continue };
        let tris = &scene.triangles.positions;
        for kind in [AccelKind::Bvh, AccelKind::Obvhs] {
            let bvh = accel::try_build(kind, tris, &vec![false; tris.len()]).unwrap();
            let mut rng = Pcg32::new(7, 7);
            for _ in 0..20_000 {
                let o = Vec3::new(rng.next_f32() * 6.0 - 1.0, rng.next_f32() * 5.0 - 1.0, rng.next_f32() * 6.0 - 1.0);
                let ray = Ray::new(o, sample_uniform_sphere(rng.next_vec2()));
                let wray = WatertightRay::new(ray.o, ray.d);
                let best = tris.iter().filter_map(|t| wray.intersect(t[0], t[1], t[2], 0.0, f32::INFINITY)).map(|h| h.t).fold(f32::INFINITY, f32::min);
                let found = bvh.intersect(&ray, f32::INFINITY, &|_| true).map_or(f32::INFINITY, |h| h.t);
                assert_eq!(found, best, "{name} ({kind}): ray {ray:?}");
            }
        }
        checked += 1;
    }
    assert_eq!(checked, 4, "every scene must load and build");
}
