//! A bounding volume hierarchy over any primitives that have boxes: the one acceleration structure
//! of glint, used both inside each mesh (over triangles, in object space) and over the scene's
//! objects and instances (the top level).
//!
//! Build: binned SAH (surface area heuristic) over primitive centroids, subtrees built in parallel
//! with rayon for large inputs, flattened into 32-byte nodes in depth-first order (the left child
//! follows its parent). Traversal is ordered (nearer child first) with early exit, on a fixed-size
//! stack: no allocation per ray. The BVH stores a permutation of the primitives; callers reorder
//! their primitive arrays by [`Bvh::order`] so that leaves address contiguous slots.

use super::aabb::Aabb;
#[cfg(test)]
use super::aabb::slab;
use glam::{Vec3, Vec3A, Vec4};

/// One node: a box, and either two children (`count == 0`; left child is the next node, right
/// child at `index`) or a leaf of `count` primitives starting at slot `index`.
///
/// Stored as two SIMD vectors whose fourth lanes carry `index` and `count` as bits, so that the
/// slab test reads each box with one aligned load per corner. The slab test does arithmetic on
/// that lane too (and ignores the result), so its bits are tagged with [`LANE_TAG`] to make them a
/// normal float: small integers read as floats are denormals, which cost a microcode assist in
/// every SIMD operation that touches them.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(32))]
pub struct BvhNode {
    lo: Vec4,
    hi: Vec4,
}

impl BvhNode {
    fn new(b: &Aabb, index: u32, count: u32) -> Self {
        debug_assert!(index < LANE_TAG && count < LANE_TAG);
        let tag = |v: u32| f32::from_bits(v | LANE_TAG);
        BvhNode { lo: b.min.extend(tag(index)), hi: b.max.extend(tag(count)) }
    }
    pub fn bounds(&self) -> Aabb {
        Aabb::new(self.lo.truncate(), self.hi.truncate())
    }
    #[inline(always)]
    fn min(&self) -> Vec3A {
        Vec3A::from_vec4(self.lo)
    }
    #[inline(always)]
    fn max(&self) -> Vec3A {
        Vec3A::from_vec4(self.hi)
    }
    /// First primitive slot (leaf) or right child (interior).
    #[inline(always)]
    pub fn index(&self) -> u32 {
        self.lo.w.to_bits() & !LANE_TAG
    }
    /// Primitives in a leaf; 0 for an interior node.
    #[inline(always)]
    pub fn count(&self) -> u32 {
        self.hi.w.to_bits() & !LANE_TAG
    }
    pub fn is_leaf(&self) -> bool {
        self.count() > 0
    }
}

/// Set in the fourth-lane bits of a node (exponent 128: the floats 2.0 to 4.0); limits slots and
/// nodes to 2^30, far beyond what fits in memory.
const LANE_TAG: u32 = 1 << 30;

/// The slab test on SIMD vectors (lane 3 ignored).
#[inline(always)]
fn slab_a(min: Vec3A, max: Vec3A, org: Vec3A, inv: Vec3A, tmax: f32) -> Option<f32> {
    let t0 = (min - org) * inv;
    let t1 = (max - org) * inv;
    let near = t0.min(t1).max_element().max(0.0);
    let far = t0.max(t1).min_element().min(tmax);
    if near <= far { Some(near) } else { None }
}

/// A built hierarchy: flattened nodes and the primitive order its leaves refer to.
#[derive(Debug, Clone, Default)]
pub struct Bvh {
    pub nodes: Vec<BvhNode>,
    /// `order[slot]` is the caller's index of the primitive stored at `slot`.
    pub order: Vec<u32>,
}

/// Tuning of the build.
const BINS: usize = 16;
const MAX_LEAF: usize = 8;
const TRAVERSAL_COST: f32 = 1.0;
const PARALLEL_THRESHOLD: usize = 16 * 1024;
/// Deepest tree the traversal stack can hold.
const STACK: usize = 64;

enum BuildNode {
    Leaf { bounds: Aabb, start: usize, count: usize },
    Inner { bounds: Aabb, children: Box<[BuildNode; 2]> },
}

