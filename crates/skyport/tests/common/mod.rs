//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

use glam::Vec3;
use skyport::geometry::Ray;
use skyport::integrator::{PathCounters, PathIntegrator};
use skyport::sampler::Sampler;
use skyport::scene::Scene;

/// `../shared/scenes` beside the repository, if present.
pub fn shared_scenes() -> Option<PathBuf> {
    let p = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/scenes"));
    if p.is_dir() {
        Some(p)
    } else {
        eprintln!("note: ../shared/scenes not found; skipping this test");
        None
    }
}

/// Mean and standard error of `n` independent one-path estimates of the radiance along a ray
/// (luminance-free: channel 0, the test scenes are grey).
pub fn estimate_radiance(scene: &Scene, integrator: &PathIntegrator, o: Vec3, d: Vec3, n: u32, seed: u64) -> (f64, f64) {
    let mut counters = PathCounters::default();
    let (mut sum, mut sum_sq) = (0.0f64, 0.0f64);
    for i in 0..n {
        let mut sampler = Sampler::new(seed, 0, 0, i);
        let l = integrator.li(scene, Ray::new(o, d.normalize()), &mut sampler, &mut counters).x as f64;
        sum += l;
        sum_sq += l * l;
    }
    let nf = n as f64;
    let mean = sum / nf;
    let var = (sum_sq / nf - mean * mean).max(0.0) * nf / (nf - 1.0);
    (mean, (var / nf).sqrt())
}
