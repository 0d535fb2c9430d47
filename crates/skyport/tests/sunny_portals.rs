//! Portal-masked environment sampling and the `auto` mixture in the renderer: their
//! densities are what they sample (chi-square, pdf consistency, integral), the pilot's
//! choice does not depend on the thread count, and under a sunny sky every strategy
//! converges to the dome image on `box-room`.

mod common;

use std::sync::Arc;

use glam::{Mat4, Vec2, Vec3};
use portal_sampling::chi2::{check_pdf_consistency, sidak_significance, ChiSquareTest};
use skyport::integrator::dome_sampling::{DomeSampling, ShadingContext};
use common::box_room::box_room;
use skyport::integrator::{setup, DomeStrategy, IntegratorOptions, PortalPick};
use skyport::lights::dome::EnvMap;
use skyport::materials::Bitmap;
use skyport::description::DomeDesc;
use skyport_loaders::load::{dome_from_env, EnvSpec};
use skyport::scene::{BuildOptions, Scene};
use skyport::Rgb;

const SIGNIFICANCE: f64 = 0.01;


/// A smooth but strongly non-uniform sky: a broad lobe 60 times brighter than the rest,
/// towards the window and up, so that every technique has something to find.
fn lobe_sky() -> DomeDesc {
    let (w, h) = (128u32, 64u32);
    let centre = Vec3::new(1.0, 0.6, 0.2).normalize();
    let texels = (0..w * h)
        .map(|i| {
            let uv = Vec2::new(((i % w) as f32 + 0.5) / w as f32, ((i / w) as f32 + 0.5) / h as f32);
            let d = EnvMap::uv_to_direction(uv);
            Rgb::splat(0.2 + 12.0 * (-(1.0 - d.dot(centre)) / 0.04).exp())
        })
        .collect();
    DomeDesc::EnvMap { image: Arc::new(Bitmap::new(w, h, texels)), scale: 1.0, to_world: Mat4::IDENTITY, source: "lobe sky".into() }
}

/// box-room at `width` x `height` under [`lobe_sky`], built.
fn box_room_under_lobe_sky(width: u32, height: u32) -> Scene {
    let mut desc = box_room(width, height);
    desc.dome = Some(lobe_sky());
    Scene::build(desc, &BuildOptions::default()).unwrap()
}

fn sampling(scene: &Scene, strategy: DomeStrategy) -> DomeSampling {
    common::integrator_with_strategy(scene, strategy).dome_sampling
}

/// Shading points: beside the window, mid-room, on the floor under the skylight, and
/// outside, above and beyond the window wall (no portal faces it: the dome's own sampling
/// takes over).
const POINTS: [Vec3; 4] = [Vec3::new(3.5, 1.5, 2.0), Vec3::new(2.0, 1.0, 2.0), Vec3::new(1.5, 0.01, 2.0), Vec3::new(5.0, 4.0, 2.0)];