impl Bvh {
    /// Builds a BVH over primitives with the given boxes. Primitives with empty boxes are kept
    /// (they simply never get hit); an empty input gives an empty BVH.
    pub fn build(boxes: &[Aabb]) -> Bvh {
        if boxes.is_empty() {
            return Bvh::default();
        }
        let centroids: Vec<Vec3> = boxes.iter().map(|b| if b.is_empty() { Vec3::ZERO } else { b.centroid() }).collect();
        let mut order: Vec<u32> = (0..boxes.len() as u32).collect();
        let ctx = Ctx { boxes, centroids: &centroids };
        let root = ctx.build(&mut order, 0, 0);
        let mut nodes = Vec::with_capacity(2 * boxes.len() / 2 + 1);
        flatten(&root, &mut nodes);
        Bvh { nodes, order }
    }

    /// The box around everything; empty for an empty BVH.
    pub fn bounds(&self) -> Aabb {
        self.nodes.first().map_or(Aabb::EMPTY, BvhNode::bounds)
    }

    /// Number of primitive slots.
    pub fn len(&self) -> usize {
        self.order.len()
    }

    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }

    /// Visits, nearest box first, every leaf the ray `org + t*dir, t in [0, tmax]` enters;
    /// `leaf(first_slot, count, &mut tmax)` tests the primitives there and may shrink `tmax`
    /// (closest hit). Returning `true` from `leaf` stops the traversal (any hit).
    #[inline]
    pub fn traverse<F>(&self, org: Vec3, dir: Vec3, mut tmax: f32, mut leaf: F)
    where
        F: FnMut(usize, usize, &mut f32) -> bool,
    {
        if self.nodes.is_empty() {
            return;
        }
        let inv = Vec3A::from(safe_recip(dir));
        let org = Vec3A::from(org);
        let nodes = &self.nodes[..];
        let root = &nodes[0];
        if slab_a(root.min(), root.max(), org, inv, tmax).is_none() {
            return;
        }
        let mut stack = [(0u32, 0.0f32); STACK];
        let mut sp = 0usize;
        let mut current = 0usize;
        loop {
            let node = &nodes[current];
            let count = node.count();
            if count > 0 {
                if leaf(node.index() as usize, count as usize, &mut tmax) {
                    return;
                }
            } else {
                let (l, r) = (current + 1, node.index() as usize);
                let (nl, nr) = (&nodes[l], &nodes[r]);
                let hl = slab_a(nl.min(), nl.max(), org, inv, tmax);
                let hr = slab_a(nr.min(), nr.max(), org, inv, tmax);
                match (hl, hr) {
                    (Some(a), Some(b)) => {
                        let (near, far, tfar) = if a <= b { (l, r, b) } else { (r, l, a) };
                        // The build bounds depth below STACK; never index out of bounds anyway.
                        if sp < STACK {
                            stack[sp] = (far as u32, tfar);
                            sp += 1;
                        }
                        current = near;
                        continue;
                    }
                    (Some(_), None) => {
                        current = l;
                        continue;
                    }
                    (None, Some(_)) => {
                        current = r;
                        continue;
                    }
                    (None, None) => {}
                }
            }
            // Pop the next node that may still be in front of the closest hit.
            loop {
                if sp == 0 {
                    return;
                }
                sp -= 1;
                let (node, tnear) = stack[sp];
                if tnear <= tmax {
                    current = node as usize;
                    break;
                }
            }
        }
    }
}

