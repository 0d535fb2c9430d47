//! The GPU's ray queries against the CPU's: the same closest hit (distance), shading normal
//! and shading frame (whose first tangent, from dp/du, orients anisotropic roughness), for
//! camera rays over the demo room (triangles and a sphere) and over Sponza (textured, masked).

mod common;

use glam::Vec2;
use skyport::geometry::Ray;
use skyport::scene::Scene;
use skyport_gpu::{probe, GpuScene};

fn check(name: &str, scene: &Scene, n: u32) {
    let gpu = common::gpu();
    let uploaded = GpuScene::new(&gpu, scene, &skyport::integrator::DomeSampling::dome()).unwrap();
    let (w, h) = skyport::render::image_size(scene);
    let rays: Vec<Ray> = (0..n * n)
        .map(|i| scene.camera.generate_ray(Vec2::new((i % n) as f32 + 0.5, (i / n) as f32 + 0.5) * Vec2::new(w as f32, h as f32) / n as f32))
        .collect();
    let gpu_hits = probe::hits(&gpu, &uploaded, &rays.iter().map(|r| (r.o, r.d)).collect::<Vec<_>>()).unwrap();
    let (mut hits, mut differ, mut frames_differ) = (0, 0, 0);
    for (ray, g) in rays.iter().zip(&gpu_hits) {
        // Masks are decided per mask seed; Sponza's masked leaves are left to the image tests.
        let cpu = scene.intersect(ray, f32::INFINITY, 0);
        match cpu {
            None => assert!(g.t < 0.0, "{name}: the GPU hit at {} where the CPU saw nothing", g.t),
            Some(si) => {
                hits += 1;
                // Another triangle at the same distance (coincident faces, such as Sponza's
                // doubled floors facing away from each other) counts as another hit.
                if (g.t - si.t).abs() > 1e-4 * si.t.max(1.0) || (g.ns + si.ns).length() < 1e-4 {
                    differ += 1;
                    continue;
                }
                // The two triangle tests round the barycentrics differently: interpolated
                // normals agree to about 1e-4.
                let frame = si.shading_frame();
                if (g.ns - si.ns).length() > 1e-3 || (g.tangent - frame.s).length() > 1e-2 {
                    frames_differ += 1;
                    if frames_differ == 1 {
                        eprintln!("{name}: normal {} tangent {} against the CPU's {} and {}", g.ns, g.tangent, si.ns, frame.s);
                    }
                }
            }
        }
    }
    eprintln!("{name}: {hits} of {} rays hit, {differ} of them another surface than the CPU's, {frames_differ} another frame", rays.len());
    assert!(hits > rays.len() / 2);
    assert!(frames_differ * 1000 <= hits, "{name}: {frames_differ} of {hits} shading frames differ");
    assert!(differ * 1000 <= hits, "{name}: {differ} of {hits} hits differ");
}

#[test]
fn gpu_hits_and_shading_frames_are_the_cpus_on_the_demo_room() {
    check("demo room", &common::demo(64, 48), 200);
}

#[test]
#[ignore = "needs ../shared/scenes"]
fn gpu_hits_and_shading_frames_are_the_cpus_on_sponza() {
    check("sponza", &common::shared("sponza/scene.xml", 160, 90), 200);
}
