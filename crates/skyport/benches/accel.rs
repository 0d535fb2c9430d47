//! Acceleration-structure benchmark: first how the cost per ray grows with the triangle count
//! (synthetic lumpy spheres, 2k to 2M triangles), then build time and traversal speed of every
//! backend on the same ray sets of Crytek Sponza, printed as Markdown tables.
//!
//! `cargo bench -p skyport --bench accel [--features embree]`. The Sponza part needs
//! `../shared/scenes` (next to the workspace, or `SKYPORT_SHARED=<dir>`) and is skipped with a
//! message otherwise.
//!
//! Ray sets (1M each, 2 rayon threads, chunks of 1024 rays):
//! (a) primary: camera rays in scanline order, jittered, about 4.3 per pixel;
//! (b) diffuse: from the hit points of (a), cosine-distributed about the geometric normal
//!     (the side the camera sees), closest hit;
//! (c) shadow: occlusion rays from the same hit points to one fixed point (the centre of the
//!     scene's bounding box, inside the atrium).
//! Masked (alpha-tested) triangles go through the renderer's stochastic opacity filter.
//!
//! The machine is shared, so besides wall-clock Mrays/s the table gives Mrays per CPU-second
//! of this process (utime + stime from `/proc/self/stat`), the more stable number.
//! Each entry is the median of 3 runs.

use std::path::PathBuf;
use std::time::Instant;

use glam::{Vec2, Vec3};
use portal_sampling::rng::hash_u64s;
use portal_sampling::warp::sample_cosine_hemisphere;
use portal_sampling::{Frame, Pcg32};
use rayon::prelude::*;
use skyport::geometry::accel::{Accel, ObvhsAccel, ObvhsPreset, TriangleHit, NodeWidth, WideBvh};
use skyport::geometry::ray::offset_ray_origin;
use skyport::geometry::Ray;
use skyport_loaders::mitsuba::{self, LoadOptions};
use skyport::scene::{BuildOptions, Scene};

const RAYS: usize = 1_000_000;
const THREADS: usize = 2;
const RUNS: usize = 3;
const CHUNK: usize = 1024;

/// CPU seconds (user + system) this process has used so far, all threads.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the command name (which is in parentheses and may contain spaces):
    // index 0 is field 3 (state), so utime (field 14) is 11 and stime (15) is 12.
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<f64> = rest.split_whitespace().map(|x| x.parse().unwrap_or(0.0)).collect();
    // Linux reports these in USER_HZ ticks, 100 per second on every common architecture.
    (f.get(11).copied().unwrap_or(0.0) + f.get(12).copied().unwrap_or(0.0)) / 100.0
}

fn machine() -> String {
    let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let model = info.lines().find_map(|l| l.strip_prefix("model name").map(|r| r.trim_start_matches([' ', '\t', ':']).to_string()));
    let cpus = info.lines().filter(|l| l.starts_with("processor")).count();
    let avail = std::thread::available_parallelism().map_or(0, |n| n.get());
    format!("{} ({cpus} logical CPUs, {avail} available to this process)", model.unwrap_or_else(|| "unknown CPU".into()))
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

struct Rays {
    primary: Vec<Ray>,
    diffuse: Vec<Ray>,
    shadow: Vec<(Ray, f32)>,
}


fn make_rays(scene: &Scene) -> Rays {
    let (w, h) = (scene.settings.film.width as usize, scene.settings.film.height as usize);
    let pixels = w * h;
    let primary: Vec<Ray> = (0..RAYS)
        .into_par_iter()
        .map(|i| {
            let mut rng = Pcg32::new(hash_u64s(&[1, i as u64]), 0);
            let px = i % pixels;
            let pos = Vec2::new((px % w) as f32, (px / w) as f32) + rng.next_vec2();
            scene.camera.generate_ray(pos)
        })
        .collect();
    // Hit points of the primary rays, found through the scene (its own obvhs BVH).
    let hits: Vec<(Vec3, Vec3)> = primary
        .par_iter()
        .enumerate()
        .filter_map(|(i, r)| scene.intersect(r, f32::INFINITY, i as u64).map(|si| (si.p, if si.ng.dot(r.d) < 0.0 { si.ng } else { -si.ng })))
        .collect();
    assert!(!hits.is_empty(), "no primary ray hits the scene");
    let (lo, hi) = scene
        .triangles
        .positions
        .iter()
        .flatten()
        .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), &p| (lo.min(p), hi.max(p)));
    let light = (lo + hi) * 0.5;
    let diffuse = (0..RAYS)
        .into_par_iter()
        .map(|j| {
            let (p, n) = hits[j % hits.len()];
            let mut rng = Pcg32::new(hash_u64s(&[2, j as u64]), 0);
            let d = Frame::from_normal(n).to_world(sample_cosine_hemisphere(rng.next_vec2())).normalize();
            Ray::new(offset_ray_origin(p, n, d), d)
        })
        .collect();
    let shadow = (0..RAYS)
        .into_par_iter()
        .map(|j| {
            let (p, n) = hits[j % hits.len()];
            let o = offset_ray_origin(p, n, light - p);
            let to = light - o;
            let dist = to.length();
            (Ray::new(o, to / dist), dist)
        })
        .collect();
    Rays { primary, diffuse, shadow }
}

