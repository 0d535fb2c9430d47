//! Path guiding of the bounces (Müller, Gross, Novák 2017, "Practical Path Guiding for
//! Efficient Light-Transport Simulation"): an SD-tree of the incident radiance, a binary
//! tree over positions ([`spatial`]) whose leaves are directional quadtrees ([`quadtree`]),
//! trained by rounds of camera paths before the image and then frozen.
//!
//! - Orientation: one SD-tree per [`orientation`] class of the surface (the dominant axis of
//!   its normal on the side the path arrives from, and its sign; 6 classes). A spatial leaf
//!   of Müller et al.'s single tree that holds a floor and a wall learns the union of their
//!   hemispheres, and half its samples go below one of them and are lost; split by
//!   orientation, the floor's and the wall's guides are learned apart (at most 6x the memory).
//!
//! - Training: round `r` renders `2^r` samples per pixel (not kept) with the guide of the
//!   previous round, recording at every guided vertex the luminance of the radiance the rest
//!   of the path brought back along the sampled direction over that direction's pdf; after
//!   the round the tree is refined (spatially where a leaf saw more than `c √(2^r)` vertices,
//!   until each part would have seen fewer; directionally where a quadrant holds more than 1% of its leaf's energy) and the
//!   recorded energies become the next guide. The seeds are fixed by the render's seed and
//!   the round, the sums fixed-point integers: the same scene, settings and seed give the
//!   same tree on any number of threads, so every pass of a split render trains the same
//!   guide and passes merge bit for bit.
//! - Rendering: at a vertex whose material reflects without transmission and has a
//!   non-delta component, the next direction comes from the one-sample mixture
//!   `GUIDE_FRACTION · guide + (1 - GUIDE_FRACTION) · BSDF` (Müller et al.'s fixed 50/50;
//!   the BSDF keeps its share, so the estimator stays unbiased wherever the guide is wrong
//!   or empty), and that mixture's pdf is the BSDF pdf in every MIS weight: next-event
//!   estimation's and that of a BSDF ray that escapes to the dome or hits an emitter.
//!
//! - Learned dome ([`Learn::Dome`]): the same SD-trees, trained instead on the dome radiance
//!   that next-event estimation and escaping BSDF rays found unoccluded (luminance over the
//!   sampling pdf), so that a leaf learns where the sky is seen from its region; it is a
//!   dome technique (`dome_sampling/learned.rs`) of the `learned` and `auto` strategies,
//!   whose mixture pdf is in the MIS weights of next-event estimation and escaping rays.
//!
//! Memory is bounded by [`GuidingOptions::max_bytes`] (spatial splits stop at the bound)
//! and reported in [`GuideStats`].

pub mod quadtree;
pub mod spatial;

use std::sync::Arc;
use std::time::{Duration, Instant};

use glam::{Vec2, Vec3};
use portal_sampling::hash_u64s;
use rayon::prelude::*;

use self::quadtree::{DirectionalQuadtree, QuadtreeRecorder};
use self::spatial::{LeafRecorder, SpatialTree};
use super::path::{PathCounters, PathIntegrator};
use crate::cpu_time::{cpu_time_since, process_cpu_time};
use crate::film::PixelFilter;
use crate::geometry::Ray;
use crate::sampler::{Sampler, SamplerKind};
use crate::scene::Scene;
use crate::spectrum::luminance;
use crate::Rgb;

/// The guide's default memory bound: 64 MiB.
pub const DEFAULT_MAX_BYTES: usize = 64 << 20;

/// Training rounds of a render given a time budget, whose sample count is not known in
/// advance: 15 spp of training, as for a 64 spp render.
pub const TIME_BUDGET_ROUNDS: u32 = 4;

/// Probability of sampling the guide rather than the BSDF at a guided vertex.
pub const GUIDE_FRACTION: f32 = 0.5;

/// What a guide learns.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Learn {
    /// The incident radiance the bounces bring back: guides BSDF sampling.
    Bounces,
    /// The dome radiance seen unoccluded: guides next-event estimation of the dome.
    Dome,
}

/// Müller et al.'s spatial subdivision constant `c` (sec. 3.3): a leaf that saw more than
/// `c √(2^r)` vertices in round `r` is split.
pub const SPATIAL_SPLIT: f64 = 12_000.0;

