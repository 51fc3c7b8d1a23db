//! The binned SAH (surface area heuristic) builder: a binary hierarchy over primitive boxes,
//! subtrees built in parallel with rayon for large inputs. [`super::bvh`] collapses it into the
//! wide nodes that traversal reads.

use super::aabb::Aabb;
use glam::Vec3;

/// Bins per axis of the SAH sweep.
const BINS: usize = 16;
/// Largest leaf the SAH may choose (larger leaves happen only when no split separates anything).
pub const MAX_LEAF: usize = 8;
/// Cost of a traversal step relative to one primitive test.
const TRAVERSAL_COST: f32 = 1.0;
/// Subtrees with at least this many primitives are built in parallel.
const PARALLEL_THRESHOLD: usize = 16 * 1024;
/// Depth limit of the binary tree (the wide tree is no deeper).
pub const MAX_DEPTH: usize = 60;

/// A node of the binary build tree; `start` indexes the permuted primitive order.
pub enum BuildNode {
    Leaf { bounds: Aabb, start: usize, count: usize },
    Inner { bounds: Aabb, children: Box<[BuildNode; 2]> },
}

impl BuildNode {
    pub fn bounds(&self) -> &Aabb {
        match self {
            BuildNode::Leaf { bounds, .. } | BuildNode::Inner { bounds, .. } => bounds,
        }
    }
}

/// Builds the binary tree over `boxes`; `order` receives the permutation leaves refer to.
pub fn build_tree(boxes: &[Aabb], order: &mut [u32]) -> BuildNode {
    let centroids: Vec<Vec3> = boxes.iter().map(|b| if b.is_empty() { Vec3::ZERO } else { b.centroid() }).collect();
    let ctx = Ctx { boxes, centroids: &centroids };
    ctx.build(order, 0, 0)
}

struct Ctx<'a> {
    boxes: &'a [Aabb],
    centroids: &'a [Vec3],
}

impl Ctx<'_> {
    /// Builds the subtree over `prims` (a window of the order array starting at `offset`).
    fn build(&self, prims: &mut [u32], offset: usize, depth: usize) -> BuildNode {
        let bounds = prims.iter().fold(Aabb::EMPTY, |b, &i| b.union(self.boxes[i as usize]));
        let n = prims.len();
        let leaf = BuildNode::Leaf { bounds, start: offset, count: n };
        if n <= 2 || depth >= MAX_DEPTH {
            return leaf;
        }
        let cbounds = prims.iter().fold(Aabb::EMPTY, |b, &i| b.grow(self.centroids[i as usize]));
        let mid = match self.sah_split(prims, &bounds, &cbounds) {
            Some(mid) => mid,
            None if n <= MAX_LEAF => return leaf,
            // All centroids coincide (or no split helps) but the leaf would be too big:
            // split in the middle of the order, which at least bounds leaf size.
            None => n / 2,
        };
        let (left, right) = prims.split_at_mut(mid);
        let (a, b) = if n >= PARALLEL_THRESHOLD {
            rayon::join(|| self.build(left, offset, depth + 1), || self.build(right, offset + mid, depth + 1))
        } else {
            (self.build(left, offset, depth + 1), self.build(right, offset + mid, depth + 1))
        };
        BuildNode::Inner { bounds, children: Box::new([a, b]) }
    }

    /// Finds the best binned SAH split and partitions `prims` by it; returns the split point, or
    /// `None` when a leaf is cheaper (and small enough) or no axis has extent.
    fn sah_split(&self, prims: &mut [u32], bounds: &Aabb, cbounds: &Aabb) -> Option<usize> {
        let n = prims.len();
        let extent = cbounds.extent();
        let mut best: Option<(f32, usize, usize)> = None; // (cost, axis, bin)
        for axis in 0..3 {
            if extent[axis] <= 0.0 {
                continue;
            }
            let scale = BINS as f32 / extent[axis];
            let lo = cbounds.min[axis];
            let mut bin_boxes = [Aabb::EMPTY; BINS];
            let mut bin_counts = [0usize; BINS];
            for &i in prims.iter() {
                let b = (((self.centroids[i as usize][axis] - lo) * scale) as usize).min(BINS - 1);
                bin_counts[b] += 1;
                bin_boxes[b] = bin_boxes[b].union(self.boxes[i as usize]);
            }
            // Sweep from the right to get the cost of each right side, then from the left.
            let mut right_area = [0.0f32; BINS];
            let mut right_count = [0usize; BINS];
            let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
            for b in (1..BINS).rev() {
                acc = acc.union(bin_boxes[b]);
                cnt += bin_counts[b];
                right_area[b] = acc.half_area();
                right_count[b] = cnt;
            }
            let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
            for b in 0..BINS - 1 {
                acc = acc.union(bin_boxes[b]);
                cnt += bin_counts[b];
                if cnt == 0 || right_count[b + 1] == 0 {
                    continue;
                }
                let cost = acc.half_area() * cnt as f32 + right_area[b + 1] * right_count[b + 1] as f32;
                if best.is_none_or(|(c, _, _)| cost < c) {
                    best = Some((cost, axis, b));
                }
            }
        }
        let (cost, axis, bin) = best?;
        let parent_area = bounds.half_area().max(f32::MIN_POSITIVE);
        let split_cost = TRAVERSAL_COST + cost / parent_area;
        if n <= MAX_LEAF && split_cost >= n as f32 {
            return None;
        }
        let scale = BINS as f32 / extent[axis];
        let lo = cbounds.min[axis];
        let goes_left = |i: u32| (((self.centroids[i as usize][axis] - lo) * scale) as usize).min(BINS - 1) <= bin;
        let mut mid = 0;
        for k in 0..n {
            if goes_left(prims[k]) {
                prims.swap(k, mid);
                mid += 1;
            }
        }
        (mid > 0 && mid < n).then_some(mid)
    }
}