/// `1 / dir` with infinities replaced by the largest finite value of the same sign, so that a ray
/// lying exactly in a box's face plane gives `0 * big = 0` in the slab test rather than `0 * inf = NaN`.
#[inline]
pub fn safe_recip(dir: Vec3) -> Vec3 {
    dir.recip().clamp(Vec3::splat(-f32::MAX), Vec3::splat(f32::MAX))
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
        if n <= 2 || depth >= STACK - 2 {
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

/// Node boxes are grown by a relative hair so that no box is flat: a ray with a zero direction
/// component that lies exactly in a face plane of a flat box (an axis-aligned triangle seen
/// edge-on along an axis) then still enters it.
fn padded(b: &Aabb) -> Aabb {
    let pad = (b.min.abs().max(b.max.abs()) + b.extent()) * 1e-6 + Vec3::splat(1e-30);
    Aabb::new(b.min - pad, b.max + pad)
}

fn flatten(node: &BuildNode, out: &mut Vec<BvhNode>) {
    let at = out.len();
    match node {
        BuildNode::Leaf { bounds, start, count } => {
            let bounds = padded(bounds);
            out.push(BvhNode::new(&bounds, *start as u32, *count as u32))
        }
        BuildNode::Inner { bounds, children } => {
            let bounds = padded(bounds);
            out.push(BvhNode::new(&bounds, 0, 0));
            flatten(&children[0], out);
            out[at] = BvhNode::new(&bounds, out.len() as u32, 0);
            flatten(&children[1], out);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tiny deterministic generator for test data.
    pub(crate) struct Lcg(u64);
    impl Lcg {
        pub(crate) fn next(&mut self) -> f32 {
            self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((self.0 >> 40) as f32) / (1u64 << 24) as f32
        }
        fn v(&mut self) -> Vec3 {
            Vec3::new(self.next(), self.next(), self.next())
        }
    }

    fn random_boxes(n: usize, seed: u64) -> Vec<Aabb> {
        let mut r = Lcg(seed);
        (0..n)
            .map(|_| {
                let c = r.v() * 10.0;
                let e = r.v() * 0.3;
                Aabb::new(c - e, c + e)
            })
            .collect()
    }

    fn check_invariants(bvh: &Bvh, boxes: &[Aabb]) {
        // Every primitive is in exactly one leaf, and every child lies inside its parent.
        let mut seen = vec![0u32; boxes.len()];
        fn walk(bvh: &Bvh, boxes: &[Aabb], i: usize, seen: &mut [u32]) -> Aabb {
            let n = &bvh.nodes[i];
            if n.is_leaf() {
                for s in n.index() as usize..(n.index() + n.count()) as usize {
                    let p = bvh.order[s] as usize;
                    seen[p] += 1;
                    assert!(n.bounds().contains(&boxes[p]));
                }
            } else {
                for c in [i + 1, n.index() as usize] {
                    let cb = walk(bvh, boxes, c, seen);
                    assert!(n.bounds().contains(&cb));
                }
            }
            n.bounds()
        }
        walk(bvh, boxes, 0, &mut seen);
        assert!(seen.iter().all(|&c| c == 1));
    }

    #[test]
    fn invariants_hold_on_random_and_degenerate_inputs() {
        for (n, seed) in [(1, 1), (2, 2), (17, 3), (1000, 4), (40_000, 5)] {
            let boxes = random_boxes(n, seed);
            check_invariants(&Bvh::build(&boxes), &boxes);
        }
        // All primitives at one spot: must still terminate with bounded leaves.
        let same = vec![Aabb::new(Vec3::ZERO, Vec3::ONE); 1000];
        let bvh = Bvh::build(&same);
        check_invariants(&bvh, &same);
        assert!(bvh.nodes.iter().filter(|n| n.is_leaf()).all(|n| n.count() as usize <= MAX_LEAF));
        assert!(Bvh::build(&[]).is_empty());
    }

    #[test]
    fn traversal_finds_the_same_nearest_box_as_brute_force() {
        let boxes = random_boxes(2000, 9);
        let bvh = Bvh::build(&boxes);
        let mut r = Lcg(77);
        for _ in 0..500 {
            let org = Vec3::new(r.next() * 14.0 - 2.0, r.next() * 14.0 - 2.0, -3.0);
            let dir = (Vec3::new(r.next() * 10.0, r.next() * 10.0, 10.0) - org).normalize();
            let inv = dir.recip();
            let brute =
                boxes.iter().filter_map(|b| slab(b.min, b.max, org, inv, f32::INFINITY)).fold(f32::INFINITY, f32::min);
            let mut best = f32::INFINITY;
            bvh.traverse(org, dir, f32::INFINITY, |first, count, tmax| {
                for s in first..first + count {
                    let b = boxes[bvh.order[s] as usize];
                    if let Some(t) = slab(b.min, b.max, org, inv, *tmax)
                        && t < best
                    {
                        best = t;
                    }
                }
                *tmax = tmax.min(best);
                false
            });
            assert_eq!(best, brute);
        }
    }
}