/// The spatial subdivision constant of a learned dome: it records only the unoccluded dome
/// samples, far fewer than a path has vertices, and the sky seen through an opening changes
/// quickly with position. Measured on the living room at 64 spp (relMSE 8.9e-2 at 2000,
/// 7.8e-2 at 300, 8.2e-2 at 100, where smaller leaves learn from too few samples).
pub const DOME_SPATIAL_SPLIT: f64 = 300.0;

/// Most nodes of one directional quadtree.
const MAX_QUADTREE_NODES: usize = 4096;

/// Tells the training seeds from the render's.
const TRAINING_TAG: u64 = 0x6775_6964_655f_7472;
/// Tells a learned dome's training seeds from those of the guide of the bounces.
const DOME_TAG: u64 = 0x646f_6d65;

/// Whether to guide the bounces.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Guiding {
    /// BSDF sampling only.
    #[default]
    Off,
    /// Train an SD-tree before the image and sample from it.
    On,
}

impl Guiding {
    /// Every setting.
    pub const ALL: [Guiding; 2] = [Guiding::Off, Guiding::On];

    /// The name on the command line and in headers.
    pub fn name(self) -> &'static str {
        match self {
            Guiding::Off => "off",
            Guiding::On => "on",
        }
    }

    /// The setting of a [`name`](Self::name).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|g| g.name() == name)
    }
}

/// How to train the guide.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GuidingOptions {
    /// What the guide learns.
    pub learn: Learn,
    /// Training rounds (round `r` renders `2^r` samples per pixel).
    pub rounds: u32,
    /// The render's seed (the training's seeds derive from it).
    pub seed: u64,
    /// The random numbers of the training paths.
    pub sampler: SamplerKind,
    /// Worker threads (0 = all cores); the guide does not depend on it.
    pub threads: usize,
    /// Bound on the guide's memory in bytes.
    pub max_bytes: usize,
    /// The spatial subdivision constant `c` ([`SPATIAL_SPLIT`]; smaller splits sooner).
    pub spatial_split: f64,
}

impl GuidingOptions {
    /// Learning `what` in `rounds` rounds seeded by `seed` with `sampler` on `threads`
    /// threads, within [`DEFAULT_MAX_BYTES`], splitting space by [`SPATIAL_SPLIT`] (the
    /// bounces) or [`DOME_SPATIAL_SPLIT`] (the dome).
    pub fn new(what: Learn, rounds: u32, seed: u64, sampler: SamplerKind, threads: usize) -> Self {
        let spatial_split = match what {
            Learn::Bounces => SPATIAL_SPLIT,
            Learn::Dome => DOME_SPATIAL_SPLIT,
        };
        GuidingOptions { learn: what, rounds, seed, sampler, threads, max_bytes: DEFAULT_MAX_BYTES, spatial_split }
    }

    /// The default number of rounds for a render of `spp` samples per pixel: as many as
    /// keep training within a quarter of the render (`2^rounds - 1 <= spp / 4`), 1 to 6.
    pub fn rounds_for(spp: u32) -> u32 {
        (spp / 4 + 1).max(1).ilog2().clamp(1, 6)
    }
}

/// What training built and cost.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GuideStats {
    /// Rounds trained.
    pub rounds: u32,
    /// Samples per pixel rendered in training, all rounds.
    pub training_spp: u32,
    /// Leaves of the spatial tree.
    pub spatial_leaves: usize,
    /// Directional nodes, all leaves.
    pub quadtree_nodes: usize,
    /// Memory of the frozen guide.
    pub bytes: usize,
    /// Wall-clock time of training.
    pub time: Duration,
    /// CPU time of the process during training (`None` where unknown).
    pub cpu_time: Option<Duration>,
}

impl std::fmt::Display for GuideStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "guide trained in {} rounds ({} spp) in {:.2} s",
            self.rounds,
            self.training_spp,
            self.time.as_secs_f64()
        )?;
        if let Some(cpu) = self.cpu_time {
            write!(f, ", {:.2} CPU s", cpu.as_secs_f64())?;
        }
        write!(
            f,
            ": {} spatial leaves, {} directional nodes, {:.1} MiB (default bound {} MiB)",
            self.spatial_leaves,
            self.quadtree_nodes,
            self.bytes as f64 / (1 << 20) as f64,
            DEFAULT_MAX_BYTES >> 20
        )
    }
}

/// Orientation classes of a surface ([`orientation`]).
pub const ORIENTATIONS: usize = 6;