/// Each mixture's directions follow its own pdf, which integrates to one, and `sample`
/// returns `pdf` of its direction: the four-technique mixture before tuning (every
/// technique 1/4, the learned dome trained), the learned dome's preset and portal-masked
/// sampling alone, whose samples may rarely fail at the portal's rim (the chi-square test's
/// extra cell counts them against `1 − ∫pdf`).
/// (Relative tolerance 1e-2: near the poles an `f32` direction fixes `sin θ`, and with it
/// the env map's density, only to a few parts in a thousand.)
#[test]
fn every_mixture_samples_its_own_pdf() {
    let scene = box_room_under_lobe_sky(16, 12);
    let dome = scene.lights.dome.as_ref().unwrap();
    let learned = sampling(&scene, DomeStrategy::Learned);
    let guide = learned.learned_dome().cloned();
    assert!(guide.is_some(), "the learned dome is trained");
    let untuned = DomeSampling::new(DomeStrategy::Auto, scene.portals.clone(), dome, PortalPick::SolidAngleRadiance, 0.5).unwrap().with_learned_dome(guide);
    let members: Vec<_> = untuned.weights().members().collect();
    assert_eq!(members.len(), 4, "{members:?}");
    assert!(members.iter().all(|&(_, w)| (w - 0.25).abs() < 1e-6), "{members:?}");
    let cases = [("four techniques", untuned), ("learned", learned), ("portal-masked", sampling(&scene, DomeStrategy::PORTAL_MASKED))];
    let tests = cases.len() * POINTS.len();
    // The floor's orientation: the points lie in the floor's learned leaves or above them;
    // every other point on a surface that only reflects (its horizon leaves no portal out:
    // portal-sampling's tests check the portals it does).
    let n = Vec3::Y;
    for (name, s) in &cases {
        for (k, &p) in POINTS.iter().enumerate() {
            let seed = 17 + k as u64;
            let at = ShadingContext { p, n, reflects_only: k % 2 == 0 };
            let pdf = |d: Vec3| f64::from(s.pdf(dome, &at, d));
            let consistency = check_pdf_consistency(20_000, seed, 1e-2, |u, u1| s.sample(dome, &at, u1, u).map(|x| (x.direction, x.pdf)), |d| pdf(*d));
            assert!(consistency.passes(), "{name} at {p}: {consistency:?}");
            // Bins split at most twice: the portals' rims make the density discontinuous, and
            // deeper quadrature costs seconds per case for no change in the verdict.
            let result = ChiSquareTest::sphere(32, 64).with_max_depth(2).run(100_000, seed, |u, u1| s.sample(dome, &at, u1, u).map(|x| x.direction), pdf);
            assert!(result.passes(sidak_significance(SIGNIFICANCE, tests)), "{name} at {p}: {result}");
            // The chi-square bins' quadrature is coarse at the portals' rims (5e-3); a finer
            // one, good to 1e-4, at one point (each technique alone is integrated to 1e-4 in
            // portal-sampling's tests).
            let (integral, tolerance) = if k == 1 {
                (ChiSquareTest::sphere(64, 128).with_max_depth(2).integrate(pdf), 5e-4)
            } else {
                (result.pdf_integral, 1e-2)
            };
            assert!((integral - 1.0).abs() < tolerance, "{name} at {p}: ∫pdf = {integral}");
        }
    }
}

/// The techniques' probabilities at a point: an unavailable technique's share goes to the
/// others, and where no portal faces the point only the dome's sampling is left.
#[test]
fn unavailable_techniques_hand_their_probability_to_the_others() {
    let scene = box_room_under_lobe_sky(16, 12);
    let dome = scene.lights.dome.as_ref().unwrap();
    let masked = sampling(&scene, DomeStrategy::PORTAL_MASKED);
    let outside = POINTS[3];
    // Outside the room portal-masked sampling is the dome's own sampling, pdf for pdf.
    for d in [Vec3::Y, Vec3::new(1.0, 0.6, 0.2).normalize(), -Vec3::Z] {
        assert_eq!(masked.pdf(dome, &ShadingContext { p: outside, n: Vec3::Y, reflects_only: false }, d), dome.pdf(d));
    }
    // Inside, the pdf of a direction through no portal is 0 for portal-masked sampling alone.
    assert_eq!(masked.pdf(dome, &ShadingContext { p: POINTS[1], n: Vec3::Y, reflects_only: false }, -Vec3::Y), 0.0);
}

/// The pilot's choice is the same for any thread count and any render seed.
#[test]
fn auto_weights_do_not_depend_on_the_thread_count() {
    let scene = box_room_under_lobe_sky(32, 24);
    let tuned = |threads| {
        let options = IntegratorOptions { portal_pick: PortalPick::SolidAngleRadiance, portal_weight: 0.5, threads, ..IntegratorOptions::new(DomeStrategy::Auto) };
        let s = setup(&scene, &options).unwrap().dome_sampling;
        let t = s.tuning().unwrap().clone();
        (t.weights, t.vertices, t.contributing, t.predictions)
    };
    let one = tuned(1);
    assert_eq!(one, tuned(2));
    assert!(one.2 > 1000, "the pilot saw too little light: {one:?}");
}


