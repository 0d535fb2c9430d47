//! The directional half of the guide: a quadtree over the cylindrical equal-area map of the
//! sphere (`x = (cos θ + 1) / 2`, `y = φ / 2π`, Jacobian 4π), each node splitting its square
//! in four, each quadrant holding the energy of the incident radiance recorded in it
//! (Müller, Gross, Novák 2017, "Practical Path Guiding", sec. 3.2 and 5.3). Sampling descends
//! by the quadrants' energies and is uniform inside a leaf, so the density is piecewise
//! constant over the leaves and exactly what [`DirectionalQuadtree::pdf`] evaluates.
//!
//! Recording happens on a [`QuadtreeRecorder`] of the same topology, with fixed-point
//! atomic sums so that the trained tree does not depend on the order in which threads
//! record (integer addition is associative).

// `!(x > 0.0)` is meant: it is also true for NaN, which must not be sampled.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::f32::consts::{PI, TAU};
use std::sync::atomic::{AtomicU64, Ordering};

use glam::{Vec2, Vec3};

/// Deepest level a quadtree is refined to (Müller et al.: 20).
pub const MAX_DEPTH: u32 = 20;

/// A quadrant is subdivided when it holds more than this share of its tree's energy
/// (Müller et al.'s ρ = 0.01).
pub const SUBDIVISION_SHARE: f32 = 0.01;

/// Fixed-point scale of the recorded energies: 2^20 units per unit of energy.
const FIXED_POINT: f64 = (1u64 << 20) as f64;

/// The most energy one record may carry (records beyond are clamped: the guide only needs
/// proportions, and the clamp keeps the 64-bit sums from overflowing).
const MAX_RECORD: f32 = 1.0e6;

/// The cylindrical equal-area map of a unit direction to the unit square.
#[inline]
pub fn direction_to_square(d: Vec3) -> Vec2 {
    let x = ((d.z.clamp(-1.0, 1.0) + 1.0) * 0.5).min(1.0 - f32::EPSILON);
    let mut phi = d.y.atan2(d.x);
    if phi < 0.0 {
        phi += TAU;
    }
    Vec2::new(x, (phi / TAU).clamp(0.0, 1.0 - f32::EPSILON))
}

/// The inverse of [`direction_to_square`].
#[inline]
pub fn square_to_direction(p: Vec2) -> Vec3 {
    let cos_theta = 2.0 * p.x - 1.0;
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    let (sin_phi, cos_phi) = (TAU * p.y).sin_cos();
    Vec3::new(sin_theta * cos_phi, sin_theta * sin_phi, cos_theta)
}

/// Quadrant of the point `p` of a node's unit square, and `p` in that quadrant's square.
#[inline]
fn quadrant(p: Vec2) -> (usize, Vec2) {
    let (ix, iy) = (p.x >= 0.5, p.y >= 0.5);
    let q = ix as usize | (iy as usize) << 1;
    let local = Vec2::new(if ix { p.x * 2.0 - 1.0 } else { p.x * 2.0 }, if iy { p.y * 2.0 - 1.0 } else { p.y * 2.0 });
    (q, local.min(Vec2::splat(1.0 - f32::EPSILON)))
}

/// One node: four quadrants (x bit 0, y bit 1), each a leaf (`child == 0`) or an inner node.
#[derive(Clone, Debug, PartialEq)]
struct Node {
    energy: [f32; 4],
    child: [u32; 4],
}

/// A distribution over directions, piecewise constant over the quadtree's leaves.
#[derive(Clone, Debug, PartialEq)]
pub struct DirectionalQuadtree {
    nodes: Vec<Node>,
}

impl DirectionalQuadtree {
    /// Total recorded energy (zero: the tree has no density).
    pub fn energy(&self) -> f32 {
        self.nodes[0].energy.iter().sum()
    }

    /// Nodes of the tree.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// A direction for `u` in [0, 1)², and its solid-angle pdf; `None` without energy.
    pub fn sample(&self, mut u: Vec2) -> Option<(Vec3, f32)> {
        let mut node = &self.nodes[0];
        let (mut origin, mut size, mut density) = (Vec2::ZERO, 1.0f32, 1.0f32);
        loop {
            let e = node.energy;
            let total = e[0] + e[1] + e[2] + e[3];
            if !(total > 0.0) {
                return None;
            }
            // x first by the marginal of the two columns, then y within the chosen column.
            let left = e[0] + e[2];
            let ix = u.x >= left / total;
            u.x = if ix { (u.x - left / total) / ((total - left) / total) } else { u.x / (left / total) };
            let (lo, hi) = if ix { (e[1], e[3]) } else { (e[0], e[2]) };
            let iy = u.y >= lo / (lo + hi);
            u.y = if iy { (u.y - lo / (lo + hi)) / (hi / (lo + hi)) } else { u.y / (lo / (lo + hi)) };
            u = u.clamp(Vec2::ZERO, Vec2::splat(1.0 - f32::EPSILON));
            let q = ix as usize | (iy as usize) << 1;
            if !(e[q] > 0.0) {
                return None;
            }
            density *= 4.0 * e[q] / total;
            size *= 0.5;
            origin += Vec2::new(ix as u32 as f32, iy as u32 as f32) * size;
            match node.child[q] {
                0 => break,
                c => node = &self.nodes[c as usize],
            }
        }
        let p = (origin + u * size).clamp(Vec2::ZERO, Vec2::splat(1.0 - f32::EPSILON));
        (density > 0.0).then(|| (square_to_direction(p), density / (4.0 * PI)))
    }

