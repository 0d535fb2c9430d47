//! The mixture weights of [`DomeStrategy::Auto`], chosen per
//! scene by a short pilot pass.
//!
//! At a vertex with next-event integrand `f` (BSDF × cosine × dome radiance × visibility),
//! a light mixture of density `q_α = P(dome) Σ_t α_t p_t` and BSDF density `p_b`, the MIS
//! estimator with the power heuristic (NEE term `f q / (q² + p_b²)` drawn from `q`, BSDF term
//! `f p_b / (q² + p_b²)` drawn from `p_b`) has second moment
//! `M(α) = ∫ f² (q³ + p_b³) / (q² + p_b²)² dω`. The pilot draws one direction from every
//! candidate technique and one from the BSDF at each such vertex, and estimates `M(α)` for
//! every `α` on a grid with the multi-sample balance estimator `Σ_k g(ω_k) / Σ_j p_j(ω_k)`
//! (Veach 1997, eq. 9.12: unbiased for `∫ g` over the union of the techniques' supports),
//! so that one pilot scores every candidate. The `α` with the least second moment summed
//! over the pilot's vertices (weighted by path throughput, and per pixel as relMSE weighs
//! it, [`WEIGHT_BLOCK`]) times its cost per sample (each technique's [`TechniqueCost`])
//! wins: a proxy for the image's time to unit variance. The grid spans the candidates of
//! the strategy, whatever the technique list holds.
//! Deterministic: a fixed seed, fixed costs, results gathered in path order.

use std::time::{Duration, Instant};

use glam::Vec2;
use portal_sampling::hash_u64s;
use rayon::prelude::*;

use super::dome_sampling::{DomeSampling, DomeStrategy, TechniqueCost, TechniqueKind, TechniqueWeights, AUTO_CANDIDATES, TECHNIQUE_COUNT};
use super::path::{same_side_consistent, NeeVertex, PathCounters, PathIntegrator, VertexObserver};
use crate::cpu_time::{cpu_time_since, process_cpu_time};
use crate::film::{spread_over_pixels, PixelFilter};
use crate::geometry::ray::offset_ray_origin;
use crate::geometry::Ray;
use crate::sampler::{Sampler, SamplerKind};
use crate::scene::Scene;
use crate::spectrum::luminance;

/// Camera paths of the pilot pass (about 1/7 sample per pixel at 320 x 180); at most one
/// per pixel, so that a small image does not pay for a pilot larger than itself.
pub const PILOT_PATHS: u32 = 8192;

/// Steps of the weight grid per unit: every weight is a multiple of `1 / GRID_STEPS`.
pub const GRID_STEPS: u32 = 20;

/// Relative cost per sample of a mixture with `weights` over `portals` portals: 1 for the
/// dome's own sampling, plus each member's [`TechniqueCost`].
fn relative_cost(weights: &TechniqueWeights, portals: usize) -> f64 {
    let cost = |kind: TechniqueKind, w: f32| {
        let TechniqueCost { per_portal, per_vertex, per_sample } = kind.cost();
        per_portal * portals as f64 + per_vertex + f64::from(w) * per_sample
    };
    1.0 + weights.members().map(|(kind, w)| cost(kind, w)).sum::<f64>()
}

/// Edge in pixels of the image blocks over which the pilot averages its paths' luminance
/// to weight them as relMSE does.
pub const WEIGHT_BLOCK: usize = 16;

/// Seed of the pilot's random streams (the same for every render: the weights depend on
/// the scene only).
const PILOT_SEED: u64 = 0x7069_6c6f_7420_7061;