/// The orientation class of a surface whose normal, turned to the side the path arrives
/// from, is `n`: `2 * axis + (negative)` of its largest component.
#[inline]
pub fn orientation(n: Vec3) -> usize {
    let a = n.abs();
    let axis = if a.x >= a.y && a.x >= a.z {
        0
    } else if a.y >= a.z {
        1
    } else {
        2
    };
    2 * axis + usize::from(n[axis] < 0.0)
}

/// A trained, frozen guide.
#[derive(Debug)]
pub struct Guide {
    /// One tree per orientation class.
    trees: [SpatialTree<Option<DirectionalQuadtree>>; ORIENTATIONS],
    /// What training built and cost.
    pub stats: GuideStats,
}

/// Why a guide cannot be trained.
#[derive(Debug, thiserror::Error)]
pub enum GuidingError {
    /// The worker threads could not be started.
    #[error("cannot start the guide's training threads: {0}")]
    Threads(rayon::ThreadPoolBuildError),
}

impl Guide {
    /// The directional distribution at `p` on a surface of orientation class `class`
    /// ([`orientation`]), if its leaf learned any energy.
    #[inline]
    pub fn at(&self, p: Vec3, class: usize) -> Option<&DirectionalQuadtree> {
        self.trees[class].leaf(p).as_ref()
    }
}

/// Bytes of a frozen guide with `leaves` spatial leaves and `nodes` quadtree nodes.
fn guide_bytes(spatial_nodes: usize, leaves: usize, nodes: usize) -> usize {
    spatial_nodes * 12 + leaves * (std::mem::size_of::<Option<DirectionalQuadtree>>() + 4) + nodes * 32
}

/// The scene's bounding box, grown by a little so that no surface lies on its border.
fn scene_bounds(scene: &Scene) -> (Vec3, Vec3) {
    let Some((lo, hi)) = scene.bounds() else { return (Vec3::splat(-1.0), Vec3::splat(2.0)) };
    let margin = (hi - lo).max_element().max(1e-3) * 1e-3;
    (lo - Vec3::splat(margin), hi - lo + Vec3::splat(2.0 * margin))
}

/// Trains a guide of `options.learn` for `integrator` in `scene` (whose own guide of that
/// kind, if any, is replaced round by round: the guide of the bounces, or the guide its dome
/// strategy's learned technique samples; a guide of the other kind is used as it is).
pub fn train(scene: &Scene, integrator: &PathIntegrator, options: &GuidingOptions) -> Result<Guide, GuidingError> {
    train_while(scene, integrator, options, &mut |_, _| true)
}