    /// Solid-angle pdf of [`sample`](Self::sample) for the unit direction `d`.
    pub fn pdf(&self, d: Vec3) -> f32 {
        let mut p = direction_to_square(d);
        let mut node = &self.nodes[0];
        let mut density = 1.0f32;
        loop {
            let e = node.energy;
            let total = e[0] + e[1] + e[2] + e[3];
            if !(total > 0.0) {
                return 0.0;
            }
            let (q, local) = quadrant(p);
            density *= 4.0 * e[q] / total;
            match node.child[q] {
                0 => return density / (4.0 * PI),
                c => {
                    node = &self.nodes[c as usize];
                    p = local;
                }
            }
        }
    }

    /// The topology for the next round of recording (Müller et al., sec. 5.3): every
    /// quadrant holding more than [`SUBDIVISION_SHARE`] of the energy is subdivided (a leaf's
    /// energy counted as spread evenly over its future children), the others become leaves;
    /// at most [`MAX_DEPTH`] levels and `max_nodes` nodes (breadth first, so a cap cuts
    /// the finest levels). A tree without energy keeps its topology.
    pub fn refined(&self, max_nodes: usize) -> QuadtreeRecorder {
        let total = self.energy();
        if !(total > 0.0) {
            return QuadtreeRecorder::with_topology(self.nodes.iter().map(|n| n.child).collect());
        }
        let threshold = total * SUBDIVISION_SHARE;
        // Breadth first over (old node or none, energy of the new node's quadrants, depth).
        let mut children: Vec<[u32; 4]> = vec![[0; 4]];
        let mut queue = std::collections::VecDeque::new();
        queue.push_back((0usize, Some(0usize), [0.0f32; 4], 1u32));
        while let Some((new, old, spread, depth)) = queue.pop_front() {
            for q in 0..4 {
                let (energy, old_child) = match old {
                    Some(o) => {
                        let n = &self.nodes[o];
                        (n.energy[q], (n.child[q] != 0).then_some(n.child[q] as usize))
                    }
                    None => (spread[q], None),
                };
                if energy > threshold && depth < MAX_DEPTH && children.len() < max_nodes {
                    let id = children.len();
                    children.push([0; 4]);
                    children[new][q] = id as u32;
                    queue.push_back((id, old_child, [energy / 4.0; 4], depth + 1));
                }
            }
        }
        QuadtreeRecorder::with_topology(children)
    }
}

/// A quadtree topology collecting energy: [`record`](Self::record) from any thread,
/// [`finish`](Self::finish) into a [`DirectionalQuadtree`].
#[derive(Debug)]
pub struct QuadtreeRecorder {
    children: Vec<[u32; 4]>,
    /// Fixed-point energy of each leaf quadrant (inner quadrants are summed at the end).
    energy: Vec<[AtomicU64; 4]>,
}

impl Clone for QuadtreeRecorder {
    /// The same topology with nothing recorded.
    fn clone(&self) -> Self {
        Self::with_topology(self.children.clone())
    }
}

impl QuadtreeRecorder {
    /// A root with four leaf quadrants.
    pub fn root() -> Self {
        Self::with_topology(vec![[0; 4]])
    }

    fn with_topology(children: Vec<[u32; 4]>) -> Self {
        let energy = children.iter().map(|_| std::array::from_fn(|_| AtomicU64::new(0))).collect();
        Self { children, energy }
    }

    /// Nodes of the topology.
    pub fn node_count(&self) -> usize {
        self.children.len()
    }

    /// Adds `energy` (clamped to [0, 10^6]; NaN counts as zero) to the leaf holding `d`.
    pub fn record(&self, d: Vec3, energy: f32) {
        let value = if energy > 0.0 { energy.min(MAX_RECORD) } else { return };
        let mut p = direction_to_square(d);
        let mut node = 0usize;
        loop {
            let (q, local) = quadrant(p);
            match self.children[node][q] {
                0 => {
                    self.energy[node][q].fetch_add((f64::from(value) * FIXED_POINT) as u64, Ordering::Relaxed);
                    return;
                }
                c => {
                    node = c as usize;
                    p = local;
                }
            }
        }
    }