/// What the pilot pass chose and measured.
#[derive(Clone, Debug, PartialEq)]
pub struct MixtureTuning {
    /// The chosen technique probabilities.
    pub weights: TechniqueWeights,
    /// The techniques the pilot chose among, in mixture order.
    pub candidates: Vec<TechniqueKind>,
    /// Camera paths traced.
    pub paths: u32,
    /// Vertices at which the techniques were scored.
    pub vertices: u64,
    /// Pilot directions that carried light (unoccluded, non-zero integrand).
    pub contributing: u64,
    /// Wall-clock time of the pilot pass.
    pub time: Duration,
    /// CPU time of the process during the pilot pass (user + system; `None` where unknown).
    pub cpu_time: Option<Duration>,
    /// Predicted time to unit variance (second moment times the cost model) of some
    /// fixed mixtures relative to the chosen one (> 1 is worse): the single techniques and
    /// the 50/50 mixture of portal and dome sampling.
    pub predictions: Vec<(&'static str, f64)>,
}

impl std::fmt::Display for MixtureTuning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let weights: Vec<String> = self.candidates.iter().map(|&k| format!("{} {:.2}", k.name(), self.weights.get(k))).collect();
        write!(
            f,
            "auto mixture: {} (pilot: {} paths, {} vertices, {:.2} s",
            weights.join(", "),
            self.paths,
            self.vertices,
            self.time.as_secs_f64()
        )?;
        if let Some(cpu) = self.cpu_time {
            write!(f, ", {:.2} CPU s", cpu.as_secs_f64())?;
        }
        if !self.predictions.is_empty() {
            write!(f, "; predicted time to unit variance relative to it:")?;
            for (name, ratio) in &self.predictions {
                write!(f, " {name} {ratio:.2}x")?;
            }
        }
        write!(f, ")")
    }
}

/// One pilot direction that carried light.
struct PilotRecord {
    /// `f² / Σ_j p_j`: the integrand squared over the pilot's balance density.
    weight: f64,
    /// Each technique's own pdf of the direction, by [`TechniqueKind`] (0 where it is
    /// unavailable or not a candidate).
    pdfs: [f32; TECHNIQUE_COUNT],
    /// Which techniques can sample at the vertex.
    available: [bool; TECHNIQUE_COUNT],
    /// The BSDF's pdf of the direction.
    bsdf_pdf: f32,
}

impl PilotRecord {
    /// The record's share of `M(α)`, next-event estimation picking the dome with
    /// probability `selection`.
    fn second_moment(&self, weights: &[f32; TECHNIQUE_COUNT], selection: f64) -> f64 {
        let (mut total, mut mixed) = (0.0f64, 0.0f64);
        for ((&w, &pdf), _) in weights.iter().zip(&self.pdfs).zip(&self.available).filter(|(_, &available)| available) {
            total += f64::from(w);
            mixed += f64::from(w) * f64::from(pdf);
        }
        // As at the render's shading points: with no candidate available, the dome's own
        // sampling takes over.
        let q = selection * if total > 0.0 { mixed / total } else { f64::from(self.pdfs[TechniqueKind::Dome.index()]) };
        let b = f64::from(self.bsdf_pdf);
        let denominator = (q * q + b * b).powi(2);
        if denominator > 0.0 {
            self.weight * (q.powi(3) + b.powi(3)) / denominator
        } else {
            f64::INFINITY
        }
    }
}

/// The pilot's [`VertexObserver`]: scores the candidate techniques at every vertex.
struct Pilot<'a> {
    sampling: &'a DomeSampling,
    sampler: Sampler,
    records: Vec<PilotRecord>,
    vertices: u64,
}