/// [`train`], asking `go_on` after each round but the last, with the round's index and the
/// guide so far, whether to train the next (`false`: that guide is the result, as if
/// `options.rounds` had been fewer). The time `go_on` takes is not counted in the guide's
/// [`GuideStats`].
pub fn train_while(
    scene: &Scene,
    integrator: &PathIntegrator,
    options: &GuidingOptions,
    go_on: &mut dyn FnMut(u32, &Arc<Guide>) -> bool,
) -> Result<Guide, GuidingError> {
    let what = options.learn;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(options.threads).build().map_err(GuidingError::Threads)?;
    let start = Instant::now();
    let cpu_start = process_cpu_time();
    let (min, size) = scene_bounds(scene);
    let mut recorders: [SpatialTree<LeafRecorder>; ORIENTATIONS] = std::array::from_fn(|_| SpatialTree::new(min, size, LeafRecorder::new(QuadtreeRecorder::root())));
    let mut guide: Option<Arc<Guide>> = None;
    let (mut excluded, mut excluded_cpu) = (Duration::ZERO, Some(Duration::ZERO));
    let mut training_spp = 0;
    let rounds = options.rounds.max(1);
    for round in 0..rounds {
        let spp = 1u32 << round;
        training_spp += spp;
        let mut tracer = integrator.clone();
        match what {
            Learn::Bounces => tracer.guide = guide.clone(),
            Learn::Dome => tracer.dome_sampling = std::mem::take(&mut tracer.dome_sampling).with_learned_dome(guide.clone()),
        }
        let seed = match what {
            Learn::Bounces => hash_u64s(&[options.seed, TRAINING_TAG, u64::from(round)]),
            Learn::Dome => hash_u64s(&[options.seed, TRAINING_TAG, DOME_TAG, u64::from(round)]),
        };
        pool.install(|| record_round(scene, &tracer, &recorders, options.sampler, seed, spp, what));
        let filled = recorders.each_ref().map(SpatialTree::finish);
        let frozen = filled.each_ref().map(|f| f.map_split(|(q, _)| ((q.energy() > 0.0).then(|| q.clone()), 0)));
        let nodes: usize = frozen.iter().flat_map(|t| t.leaves().flatten()).map(DirectionalQuadtree::node_count).sum();
        let leaves: usize = frozen.iter().map(|t| t.leaves().count()).sum();
        let spatial_nodes: usize = frozen.iter().map(SpatialTree::node_count).sum();
        let stats = GuideStats {
            rounds: round + 1,
            training_spp,
            spatial_leaves: leaves,
            quadtree_nodes: nodes,
            bytes: guide_bytes(spatial_nodes, leaves, nodes),
            ..GuideStats::default()
        };
        let frozen = Arc::new(Guide { trees: frozen, stats });
        let asked = (Instant::now(), process_cpu_time());
        let stop = round + 1 < rounds && !go_on(round, &frozen);
        excluded += asked.0.elapsed();
        excluded_cpu = excluded_cpu.zip(cpu_time_since(asked.1)).map(|(a, b)| a + b);
        guide = Some(frozen);
        if stop {
            break;
        }
        if round + 1 < rounds {
            // The next round's topology: split where many vertices were seen, while the
            // refined guide stays within the memory bound.
            let threshold = options.spatial_split * f64::from(spp).sqrt();
            let levels = |n: u64| if n as f64 > threshold { (n as f64 / threshold).log2().ceil() as u32 } else { 0 };
            let refined = filled.each_ref().map(|f| f.leaves().map(|(q, _)| q.refined(MAX_QUADTREE_NODES)).collect::<Vec<QuadtreeRecorder>>());
            let all_leaves = || filled.iter().flat_map(|f| f.leaves());
            let new_leaves: usize = all_leaves().map(|(_, n)| 1usize << levels(*n)).sum();
            let refined_nodes: usize = all_leaves().zip(refined.iter().flatten()).map(|((_, n), q)| q.node_count() << levels(*n)).sum();
            let may_split = guide_bytes(spatial_nodes + 2 * new_leaves, new_leaves, refined_nodes) <= options.max_bytes;
            let mut refined = refined.into_iter();
            recorders = filled.each_ref().map(|f| {
                let mut next = refined.next().expect("one refined set per orientation").into_iter();
                f.map_split(|(_, n)| {
                    let q = next.next().expect("one refined quadtree per leaf");
                    (LeafRecorder::new(q), if may_split { levels(*n) } else { 0 })
                })
            });
        }
    }
    let guide = Arc::try_unwrap(guide.expect("at least one round")).expect("the training tracers and go_on keep no guide");
    let cpu_time = cpu_time_since(cpu_start).zip(excluded_cpu).map(|(a, b)| a.saturating_sub(b));
    Ok(Guide { stats: GuideStats { time: start.elapsed().saturating_sub(excluded), cpu_time, ..guide.stats }, ..guide })
}

/// One training round: `spp` camera paths per pixel traced with `tracer`'s guides, what
/// `what` learns recorded into the recorder of its orientation class.
fn record_round(
    scene: &Scene,
    tracer: &PathIntegrator,
    recorders: &[SpatialTree<LeafRecorder>; ORIENTATIONS],
    sampler: SamplerKind,
    seed: u64,
    spp: u32,
    what: Learn,
) {
    let (x0, y0, width, height) = scene.settings.film.region();
    let filter = PixelFilter::new(scene.settings.film.filter);
    let row = |y: u32, recorder: &mut dyn FnMut(&mut Sampler, Ray, &mut PathCounters)| {
        let mut counters = PathCounters::default();
        for x in x0..x0 + width {
            for s in 0..spp {
                let mut sampler = Sampler::new(sampler, seed, x, y, s);
                let pos = Vec2::new(x as f32 + 0.5, y as f32 + 0.5) + filter.sample_offset(&mut sampler);
                recorder(&mut sampler, scene.camera.generate_ray(pos), &mut counters);
            }
        }
    };
    (0..height).into_par_iter().for_each(|r| match what {
        Learn::Bounces => {
            let mut path = PathRecord { trees: recorders, vertices: Vec::new() };
            row(y0 + r, &mut |sampler, ray, counters| {
                path.vertices.clear();
                tracer.li_recorded(scene, ray, sampler, counters, &mut path);
                path.flush();
            });
        }
        Learn::Dome => {
            let mut seen = DomeRecord { trees: recorders };
            row(y0 + r, &mut |sampler, ray, counters| {
                tracer.li_recorded(scene, ray, sampler, counters, &mut seen);
            });
        }
    });
}

