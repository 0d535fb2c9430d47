//! The spatial half of the guide: a binary tree over the scene's bounding box, each node
//! halving its box across the next axis in turn (x, y, z), each leaf holding a directional
//! quadtree (Müller, Gross, Novák 2017, sec. 3.1: the "S" of their SD-tree). A leaf is split
//! when the last round recorded more than `c √(spp)` paths' vertices in it (their eq. 6 with
//! c = 12 000 at full resolution), as many levels deep as halving its count takes to bring
//! it under that, its quadtree copied into every part.

use std::sync::atomic::{AtomicU64, Ordering};

use glam::Vec3;

use super::quadtree::{DirectionalQuadtree, QuadtreeRecorder};

/// Deepest level of the spatial tree (Müller et al. stop at 24 binary levels too).
const MAX_DEPTH: u32 = 24;

/// A node: an inner node's two halves, or a leaf's index.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Node {
    Inner { axis: u8, children: [u32; 2] },
    Leaf(u32),
}

/// The tree over space, its leaves of type `L`.
#[derive(Clone, Debug, PartialEq)]
pub struct SpatialTree<L> {
    min: Vec3,
    size: Vec3,
    nodes: Vec<Node>,
    /// Leaves with their depth.
    leaves: Vec<(L, u32)>,
}

impl<L> SpatialTree<L> {
    /// One leaf over the box from `min` of extent `size`.
    pub fn new(min: Vec3, size: Vec3, leaf: L) -> Self {
        Self { min, size, nodes: vec![Node::Leaf(0)], leaves: vec![(leaf, 0)] }
    }

    /// The leaf holding `p` (points outside the box go to the nearest leaf).
    #[inline]
    pub fn leaf(&self, p: Vec3) -> &L {
        &self.leaves[self.leaf_index(p)].0
    }

    #[inline]
    fn leaf_index(&self, p: Vec3) -> usize {
        let mut local = ((p - self.min) / self.size).clamp(Vec3::ZERO, Vec3::ONE);
        let mut node = self.nodes[0];
        loop {
            match node {
                Node::Leaf(i) => return i as usize,
                Node::Inner { axis, children } => {
                    let a = axis as usize;
                    let upper = local[a] >= 0.5;
                    local[a] = if upper { local[a] * 2.0 - 1.0 } else { local[a] * 2.0 };
                    node = self.nodes[children[upper as usize] as usize];
                }
            }
        }
    }

    /// The leaves, in index order.
    pub fn leaves(&self) -> impl Iterator<Item = &L> {
        self.leaves.iter().map(|(l, _)| l)
    }

    /// The same tree with every leaf mapped by `f` to its new value and how many times to
    /// halve it (0: kept; `k`: split `k` levels deep into `2^k` leaves, each holding the
    /// value; never below [`MAX_DEPTH`]).
    pub fn map_split<M: Clone>(&self, mut f: impl FnMut(&L) -> (M, u32)) -> SpatialTree<M> {
        let mut out = SpatialTree { min: self.min, size: self.size, nodes: self.nodes.clone(), leaves: Vec::with_capacity(self.leaves.len()) };
        for node_id in 0..self.nodes.len() {
            let Node::Leaf(i) = self.nodes[node_id] else { continue };
            let (old, depth) = &self.leaves[i as usize];
            let (value, levels) = f(old);
            out.split(node_id, value, *depth, levels.min(MAX_DEPTH.saturating_sub(*depth)));
        }
        out
    }

    /// Makes `node` (at `depth`) a leaf of `value`, or an inner node `levels` deep.
    fn split(&mut self, node: usize, value: L, depth: u32, levels: u32)
    where
        L: Clone,
    {
        if levels == 0 {
            self.nodes[node] = Node::Leaf(self.leaves.len() as u32);
            self.leaves.push((value, depth));
            return;
        }
        let first = self.nodes.len() as u32;
        self.nodes.extend([Node::Leaf(u32::MAX); 2]);
        self.nodes[node] = Node::Inner { axis: (depth % 3) as u8, children: [first, first + 1] };
        self.split(first as usize, value.clone(), depth + 1, levels - 1);
        self.split(first as usize + 1, value, depth + 1, levels - 1);
    }

    /// Spatial nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }
}

/// A leaf being recorded into: its quadtree and the number of vertices recorded.
#[derive(Debug)]
pub struct LeafRecorder {
    /// The directional energy.
    pub quadtree: QuadtreeRecorder,
    /// Vertices recorded in the leaf.
    pub count: AtomicU64,
}

impl Clone for LeafRecorder {
    /// The same topology with nothing recorded.
    fn clone(&self) -> Self {
        Self { quadtree: self.quadtree.clone(), count: AtomicU64::new(0) }
    }
}

impl LeafRecorder {
    /// A leaf recording into `quadtree`.
    pub fn new(quadtree: QuadtreeRecorder) -> Self {
        Self { quadtree, count: AtomicU64::new(0) }
    }
}

impl SpatialTree<LeafRecorder> {
    /// Records a vertex at `p` whose incident radiance along `d` was estimated at `energy`
    /// (radiance over the sampling pdf).
    pub fn record(&self, p: Vec3, d: Vec3, energy: f32) {
        let leaf = self.leaf(p);
        leaf.count.fetch_add(1, Ordering::Relaxed);
        leaf.quadtree.record(d, energy);
    }

    /// What was recorded: per leaf its distribution and vertex count.
    pub fn finish(&self) -> SpatialTree<(DirectionalQuadtree, u64)> {
        self.map_split(|l| ((l.quadtree.finish(), l.count.load(Ordering::Relaxed)), 0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitting_halves_the_box_across_each_axis_in_turn() {
        let tree = SpatialTree::new(Vec3::ZERO, Vec3::splat(2.0), 0u32);
        let tree = tree.map_split(|_| (0u32, 1));
        // Leaves 0 and 1 split x at 1.
        let tree = tree.map_split(|&l| (l, 1));
        let mut n = 0;
        let tree = tree.map_split(|_| {
            n += 1;
            (n, 0)
        });
        assert_eq!(tree.node_count(), 7);
        // x < 1, y < 1 and x < 1, y >= 1 and x >= 1, y < 1 are different leaves.
        let a = *tree.leaf(Vec3::new(0.5, 0.5, 0.5));
        let b = *tree.leaf(Vec3::new(0.5, 1.5, 0.5));
        let c = *tree.leaf(Vec3::new(1.5, 0.5, 0.5));
        let d = *tree.leaf(Vec3::new(1.5, 1.5, 1.9));
        assert_eq!([a, b, c, d].iter().collect::<std::collections::HashSet<_>>().len(), 4);
        // z is not split yet.
        assert_eq!(a, *tree.leaf(Vec3::new(0.5, 0.5, 1.9)));
        // Outside the box: the nearest leaf.
        assert_eq!(d, *tree.leaf(Vec3::new(9.0, 9.0, 9.0)));
        // Two levels at once are the same as one and one.
        let twice = SpatialTree::new(Vec3::ZERO, Vec3::splat(2.0), 0u32).map_split(|_| (0u32, 2));
        assert_eq!(twice.node_count(), 7);
        assert_eq!(twice.leaves().count(), 4);
    }
}
