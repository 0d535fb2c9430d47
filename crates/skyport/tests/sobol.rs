//! The Owen-scrambled Sobol sampler converges to the independent sampler's image, and its
//! images are independent of the thread count. (On box-room, built in code.)

mod common;

use common::box_room::box_room;
use skyport::film::Image;
use skyport::integrator::DomeStrategy;
use skyport::render::{render, NoProgress, RenderSettings};
use skyport::sampler::SamplerKind;
use skyport::scene::{BuildOptions, Scene};

/// Owen's bound on the variance of a scrambled net (Owen 1997, "Monte Carlo variance of
/// scrambled net quadrature", SIAM J. Numer. Anal. 34(5)): at most a small constant (`e` for
/// `(0, m, s)`-nets in base `b >= s`, 2 for base 2 in 2D) times the Monte Carlo variance
/// `sigma^2 / n`. The per-pixel variance a render stores is the i.i.d. formula `s^2 / n`,
/// which for Sobol samples is not the variance of the pixel's mean; this factor times it
/// bounds it from above (pixels stay independent of each other: each has its own scramble).
const QMC_VARIANCE_BOUND: f64 = 3.0;

fn render_with(scene: &Scene, sampler: SamplerKind, spp: u32, seed: u64, threads: usize) -> Image {
    let integrator = common::integrator_with_strategy(scene, DomeStrategy::Mix);
    render(scene, &RenderSettings { spp, seed, threads, integrator, sampler }, &NoProgress).unwrap().0
}

/// The Sobol image agrees with the independent reference in every block within 4.5 standard
/// errors of the difference: the reference's own (i.i.d.) standard error, and the Sobol
/// image's stored standard error inflated by [`QMC_VARIANCE_BOUND`].
#[test]
fn sobol_converges_to_the_independent_image_on_box_room() {
    let scene = Scene::build(box_room(48, 36), &BuildOptions::default()).unwrap();
    let reference = render_with(&scene, SamplerKind::Independent, 1024, 1, 0);
    let sobol = render_with(&scene, SamplerKind::Sobol, 1024, 2, 0);
    for channel in 0..3 {
        let (ms, mr) = (common::block_means(&sobol, 4, channel), common::block_means(&reference, 4, channel));
        for (k, ((xs, ss), (xr, sr))) in ms.iter().zip(&mr).enumerate() {
            let se = (sr * sr + QMC_VARIANCE_BOUND * ss * ss).sqrt();
            let z = (xs - xr) / se;
            assert!(z.abs() < 4.5, "channel {channel}, block {k}: sobol {xs:.5} vs {xr:.5} (z = {z:.2}, se {se:.2e})");
            assert!(se < 0.01 * xr.abs().max(1e-3), "channel {channel}, block {k}: standard error {se:.2e} too large to be useful ({xr:.4}, sobol se {ss:.2e}, ref {sr:.2e})");
        }
    }
    // The whole image: its mean within the same combined error.
    let mean = |img: &Image| img.pixels.iter().map(|p| p[0] as f64 + p[1] as f64 + p[2] as f64).sum::<f64>() / img.pixels.len() as f64;
    let var = |img: &Image| img.variance.iter().map(|v| v[0] as f64 + v[1] as f64 + v[2] as f64).sum::<f64>() / (img.pixels.len() as f64).powi(2);
    let se = (var(&reference) + QMC_VARIANCE_BOUND * var(&sobol)).sqrt();
    assert!((mean(&sobol) - mean(&reference)).abs() < 4.5 * se, "image means {} vs {} (se {se:.2e})", mean(&sobol), mean(&reference));
}

/// Sobol renders are the same bit for bit on 1 and on 3 threads, and differ from the
/// independent sampler's (the kind is in effect).
#[test]
fn sobol_images_do_not_depend_on_the_thread_count() {
    let scene = Scene::build(box_room(20, 14), &BuildOptions::default()).unwrap();
    let one = render_with(&scene, SamplerKind::Sobol, 8, 5, 1);
    let three = render_with(&scene, SamplerKind::Sobol, 8, 5, 3);
    assert_eq!(one, three);
    assert_ne!(one, render_with(&scene, SamplerKind::Independent, 8, 5, 1));
}