/// Median wall Mrays/s and Mrays per CPU-second over `RUNS` runs of `f` on `n` rays, and
/// the last run's output.
fn time<T>(n: usize, mut f: impl FnMut() -> T) -> (f64, f64, T) {
    let (mut wall, mut cpu) = (Vec::new(), Vec::new());
    let mut out = None;
    for _ in 0..RUNS {
        let (c0, t0) = (cpu_seconds(), Instant::now());
        out = Some(f());
        let dt = t0.elapsed().as_secs_f64();
        let dc = (cpu_seconds() - c0).max(0.01);
        wall.push(n as f64 / dt / 1e6);
        cpu.push(n as f64 / dc / 1e6);
    }
    (median(wall), median(cpu), out.unwrap())
}

struct Row {
    label: String,
    build_ms: f64,
    build_cpu_ms: f64,
    /// (wall, per CPU-s) for primary, diffuse, shadow.
    speed: [(f64, f64); 3],
    closest: Vec<Option<TriangleHit>>,
    occluded: Vec<bool>,
}

fn measure(label: &str, scene: &Scene, rays: &Rays, build: &dyn Fn() -> Box<dyn Accel>) -> Row {
    let (mut build_ms, mut build_cpu_ms) = (Vec::new(), Vec::new());
    let mut accel = None;
    for _ in 0..RUNS {
        let c0 = cpu_seconds();
        let a = build();
        build_cpu_ms.push((cpu_seconds() - c0) * 1e3);
        build_ms.push(a.build_time().as_secs_f64() * 1e3);
        drop(accel.replace(a));
    }
    let accel = accel.unwrap();
    let closest = |set: &[Ray]| -> Vec<Option<TriangleHit>> {
        set.par_chunks(CHUNK)
            .enumerate()
            .flat_map_iter(|(c, chunk)| {
                let accel = &accel;
                chunk.iter().enumerate().map(move |(k, r)| {
                    let seed = (c * CHUNK + k) as u64;
                    accel.intersect(r, f32::INFINITY, &|h| scene.mask_accepts(h, seed))
                })
            })
            .collect()
    };
    let (pw, pc, _) = time(rays.primary.len(), || closest(&rays.primary));
    let (dw, dc, hits) = time(rays.diffuse.len(), || closest(&rays.diffuse));
    let (sw, sc, occ) = time(rays.shadow.len(), || {
        rays.shadow
            .par_chunks(CHUNK)
            .enumerate()
            .flat_map_iter(|(c, chunk)| {
                let accel = &accel;
                chunk.iter().enumerate().map(move |(k, (r, t))| {
                    let seed = (c * CHUNK + k) as u64;
                    accel.occluded(r, *t, &|h| scene.mask_accepts(h, seed))
                })
            })
            .collect::<Vec<bool>>()
    });
    Row { label: label.to_string(), build_ms: median(build_ms), build_cpu_ms: median(build_cpu_ms), speed: [(pw, pc), (dw, dc), (sw, sc)], closest: hits, occluded: occ }
}

/// A UV sphere of radius about 1 with `k` x `k` quads (2k² triangles), its radius displaced
/// by a few sines so that the surface is not a convex shell (the survey's "lumpy sphere").
fn lumpy_sphere(k: usize) -> Vec<[Vec3; 3]> {
    let p = |i: usize, j: usize| {
        let (theta, phi) = (std::f32::consts::PI * i as f32 / k as f32, std::f32::consts::TAU * j as f32 / k as f32);
        let r = 1.0 + 0.05 * (7.0 * theta).sin() * (5.0 * phi).cos() + 0.02 * (23.0 * phi).sin();
        Vec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin()) * r
    };
    let mut tris = Vec::with_capacity(2 * k * k);
    for i in 0..k {
        for j in 0..k {
            let (a, b, c, d) = (p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1));
            tris.push([a, b, c]);
            tris.push([a, c, d]);
        }
    }
    tris
}

