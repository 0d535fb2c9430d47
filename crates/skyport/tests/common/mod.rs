//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

use glam::Vec3;
use skyport::compare::{compare, REL_MSE_EPSILON};
use skyport::film::Image;
use skyport::geometry::Ray;
use skyport::integrator::{setup, DomeStrategy, IntegratorOptions, PathCounters, PathIntegrator, PortalPick};
use skyport::render::{render, NoProgress, RenderSettings};
use skyport::sampler::{Sampler, SamplerKind};
use skyport::scene::{BuildOptions, Scene};
use skyport::description::SceneDescription;

pub mod box_room;

/// `../shared/scenes` beside the repository. The tests that need it are
/// `#[ignore = "needs ../shared/scenes"]` (CI runs them with `--include-ignored`): without
/// it they fail, they never pass by not running.
pub fn shared_scenes() -> PathBuf {
    let p = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/scenes"));
    assert!(p.is_dir(), "{} not found: this test needs ../shared/scenes beside the repository", p.display());
    p
}

/// Mean and standard error of `n` independent one-path estimates of the radiance along a ray
/// (luminance-free: channel 0, the test scenes are grey).
pub fn estimate_radiance(scene: &Scene, integrator: &PathIntegrator, o: Vec3, d: Vec3, n: u32, seed: u64) -> (f64, f64) {
    let mut counters = PathCounters::default();
    let (mut sum, mut sum_sq) = (0.0f64, 0.0f64);
    for i in 0..n {
        let mut sampler = Sampler::new(SamplerKind::Independent, seed, 0, 0, i);
        let l = integrator.li(scene, Ray::new(o, d.normalize()), &mut sampler, &mut counters).x as f64;
        sum += l;
        sum_sq += l * l;
    }
    let nf = n as f64;
    let mean = sum / nf;
    let var = (sum_sq / nf - mean * mean).max(0.0) * nf / (nf - 1.0);
    (mean, (var / nf).sqrt())
}

/// Renders at `w` x `h`, `spp` samples, seed `seed`, sampling the dome by itself.
pub fn render_at(mut desc: SceneDescription, w: u32, h: u32, spp: u32, seed: u64) -> Image {
    desc.film.width = w;
    desc.film.height = h;
    desc.film.crop = None;
    let scene = Scene::build(desc, &BuildOptions::default()).expect("scene builds");
    let integrator = PathIntegrator::from_desc(&scene.settings.integrator);
    render(&scene, &RenderSettings { spp, seed, threads: 0, integrator, sampler: SamplerKind::Independent }, &NoProgress).expect("renders").0
}

/// relMSE of `a` against `b`, and the relMSE two independent renders with these standard
/// errors would have on average: mean over pixels and channels of (var_a + var_b) / (b^2 + eps).
pub fn rel_mse_and_noise_level(a: &Image, b: &Image) -> (f64, f64) {
    let rel = compare(&a.pixels, &b.pixels).unwrap().rel_mse;
    let mut noise = 0.0;
    for i in 0..a.pixels.len() {
        for k in 0..3 {
            let r = b.pixels[i][k] as f64;
            noise += (a.variance[i][k] as f64 + b.variance[i][k] as f64) / (r * r + REL_MSE_EPSILON);
        }
    }
    (rel, noise / (3 * a.pixels.len()) as f64)
}

/// The integrator of `scene` with dome strategy `strategy` (portals picked by solid angle
/// times radiance, `mix` at 0.5).
pub fn integrator_with_strategy(scene: &Scene, strategy: DomeStrategy) -> PathIntegrator {
    let options = IntegratorOptions { portal_pick: PortalPick::SolidAngleRadiance, portal_weight: 0.5, ..IntegratorOptions::new(strategy) };
    setup(scene, &options).expect("the integrator sets up")
}

/// Renders `scene` with dome strategy `strategy` (as [`integrator_with_strategy`]), checking
/// that the strategy is in effect.
pub fn render_with_strategy(scene: &Scene, strategy: DomeStrategy, spp: u32, seed: u64) -> Image {
    let integrator = integrator_with_strategy(scene, strategy);
    assert_eq!(integrator.dome_sampling.strategy(), strategy, "strategy must be in effect");
    render(scene, &RenderSettings { spp, seed, threads: 0, integrator, sampler: SamplerKind::Independent }, &NoProgress).unwrap().0
}

/// Means and standard errors of channel `channel` over a grid of `blocks` x `blocks` image
/// blocks (pixels are independent, so a block's variance is the sum of its pixels'
/// variances over the squared pixel count).
pub fn block_means(img: &Image, blocks: u32, channel: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for by in 0..blocks {
        for bx in 0..blocks {
            let (mut sum, mut var, mut n) = (0.0f64, 0.0f64, 0.0f64);
            for y in by * img.height / blocks..(by + 1) * img.height / blocks {
                for x in bx * img.width / blocks..(bx + 1) * img.width / blocks {
                    let i = (y * img.width + x) as usize;
                    sum += img.pixels[i][channel] as f64;
                    var += img.variance[i][channel] as f64;
                    n += 1.0;
                }
            }
            out.push((sum / n, var.sqrt() / n));
        }
    }
    out
}

/// Every block of a 4 x 4 grid of `a` agrees with the same block of `b` within 4.5 combined
/// standard errors (channel 0), and each block's standard error resolves a 3% error.
pub fn assert_images_agree(name: &str, a: &Image, b: &Image) {
    let (ma, mb) = (block_means(a, 4, 0), block_means(b, 4, 0));
    for (k, ((xa, sa), (xb, sb))) in ma.iter().zip(&mb).enumerate() {
        let se = (sa * sa + sb * sb).sqrt();
        let z = (xa - xb) / se;
        assert!(z.abs() < 4.5, "{name}: block {k}: {xa:.5} vs {xb:.5} (z = {z:.2}, se {se:.2e})");
        // The test must be able to see a 3% error in every block.
        assert!(se < 0.01 * xb.abs().max(1e-3), "{name}: block {k}: standard error {se:.2e} too large to be useful");
    }
}