impl VertexObserver for Pilot<'_> {
    fn observe(&mut self, scene: &Scene, v: &NeeVertex<'_, '_>) {
        let (Some(dome), Some(point)) = (&scene.lights.dome, v.mixture) else { return };
        self.vertices += 1;
        let p = v.si.p;
        // Per technique: its slot in the mixture, where it can sample at the vertex.
        let mut slot = [None; TECHNIQUE_COUNT];
        for (i, kind) in self.sampling.member_kinds().enumerate() {
            if point.probability(i) > 0.0 {
                slot[kind.index()] = Some(i);
            }
        }
        let candidate = slot.map(|s| s.is_some());
        // One direction per candidate of auto and one from the BSDF; the random numbers are
        // drawn for every candidate whether or not it applies, so the streams do not depend on
        // the dome.
        let mut directions = [None; AUTO_CANDIDATES.len() + 1];
        for (k, kind) in AUTO_CANDIDATES.into_iter().enumerate() {
            let (u_select, u) = (self.sampler.next_1d(), self.sampler.next_2d());
            if let Some(i) = slot[kind.index()] {
                directions[k] = self.sampling.sample_member(dome, point, i, u_select, u).map(|(d, _)| d);
            }
        }
        let (u_lobe, u) = (self.sampler.next_1d(), self.sampler.next_2d());
        if let Some(bs) = v.material.sample_at(&v.sp, v.wo, u_lobe, u).filter(|bs| !bs.delta) {
            directions[AUTO_CANDIDATES.len()] = Some(v.frame.to_world(bs.wi));
        }
        for d in directions.into_iter().flatten() {
            let mask_seed = self.sampler.next_u64();
            let wi = v.frame.to_local(d);
            if !same_side_consistent(v.si, v.wo_world, d, v.wo, wi) {
                continue;
            }
            let toward = dome.towards(d);
            let y = luminance(v.beta * v.material.eval_at(&v.sp, v.wo, wi) * dome.radiance_towards(&toward));
            if !(y > 0.0 && y.is_finite()) || scene.occluded(&Ray::new(offset_ray_origin(p, v.si.ng, d), d), f32::INFINITY, mask_seed) {
                continue;
            }
            let pdfs = slot.map(|s| s.map_or(0.0, |i| self.sampling.member_pdf(dome, point, i, &toward)));
            let bsdf_pdf = v.material.pdf_at(&v.sp, v.wo, wi);
            let balance = pdfs.iter().map(|&q| f64::from(q)).sum::<f64>() + f64::from(bsdf_pdf);
            if balance > 0.0 {
                self.records.push(PilotRecord {
                    weight: f64::from(y) * f64::from(y) / balance,
                    pdfs,
                    available: candidate,
                    bsdf_pdf,
                });
            }
        }
    }
}