/// How traversal cost grows with the triangle count: lumpy spheres of 2k to 2M triangles,
/// 500k rays from random points inside in random directions (closest hit, every ray hits).
fn scaling_table() {
    const SCALING_RAYS: usize = 500_000;
    println!("## Cost against triangle count (lumpy sphere, {SCALING_RAYS} incoherent rays from inside, closest hit)\n");
    println!("| triangles | backend | build ms | Mrays/CPU-s | CPU ns per ray |");
    println!("|---:|---|---:|---:|---:|");
    let rays: Vec<Ray> = (0..SCALING_RAYS)
        .map(|i| {
            let mut rng = Pcg32::new(hash_u64s(&[9, i as u64]), 0);
            let o = (Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 - 1.0) * 0.5;
            Ray::new(o, portal_sampling::warp::sample_uniform_sphere(rng.next_vec2()))
        })
        .collect();
    for k in [32, 100, 316, 1000] {
        let tris = lumpy_sphere(k);
        let masked = vec![false; tris.len()];
        type Builder<'a> = Box<dyn Fn() -> Box<dyn Accel> + 'a>;
        let backends: Vec<(&str, Builder)> = vec![
            ("skyport BVH8 (AVX2)", Box::new(|| Box::new(WideBvh::with_params(&tris, &masked, obvhs::BvhBuildParams::fast_build(), NodeWidth::Eight).expect("bvh8")))),
            ("obvhs CWBVH `fast_build`", Box::new(|| Box::new(ObvhsAccel::with_preset(&tris, &masked, ObvhsPreset::Fast)))),
        ];
        for (label, build) in &backends {
            let accel = build();
            let (_, cpu, hits) = time(rays.len(), || {
                rays.par_chunks(CHUNK).map(|c| c.iter().filter(|r| accel.intersect(r, f32::INFINITY, &|_| true).is_some()).count()).sum::<usize>()
            });
            assert!(hits as f64 > 0.99 * rays.len() as f64, "rays from inside must hit the sphere: {hits}");
            println!("| {} | {label} | {:.0} | {cpu:.2} | {:.0} |", tris.len(), accel.build_time().as_secs_f64() * 1e3, 1e3 / cpu);
        }
    }
    println!();
}