/// Under the strong-sun sky (rustig_koppie), portal-masked sampling, the auto mixture and
/// `mix` converge to the dome-sampled image: the whole image's mean within 4.5 combined
/// standard errors (below 0.8% of it), and every one of 3 x 3 blocks too (each below 5%:
/// the dome-sampled reference is noisy where only the sky, not the sun, reaches a block).
/// Direct light only: that is where the strategies differ; deeper vertices repeat the same
/// estimator, and light bounced off the small sunlit patches would swamp the test's noise.
#[test]
#[ignore = "needs ../shared/scenes"]
fn every_strategy_converges_to_the_dome_image_under_a_sun() {
    let sky = common::shared_scenes().join("env/rustig_koppie_puresky_1k.hdr");
    let mut desc = box_room(36, 27);
    desc.dome = Some(dome_from_env(&EnvSpec::File(sky)).expect("the sky loads"));
    desc.integrator.max_depth = 2;
    let scene = Scene::build(desc, &BuildOptions::default()).unwrap();
    let reference = common::render_with_strategy(&scene, DomeStrategy::DOME, 4096, 11);
    // auto may choose mostly dome sampling here (the cheapest, on this small image): it
    // gets more samples, as noisy as the reference.
    for (strategy, spp) in [(DomeStrategy::PORTAL_MASKED, 1024), (DomeStrategy::Auto, 2048), (DomeStrategy::Mix, 1024)] {
        let img = common::render_with_strategy(&scene, strategy, spp, 12);
        for (blocks, max_se) in [(1, 0.008), (3, 0.05)] {
            for (k, ((xa, sa), (xb, sb))) in common::block_means(&img, blocks, 1).iter().zip(&common::block_means(&reference, blocks, 1)).enumerate() {
                let se = (sa * sa + sb * sb).sqrt();
                let z = (xa - xb) / se;
                let name = format!("{} (block {k} of {})", strategy.name(), blocks * blocks);
                assert!(z.abs() < 4.5, "{name}: {xa:.5} vs {xb:.5} (z = {z:.2}, se {se:.2e})");
                assert!(se < max_se * xb.abs(), "{name}: standard error {se:.2e} of {xb:.4} too large to be useful");
            }
        }
    }
}

/// `auto` trains the learned dome only where it pays: in box-room with its portals (which
/// cover both openings exactly) its pilot rejects the learned dome at the probe and training
/// stops there; without the portals (and not looking for them) the learned dome wins a share
/// and trains in full; and a
/// render too short to train more than one round leaves it out.
#[test]
fn auto_trains_the_learned_dome_only_where_it_pays() {
    use skyport::integrator::setup::PROBE_ROUNDS;
    use skyport::integrator::TechniqueKind;
    // Without the search for openings, which would give the portal-less room its portals back.
    let auto = |scene: &Scene, rounds: u32| {
        let options = IntegratorOptions { training_rounds: rounds, threads: 2, find_portals: false, ..IntegratorOptions::new(DomeStrategy::Auto) };
        setup(scene, &options).unwrap().dome_sampling
    };
    let with_portals = Scene::build(box_room(32, 24), &BuildOptions::default()).unwrap();
    let s = auto(&with_portals, 4);
    let trained = s.learned_training().expect("the probe trained");
    assert_eq!(trained.rounds, PROBE_ROUNDS, "{trained}");
    assert_eq!(s.weights().get(TechniqueKind::Learned), 0.0, "{}", s.weights());
    assert!(s.learned_dome().is_none());

    let mut desc = box_room(32, 24);
    desc.portals.clear();
    let without_portals = Scene::build(desc, &BuildOptions::default()).unwrap();
    let s = auto(&without_portals, 4);
    assert_eq!(s.learned_training().map(|t| t.rounds), Some(4));
    assert!(s.weights().get(TechniqueKind::Learned) > 0.0, "{}", s.weights());
    assert!(s.learned_dome().is_some());

    let s = auto(&without_portals, 1);
    assert!(s.learned_training().is_none() && s.weights() == skyport::integrator::TechniqueWeights::only(TechniqueKind::Dome), "{}", s.weights());
}