/// Runs the pilot pass of `integrator`, whose dome sampling is a
/// [`DomeStrategy::Auto`] strategy with its pilot weights, on the current rayon pool, and
/// chooses the weights. Thread count does not change the result.
pub fn tune(scene: &Scene, integrator: &PathIntegrator) -> MixtureTuning {
    let start = Instant::now();
    let cpu_start = process_cpu_time();
    let sampling = &integrator.dome_sampling;
    let (x0, y0, width, height) = scene.settings.film.region();
    let pixels = u64::from(width) * u64::from(height);
    let pilot_paths = u32::try_from(pixels).unwrap_or(u32::MAX).clamp(1, PILOT_PATHS);
    let filter = PixelFilter::new(scene.settings.film.filter);
    const CHUNK: u32 = 64;
    // Per path: its block of the image, its luminance estimate, and its records.
    type PathResult = (usize, f64, Vec<PilotRecord>);
    let blocks_x = (width as usize).div_ceil(WEIGHT_BLOCK);
    let blocks_y = (height as usize).div_ceil(WEIGHT_BLOCK);
    let chunks: Vec<(Vec<PathResult>, u64)> = (0..pilot_paths.div_ceil(CHUNK))
        .into_par_iter()
        .map(|chunk| {
            let mut paths = Vec::new();
            let mut vertices = 0;
            let mut counters = PathCounters::default();
            for path in chunk * CHUNK..((chunk + 1) * CHUNK).min(pilot_paths) {
                let (col, row) = spread_over_pixels(path, pilot_paths, width, height);
                let (x, y) = (x0 + col, y0 + row);
                // The pilot stays on the independent sampler whatever the render uses, so
                // its choice of mixture does not depend on the sampler.
                let mut sampler = Sampler::new(SamplerKind::Independent, PILOT_SEED, x, y, path);
                let mut pilot = Pilot { sampling, sampler: Sampler::new(SamplerKind::Independent, hash_u64s(&[PILOT_SEED, 1]), x, y, path), records: Vec::new(), vertices };
                let pos = Vec2::new(x as f32 + 0.5, y as f32 + 0.5) + filter.sample_offset(&mut sampler);
                let l = luminance(integrator.li_observed(scene, scene.camera.generate_ray(pos), &mut sampler, &mut counters, &mut pilot));
                let block = (row as usize / WEIGHT_BLOCK) * blocks_x + col as usize / WEIGHT_BLOCK;
                paths.push((block, if l.is_finite() { f64::from(l.max(0.0)) } else { 0.0 }, pilot.records));
                vertices = pilot.vertices;
            }
            (paths, vertices)
        })
        .collect();
    let vertices = chunks.iter().map(|(_, v)| v).sum();
    let paths: Vec<PathResult> = chunks.into_iter().flat_map(|(p, _)| p).collect();
    // Weighted as relMSE weighs a pixel, by 1 / (b² + 0.01), with b the pilot's mean
    // luminance over the pixel's block: the mean per-pixel *relative* error is the measure.
    let mut block_sums = vec![(0.0f64, 0u32); blocks_x * blocks_y];
    for (block, l, _) in &paths {
        block_sums[*block].0 += l;
        block_sums[*block].1 += 1;
    }
    let records: Vec<PilotRecord> = paths
        .into_iter()
        .flat_map(|(block, _, records)| {
            let (sum, n) = block_sums[block];
            let b = sum / f64::from(n.max(1));
            let weight = 1.0 / (b * b + 1e-2);
            records.into_iter().map(move |r| PilotRecord { weight: r.weight * weight, ..r })
        })
        .collect();
    // Time to unit variance, up to a constant: second moment times cost per sample.
    let portals = sampling.portals().len();
    let selection = f64::from(scene.lights.selection_probability());
    let score = |w: &TechniqueWeights| records.iter().map(|r| r.second_moment(&w.0, selection)).sum::<f64>() * relative_cost(w, portals);
    let candidates: Vec<TechniqueKind> = sampling.weights().members().map(|(k, _)| k).collect();
    let scored: Vec<(TechniqueWeights, f64)> = grid(&candidates).into_iter().map(|w| (w, score(&w))).collect();
    let least = scored.iter().map(|(_, m)| *m).fold(f64::INFINITY, f64::min);
    // Within 2% of the least (the pilot's own noise), the cheapest mixture wins: it saves
    // the portal-masked tables, and time the cost model does not see.
    let mut best = (sampling.weights(), f64::INFINITY);
    let mut best_cost = f64::INFINITY;
    for &(weights, m) in &scored {
        let cost = relative_cost(&weights, portals);
        if m <= least * 1.02 && (cost < best_cost || (cost == best_cost && m < best.1)) {
            best = (weights, m);
            best_cost = cost;
        }
    }
    // The techniques alone (in the CLI's order), the learned dome's preset, and the 50/50
    // mixture of portal and dome.
    let dome = scene.lights.dome.as_ref();
    let mut fixed: Vec<(&'static str, TechniqueWeights)> = DomeStrategy::ALL
        .into_iter()
        .filter_map(|s| match (s, dome) {
            (DomeStrategy::Technique(kind), _) => Some((kind.name(), TechniqueWeights::only(kind))),
            (DomeStrategy::Learned, Some(dome)) => Some((s.name(), s.preset(dome, 0.0, true).normalized())),
            _ => None,
        })
        .collect();
    fixed.push(("mix 50/50", TechniqueWeights::from_pairs(&[(TechniqueKind::PortalSolidAngle, 0.5), (TechniqueKind::Dome, 0.5)])));
    let mut predictions = Vec::new();
    for (name, w) in fixed {
        let admissible = w.members().all(|(k, _)| candidates.contains(&k));
        if admissible && best.1 > 0.0 && best.1.is_finite() {
            predictions.push((name, score(&w) / best.1));
        }
    }
    MixtureTuning {
        weights: if best.1.is_finite() { best.0 } else { sampling.weights() },
        candidates,
        paths: pilot_paths,
        vertices,
        contributing: records.len() as u64,
        time: start.elapsed(),
        cpu_time: cpu_time_since(cpu_start),
        predictions,
    }
}

/// Every weight vector on the grid of step `1 / GRID_STEPS` over the simplex of the
/// `candidates` (in mixture order), in lexicographic order of their steps; the last
/// candidate takes what the others leave.
fn grid(candidates: &[TechniqueKind]) -> Vec<TechniqueWeights> {
    let mut out = Vec::new();
    let mut steps = vec![0u32; candidates.len()];
    simplex(&mut steps, 0, GRID_STEPS, &mut |steps| {
        let pairs: Vec<(TechniqueKind, f32)> = candidates.iter().zip(steps).map(|(&k, &x)| (k, x as f32 / GRID_STEPS as f32)).collect();
        out.push(TechniqueWeights::from_pairs(&pairs));
    });
    out
}

/// Calls `visit` with every `steps` whose entries from `from` on sum to `left`, in
/// lexicographic order, the last entry taking the rest.
fn simplex(steps: &mut [u32], from: usize, left: u32, visit: &mut impl FnMut(&[u32])) {
    match steps.len() - from {
        0 => {}
        1 => {
            steps[from] = left;
            visit(steps);
        }
        _ => {
            for x in 0..=left {
                steps[from] = x;
                simplex(steps, from + 1, left - x, visit);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use TechniqueKind::{Dome, PortalMasked, PortalSolidAngle};

    fn weights(pairs: &[(TechniqueKind, f32)]) -> TechniqueWeights {
        TechniqueWeights::from_pairs(pairs)
    }

    #[test]
    fn the_grid_covers_the_simplex_of_the_candidates() {
        assert_eq!(grid(&[PortalSolidAngle, Dome]).len(), GRID_STEPS as usize + 1);
        let three = grid(&[PortalSolidAngle, PortalMasked, Dome]);
        assert_eq!(three.len(), ((GRID_STEPS + 1) * (GRID_STEPS + 2) / 2) as usize);
        for w in &three {
            assert!((w.0.iter().sum::<f32>() - 1.0).abs() < 1e-6);
            assert_eq!(w.get(TechniqueKind::PortalArea), 0.0, "only candidates get weight");
        }
        // Lexicographic: the first candidate's weight never decreases along the grid.
        assert!(three.windows(2).all(|p| p[0].get(PortalSolidAngle) <= p[1].get(PortalSolidAngle)));
        assert_eq!(three[0], weights(&[(Dome, 1.0)]));
        assert_eq!(*three.last().unwrap(), weights(&[(PortalSolidAngle, 1.0)]));
    }

    #[test]
    fn a_technique_costs_per_portal_once_it_is_in_the_mixture() {
        assert_eq!(relative_cost(&weights(&[(Dome, 1.0)]), 5), 1.0);
        let a_little_masked = relative_cost(&weights(&[(PortalMasked, 0.1), (Dome, 0.9)]), 5);
        let c = PortalMasked.cost();
        // (0.1 as f32 is 0.1 to 1.5e-9.)
        assert!((a_little_masked - (1.0 + 5.0 * c.per_portal + 0.1 * c.per_sample)).abs() < 1e-8);
        assert!(relative_cost(&weights(&[(PortalMasked, 0.1), (Dome, 0.9)]), 1) < a_little_masked);
    }

    #[test]
    fn a_record_scores_the_power_heuristic_second_moment() {
        let mut pdfs = [0.0; TECHNIQUE_COUNT];
        let mut available = [false; TECHNIQUE_COUNT];
        (pdfs[PortalSolidAngle.index()], pdfs[Dome.index()]) = (1.0, 3.0);
        (available[PortalSolidAngle.index()], available[Dome.index()]) = (true, true);
        let r = PilotRecord { weight: 2.0, pdfs, available, bsdf_pdf: 0.5 };
        let half = weights(&[(PortalSolidAngle, 0.5), (Dome, 0.5)]);
        // α = (1/2, 0, 1/2): q = 2.
        let (q, b) = (2.0f64, 0.5f64);
        let expected = 2.0 * (q.powi(3) + b.powi(3)) / (q * q + b * b).powi(2);
        assert!((r.second_moment(&half.0, 1.0) - expected).abs() < 1e-12);
        // Without BSDF sampling it is f²/q.
        let r = PilotRecord { bsdf_pdf: 0.0, ..r };
        assert!((r.second_moment(&half.0, 1.0) - 1.0).abs() < 1e-12);
        // The masked technique is unavailable: its weight goes to the others.
        let with_masked = weights(&[(PortalSolidAngle, 0.25), (PortalMasked, 0.5), (Dome, 0.25)]);
        assert_eq!(r.second_moment(&with_masked.0, 1.0), r.second_moment(&half.0, 1.0));
    }
}