fn main() {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(THREADS).build().expect("thread pool");
    pool.install(scaling_table);
    let shared = std::env::var_os("SKYPORT_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared"));
    let path = shared.join("scenes/sponza/scene.xml");
    if !path.exists() {
        println!("Sponza part skipped: {} not found (set SKYPORT_SHARED to the shared folder)", path.display());
        return;
    }
    pool.install(|| {
        let t0 = Instant::now();
        let desc = mitsuba::load(&path, &LoadOptions::default()).unwrap_or_else(|e| panic!("loading {}: {e}", path.display()));
        let scene = Scene::build(desc, &BuildOptions::default()).unwrap_or_else(|e| panic!("building the scene: {e}"));
        let tris = &scene.triangles.positions;
        let masked: Vec<bool> = scene.triangles.materials().map(|m| scene.materials[m as usize].opacity.is_some()).collect();
        let load_s = t0.elapsed().as_secs_f64();
        let t0 = Instant::now();
        let rays = make_rays(&scene);
        let rays_s = t0.elapsed().as_secs_f64();

        type Builder<'a> = Box<dyn Fn() -> Box<dyn Accel> + 'a>;
        let backends: Vec<(String, Builder)> = vec![
            ("obvhs CWBVH `fast_build`".into(), Box::new(|| Box::new(ObvhsAccel::with_preset(tris, &masked, ObvhsPreset::Fast)))),
            ("obvhs CWBVH `medium_build`".into(), Box::new(|| Box::new(ObvhsAccel::with_preset(tris, &masked, ObvhsPreset::Medium)))),
            ("skyport BVH4 (SSE)".into(), Box::new(|| Box::new(WideBvh::with_params(tris, &masked, obvhs::BvhBuildParams::fast_build(), NodeWidth::Four).expect("bvh4")))),
            ("skyport BVH8 (AVX2, default)".into(), Box::new(|| Box::new(WideBvh::with_params(tris, &masked, obvhs::BvhBuildParams::fast_build(), NodeWidth::Eight).expect("bvh8")))),
            ("skyport BVH8 medium".into(), Box::new(|| Box::new(WideBvh::with_params(tris, &masked, obvhs::BvhBuildParams::medium_build(), NodeWidth::Eight).expect("bvh8")))),
        ];
        #[cfg(feature = "embree")]
        let (backends, embree_version) = {
            use skyport::geometry::accel::EmbreeAccel;
            let mut backends = backends;
            let v = EmbreeAccel::new(&[], &[]).expect("Embree device").library_version();
            backends.push((format!("Embree {v} robust (default)"), Box::new(|| Box::new(EmbreeAccel::new(tris, &masked).unwrap()))));
            backends.push((format!("Embree {v} non-robust"), Box::new(|| Box::new(EmbreeAccel::with_options(tris, &masked, false).unwrap()))));
            (backends, Some(v))
        };
        #[cfg(not(feature = "embree"))]
        let embree_version: Option<String> = None;

        println!("## Acceleration structures on Sponza\n");
        println!("* machine: {}", machine());
        println!("* scene: {} ({} triangles, {} masked), loaded in {load_s:.1} s; rays generated in {rays_s:.1} s", path.display(), tris.len(), masked.iter().filter(|&&m| m).count());
        println!(
            "* {RAYS} rays per set, {THREADS} rayon threads, chunks of {CHUNK}; median of {RUNS} runs; build times are wall-clock (obvhs builds on the {THREADS} rayon threads, Embree on its own TBB threads)"
        );
        println!("* Embree: {}", embree_version.as_deref().map_or("not built (run with `--features embree`)".to_string(), |v| format!("system libembree3 {v} via the `embree` crate's sys bindings")));
        println!();

        for (label, params) in [("fast_build", obvhs::BvhBuildParams::fast_build()), ("medium_build", obvhs::BvhBuildParams::medium_build())] {
            let b = WideBvh::with_params(tris, &masked, params, NodeWidth::Eight).expect("bvh8");
            let (n, blocks, filled) = b.stats();
            println!("* skyport BVH8 over obvhs `{label}`: {n} nodes, {blocks} triangle blocks ({:.2} triangles a block), depth {}", filled as f64 / blocks as f64, b.depth());
        }
        println!();
        let rows: Vec<Row> = backends.iter().map(|(label, b)| measure(label, &scene, &rays, b.as_ref())).collect();

        println!("| backend | build ms | build CPU ms | primary Mrays/s | primary Mrays/CPU-s | diffuse Mrays/s | diffuse Mrays/CPU-s | shadow Mrays/s | shadow Mrays/CPU-s |");
        println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|");
        for r in &rows {
            let s = r.speed;
            println!(
                "| {} | {:.0} | {:.0} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} |",
                r.label, r.build_ms, r.build_cpu_ms, s[0].0, s[0].1, s[1].0, s[1].1, s[2].0, s[2].1
            );
        }
        let base = &rows[0];
        println!();
        println!("Ratios to `{}` (same run; >1 = faster; build: <1 = faster), and agreement with it on the diffuse and shadow sets:\n", base.label);
        println!("| backend | build time | primary /CPU-s | diffuse /CPU-s | shadow /CPU-s | primary wall | diffuse wall | shadow wall | diffuse: other surface | diffuse: self-hit at t≈0 (reference / this) | diffuse: same triangle, t off | shadow answers differing |");
        println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
        for r in &rows[1..] {
            let close = |a: f32, b: f32| (a - b).abs() <= 1e-4 * a.abs().max(b.abs());
            let (mut other, mut self_ref, mut self_this, mut t_off) = (0usize, 0usize, 0usize, 0usize);
            for (i, (a, b)) in r.closest.iter().zip(&base.closest).enumerate() {
                let near_origin = |h: &Option<TriangleHit>| h.is_some_and(|h| h.t < 1e-5 * rays.diffuse[i].o.abs().max_element());
                match (a, b) {
                    (None, None) => {}
                    (Some(a), Some(b)) if close(a.t, b.t) => {}
                    (Some(a), Some(b)) if a.prim == b.prim => t_off += 1,
                    _ if near_origin(b) => self_ref += 1,
                    _ if near_origin(a) => self_this += 1,
                    _ => other += 1,
                }
            }
            let occ_diff = r.occluded.iter().zip(&base.occluded).filter(|(a, b)| a != b).count();
            let q = |i: usize, cpu: bool| if cpu { r.speed[i].1 / base.speed[i].1 } else { r.speed[i].0 / base.speed[i].0 };
            println!(
                "| {} | {:.2}x | {:.2}x | {:.2}x | {:.2}x | {:.2}x | {:.2}x | {:.2}x | {other} | {self_ref} / {self_this} | {t_off} | {occ_diff} |",
                r.label,
                r.build_ms / base.build_ms,
                q(0, true),
                q(1, true),
                q(2, true),
                q(0, false),
                q(1, false),
                q(2, false)
            );
        }
        let hits = base.closest.iter().filter(|h| h.is_some()).count();
        let blocked = base.occluded.iter().filter(|&&o| o).count();
        println!("\nReference: {hits} of {RAYS} diffuse rays hit, {blocked} of {RAYS} shadow rays are blocked.");
        if rows.len() > 1 {
            println!(
                "Agreement columns count diffuse rays whose closest hits differ (t differs by more than 1e-4 relative): \
                 `other surface` = hit vs miss or another triangle; `self-hit` = one backend hits within \
                 1e-5 x |origin| of the ray origin (a self-hit at float resolution); `same triangle, t off` = same \
                 triangle and barycentrics but a different t (float error of the t computation)."
            );
        }
    });
}