    /// The distribution of what was recorded: inner quadrants hold the sums of their
    /// children (children always follow their parent, so one backward sweep suffices).
    pub fn finish(&self) -> DirectionalQuadtree {
        let mut nodes: Vec<Node> = self
            .children
            .iter()
            .zip(&self.energy)
            .map(|(child, e)| Node { energy: std::array::from_fn(|q| (e[q].load(Ordering::Relaxed) as f64 / FIXED_POINT) as f32), child: *child })
            .collect();
        for i in (0..nodes.len()).rev() {
            for q in 0..4 {
                let c = nodes[i].child[q] as usize;
                if c != 0 {
                    nodes[i].energy[q] = nodes[c].energy.iter().sum();
                }
            }
        }
        DirectionalQuadtree { nodes }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use portal_sampling::chi2::{integrate_over_sphere, ChiSquareTest};
    use portal_sampling::rng::Pcg32;

    /// A tree trained on a sharp lobe plus a dim background, refined twice.
    fn trained_tree() -> DirectionalQuadtree {
        let mut rng = Pcg32::new(3, 5);
        let lobe = Vec3::new(0.3, -0.5, 0.8).normalize();
        let mut recorder = QuadtreeRecorder::root();
        for _ in 0..3 {
            for _ in 0..20_000 {
                let d = square_to_direction(Vec2::new(rng.next_f32(), rng.next_f32()));
                let e = 0.05 + (40.0 * (d.dot(lobe) - 1.0)).exp() * 50.0;
                recorder.record(d, e);
            }
            recorder = recorder.finish().refined(10_000);
        }
        for _ in 0..20_000 {
            let d = square_to_direction(Vec2::new(rng.next_f32(), rng.next_f32()));
            recorder.record(d, 0.05 + (40.0 * (d.dot(lobe) - 1.0)).exp() * 50.0);
        }
        recorder.finish()
    }

    #[test]
    fn the_square_map_round_trips() {
        for p in [Vec2::new(0.1, 0.2), Vec2::new(0.9, 0.7), Vec2::new(0.5, 0.999)] {
            let back = direction_to_square(square_to_direction(p));
            assert!((back - p).abs().max_element() < 1e-5, "{p} -> {back}");
        }
    }

    #[test]
    fn a_trained_tree_is_refined_where_the_energy_is() {
        let tree = trained_tree();
        assert!(tree.node_count() > 20, "{} nodes", tree.node_count());
        let lobe = Vec3::new(0.3, -0.5, 0.8).normalize();
        assert!(tree.pdf(lobe) > 20.0 * tree.pdf(-lobe), "{} vs {}", tree.pdf(lobe), tree.pdf(-lobe));
    }

    #[test]
    fn samples_follow_the_pdf() {
        let tree = trained_tree();
        let result = ChiSquareTest::sphere(32, 64).run(200_000, 7, |u, _| tree.sample(u).map(|(d, _)| d), |d| f64::from(tree.pdf(d)));
        assert!(result.passes(0.01), "{result}");
    }

    #[test]
    fn the_pdf_integrates_to_one_and_matches_sample() {
        let tree = trained_tree();
        let integral = integrate_over_sphere(|d| f64::from(tree.pdf(d)), 256);
        assert!((integral - 1.0).abs() < 2e-3, "integral {integral}");
        let mut rng = Pcg32::new(11, 1);
        for _ in 0..1000 {
            let (d, pdf) = tree.sample(Vec2::new(rng.next_f32(), rng.next_f32())).unwrap();
            let eval = tree.pdf(d);
            assert!((pdf - eval).abs() <= 1e-3 * pdf, "sample pdf {pdf}, pdf {eval} at {d}");
        }
    }

    #[test]
    fn recording_does_not_depend_on_the_order() {
        let mut rng = Pcg32::new(1, 2);
        let records: Vec<(Vec3, f32)> =
            (0..5000).map(|_| (square_to_direction(Vec2::new(rng.next_f32(), rng.next_f32())), rng.next_f32() * 10.0)).collect();
        let forward = QuadtreeRecorder::root();
        let backward = QuadtreeRecorder::root();
        records.iter().for_each(|&(d, e)| forward.record(d, e));
        records.iter().rev().for_each(|&(d, e)| backward.record(d, e));
        assert_eq!(forward.finish(), backward.finish());
    }

    #[test]
    fn a_tree_without_energy_samples_nothing() {
        let tree = QuadtreeRecorder::root().finish();
        assert_eq!(tree.sample(Vec2::splat(0.5)), None);
        assert_eq!(tree.pdf(Vec3::Z), 0.0);
    }
}