/// Sees a path's guided vertices, the radiance it gathers and the dome it sees, for
/// training; each method ignores what it is shown unless a recorder says otherwise.
pub trait PathRecorder {
    /// A guided vertex at `p` on a surface of orientation class `class` sampled the
    /// direction `d` with pdf `pdf`; the path's throughput after it (the BSDF weight and any
    /// Russian roulette included) is `beta`.
    #[inline(always)]
    fn vertex(&mut self, _p: Vec3, _class: usize, _d: Vec3, _pdf: f32, _beta: Rgb) {}
    /// The path's estimate grew by `contribution` (throughput included).
    #[inline(always)]
    fn contribution(&mut self, _contribution: Rgb) {}
    /// At `p` on a surface of orientation class `class`, the dome was seen unoccluded along
    /// `d` with radiance `radiance`, by a direction sampled with pdf `pdf`.
    #[inline(always)]
    fn dome_seen(&mut self, _p: Vec3, _class: usize, _d: Vec3, _radiance: Rgb, _pdf: f32) {}
}

/// Records nothing (rendering).
impl PathRecorder for () {}

/// Records the dome seen from every vertex of the training paths.
struct DomeRecord<'t> {
    trees: &'t [SpatialTree<LeafRecorder>; ORIENTATIONS],
}

impl PathRecorder for DomeRecord<'_> {
    /// Records the seen radiance's luminance over its pdf: next-event and BSDF samples both
    /// estimate the integral of the unoccluded dome radiance over each quadtree cell.
    fn dome_seen(&mut self, p: Vec3, class: usize, d: Vec3, radiance: Rgb, pdf: f32) {
        let energy = luminance(radiance) / pdf;
        if energy.is_finite() && energy > 0.0 {
            self.trees[class].record(p, d, energy);
        }
    }
}

struct RecordedVertex {
    p: Vec3,
    class: usize,
    d: Vec3,
    pdf: f32,
    beta: Rgb,
    radiance: Rgb,
}

/// The vertices of one training path.
struct PathRecord<'t> {
    trees: &'t [SpatialTree<LeafRecorder>; ORIENTATIONS],
    vertices: Vec<RecordedVertex>,
}

impl PathRecord<'_> {
    /// Records every vertex's incident radiance over its pdf (Müller et al., sec. 5.2).
    fn flush(&mut self) {
        for v in self.vertices.drain(..) {
            let energy = luminance(v.radiance) / v.pdf;
            self.trees[v.class].record(v.p, v.d, if energy.is_finite() { energy } else { 0.0 });
        }
    }
}

impl PathRecorder for PathRecord<'_> {
    fn vertex(&mut self, p: Vec3, class: usize, d: Vec3, pdf: f32, beta: Rgb) {
        if pdf > 0.0 && beta.is_finite() {
            self.vertices.push(RecordedVertex { p, class, d, pdf, beta, radiance: Rgb::ZERO });
        }
    }

    fn contribution(&mut self, contribution: Rgb) {
        for v in &mut self.vertices {
            // Radiance arriving at the vertex: the contribution without the throughput
            // up to and including the vertex.
            let per = |c: f32, b: f32| if b > 0.0 { c / b } else { 0.0 };
            v.radiance += Rgb::new(per(contribution.x, v.beta.x), per(contribution.y, v.beta.y), per(contribution.z, v.beta.z));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn training_rounds_stay_within_a_quarter_of_the_render() {
        for spp in [1, 4, 16, 32, 64, 256, 1 << 20] {
            let rounds = GuidingOptions::rounds_for(spp);
            assert!((1..=6).contains(&rounds));
            assert!(rounds == 1 || (1u32 << rounds) - 1 <= spp / 4, "{spp} spp: {rounds} rounds");
        }
        assert_eq!(GuidingOptions::rounds_for(64), 4);
        assert_eq!(Guiding::from_name("on"), Some(Guiding::On));
    }

    #[test]
    fn orientation_classes_are_the_dominant_axis_and_its_sign() {
        let classes = [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z].map(orientation);
        assert_eq!(classes, [0, 1, 2, 3, 4, 5]);
        assert_eq!(orientation(Vec3::new(0.3, -0.9, 0.3).normalize()), 3);
        assert!((0..1000).all(|i| orientation(Vec3::new((i as f32).sin(), (i as f32 * 1.7).cos(), (i as f32 * 0.3).sin())) < ORIENTATIONS));
    }
}
