//! A bounding volume hierarchy over any primitives that have boxes: the one acceleration structure
//! of glint, used both inside each mesh (over triangles, in object space) and over the scene's
//! objects and instances (the top level).
//!
//! The binary SAH tree of [`super::sah`] is collapsed into 8-wide nodes ([`super::collapse`]:
//! the cheapest grouping by the wide tree's SAH, [`super::cost`]), laid out ([`super::node`]) so
//! that one node tests its eight child boxes at once with SIMD: on the 1.6M-triangle mesh of
//! bench-rays a ray then meets a third fewer levels, each of them a cache miss on incoherent
//! rays. Traversal is ordered (nearest child first), with early exit for any-hit queries, on a
//! fixed-size stack: no allocation per ray. It prefetches every child a ray enters, and hands
//! each leaf to a [`Leaf`] (the caller's primitive test, inlined into the walk). The single-ray
//! walk has an AVX2 and FMA build, chosen per ray; packets of rays walk the same nodes
//! (`packet.rs`). The BVH stores a permutation of the primitives; callers reorder their
//! primitive arrays by [`Bvh::order`] so that leaves address contiguous slots.

use super::aabb::Aabb;
use super::lanes::{self, Lanes, Ray8};
use super::node::Child;
use super::sah::{MAX_DEPTH, build_tree};
use crate::geometry::packet::F8;
use glam::{Vec3, Vec4};
use rayon::prelude::*;
use std::mem::MaybeUninit;

mod packet;
pub use packet::PacketLeaf;
#[cfg(test)]
mod tests;

// The node layout, also reachable from here as before it had a module of its own.
pub use super::node::{Node, WIDTH};

/// What a walk does at each leaf it enters: tests the primitives in slots `first..first +
/// count`, may shrink `tmax` (closest hit), and returns `true` to end the walk. Closures
/// `FnMut(first, count, &mut tmax) -> bool` are leaves; the meshes implement it on their own
/// types, whose `#[inline(always)]` visit puts the triangle tests inside the walk's loop (and in
/// its AVX2 build) rather than behind a call.
pub trait Leaf {
    /// `L` is the lanes the walk computes in (AVX in its AVX2 build), for leaves that test
    /// eight primitives at once; `ray` is the walk's ray (origin and direction) in them.
    fn visit<L: Lanes>(&mut self, first: usize, count: usize, tmax: &mut f32, ray: &Ray8<L>) -> bool;

    /// Whether [`Leaf::primitives_at`] says where primitives lie; where not (the default), the
    /// walk prefetches an entry of the node array instead, a harmless, useless hint. (A
    /// constant, so that the walk's choice of address costs nothing when it is known.)
    const LOCATES_PRIMITIVES: bool = false;

    /// Where the primitives from slot `first` lie in memory, for the walk to prefetch them
    /// when it enters their leaf (read only where `LOCATES_PRIMITIVES`).
    #[inline(always)]
    fn primitives_at(&self, first: usize) -> *const u8 {
        let _ = first;
        std::ptr::null()
    }
}

impl<F: FnMut(usize, usize, &mut f32) -> bool> Leaf for F {
    #[inline(always)]
    fn visit<L: Lanes>(&mut self, first: usize, count: usize, tmax: &mut f32, _: &Ray8<L>) -> bool {
        self(first, count, tmax)
    }
}

/// A built hierarchy: wide nodes (the root first) and the primitive order its leaves refer to.
#[derive(Debug, Clone, Default)]
pub struct Bvh {
    /// Private: the walks index it by the child words it holds, unchecked (see [`Bvh::node`]).
    nodes: Vec<Node>,
    /// `order[slot]` is the caller's index of the primitive stored at `slot`.
    pub order: Vec<u32>,
    bounds: Option<Aabb>,
}

/// Entries the traversal stack can hold: up to `WIDTH - 1` pushes per level of a tree at most
/// `MAX_DEPTH` deep.
const STACK: usize = (WIDTH - 1) * MAX_DEPTH + 8;

impl Bvh {
    /// Builds a BVH over primitives with the given boxes, tested one at a time in leaves.
    /// Primitives with empty boxes are kept (they simply never get hit); an empty input gives an
    /// empty BVH.
    pub fn build(boxes: &[Aabb]) -> Bvh {
        Bvh::build_blocks(boxes.len(), |i| boxes[i], 1, |_| false)
    }

    /// [`Bvh::build`] over `n` primitives whose boxes `box_of` gives (computed as the build
    /// needs them, never stored), which leaves test `block` at a time (SIMD packets), except
    /// those for which `alone(i)` holds (tested one by one): the SAH then counts a leaf's cost
    /// in whole blocks.
    pub fn build_blocks(
        n: usize,
        box_of: impl Fn(usize) -> Aabb + Sync,
        block: usize,
        alone: impl Fn(usize) -> bool + Sync,
    ) -> Bvh {
        if n == 0 {
            return Bvh::default();
        }
        let mut order: Vec<u32> = vec![0; n];
        let root = build_tree(n, box_of, block, alone, &mut order);
        let mut nodes = Vec::with_capacity(n / WIDTH + 1);
        super::collapse::collapse(&root, &mut nodes);
        let bounds = Some(*root.bounds());
        root.drop_in_parallel();
        Bvh { nodes, order, bounds }
    }

    /// Every leaf's `(first slot, count)`, in node order. The leaves tile the slots `0..len()`.
    pub fn leaves(&self) -> Vec<(u32, u32)> {
        let leaf = |n: &Node, i: usize| n.slot(i).filter(|&(_, count)| count > 0);
        self.nodes.iter().flat_map(|n| (0..WIDTH).filter_map(move |i| leaf(n, i))).collect()
    }

    /// Rewrites every leaf's `(first, count)` through `f`, nodes in parallel (the mesh turns
    /// slot ranges into ranges of triangle packets).
    pub fn map_leaves(&mut self, f: impl Fn(u32, u32) -> (u32, u32) + Sync) {
        self.nodes.par_iter_mut().for_each(|n| {
            for i in 0..WIDTH {
                if let Some((first, count)) = n.slot(i).filter(|&(_, count)| count > 0) {
                    (n.kids[i].index, n.kids[i].count) = f(first, count);
                }
            }
        });
    }

    /// Inner node `c` (`c.count == 0`), the root or a child of a node of this BVH, without a
    /// bounds check (the walks read one per step).
    #[inline(always)]
    fn node(&self, c: Child) -> &Node {
        debug_assert!(c.count == 0 && c.node() < self.nodes.len());
        // SAFETY: the root is read only when `nodes` is not empty, and `collapse::collapse`
        // writes every inner child's index after pushing that node; nothing else writes inner
        // children (`map_leaves` rewrites leaves only) and `nodes` is private to this module.
        unsafe { &*self.nodes.as_ptr().cast::<u8>().add(c.byte_offset()).cast::<Node>() }
    }

    /// The box around everything; empty for an empty BVH.
    pub fn bounds(&self) -> Aabb {
        self.bounds.unwrap_or(Aabb::EMPTY)
    }

    /// Number of wide nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Number of primitive slots.
    pub fn len(&self) -> usize {
        self.order.len()
    }

    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }

    /// Visits, nearest box first, every leaf the ray `org + t*dir, t in [0, tmax]` enters;
    /// `leaf.visit(first_slot, count, &mut tmax, ray)` tests the primitives there and may
    /// shrink `tmax` (closest hit). Returning `true` from it stops the traversal.
    #[inline]
    pub fn traverse<F: Leaf>(&self, org: Vec3, dir: Vec3, tmax: f32, leaf: &mut F) {
        self.walk_fastest::<true, F>(org, dir, tmax, leaf);
    }

    /// [`Bvh::traverse`] for any-hit queries, where `leaf` returns `true` at the first hit and
    /// never shrinks `tmax`: the children a ray enters are visited in slot order, not sorted
    /// by distance, since the first blocker found ends the walk wherever it is (Embree's
    /// occlusion traversal does the same). Returns whether `leaf` ended the walk.
    #[inline]
    pub fn traverse_any<F: Leaf>(&self, org: Vec3, dir: Vec3, tmax: f32, leaf: &mut F) -> bool {
        self.walk_fastest::<false, F>(org, dir, tmax, leaf)
    }

    /// The walk in the AVX2 build where the CPU has AVX2 and FMA, else in the baseline build.
    #[inline(always)]
    fn walk_fastest<const NEAREST_FIRST: bool, F: Leaf>(&self, org: Vec3, dir: Vec3, tmax: f32, leaf: &mut F) -> bool {
        #[cfg(target_arch = "x86_64")]
        if has_avx2_fma() {
            // SAFETY: the CPU has AVX2 and FMA.
            return unsafe { self.walk_avx2::<NEAREST_FIRST, F>(org, dir, tmax, leaf) };
        }
        self.walk::<NEAREST_FIRST, F8, F>(org, dir, tmax, leaf)
    }

    /// The walk compiled for AVX2 and FMA, its node tests eight lanes in one register with
    /// fused multiply-subtracts (and the leaf tests of `leaf`, inlined into it, in
    /// three-operand form). The leaves' results are the baseline build's bit for bit; the node
    /// tests' distances may differ from the baseline's in the last bit (both stay conservative),
    /// so the two builds may order two children whose entry distances agree to an ulp the
    /// other way round (which matters only to primitives hit at exactly the same distance).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn walk_avx2<const NEAREST_FIRST: bool, F: Leaf>(
        &self,
        org: Vec3,
        dir: Vec3,
        tmax: f32,
        leaf: &mut F,
    ) -> bool {
        self.walk::<NEAREST_FIRST, lanes::Avx8, F>(org, dir, tmax, leaf)
    }

    /// The walk itself; returns whether `leaf` ended it.
    #[inline(always)]
    fn walk<const NEAREST_FIRST: bool, L: Lanes, F: Leaf>(
        &self,
        org: Vec3,
        dir: Vec3,
        mut tmax: f32,
        leaf: &mut F,
    ) -> bool {
        // A NaN direction would enter every box (NaN compares false both ways); it meets nothing.
        // (`x - x` is 0 for finite `x` and NaN otherwise: one SIMD test for both vectors, this
        // runs once per ray and per instance, in the lanes that the reciprocal uses too.)
        let (o4, d4) = (Vec4::from((org, 0.0)), Vec4::from((dir, 1.0)));
        #[allow(clippy::eq_op, reason = "x - x tells finite x from infinities and NaN")]
        let finite = ((o4 - o4) + (d4 - d4)).cmpeq(Vec4::ZERO).all();
        if self.nodes.is_empty() || !finite || tmax.is_nan() {
            return false;
        }
        let Slabs { inv, near_origin, far_origin } = Slabs::new(o4, d4);
        // Which row of a node holds the near and the far plane on each axis: the minima where
        // the direction is positive, else the maxima (from the sign bits in one go; the row
        // indices are below 6 by construction, so they need no bounds checks).
        let neg = inv.is_negative_bitmask() as usize;
        let near = |axis: usize| axis + 3 * ((neg >> axis) & 1);
        let near_row = [near(0), near(1), near(2)];
        let far_row = near_row.map(|r| (r + 3) % 6);
        let ray = Ray8::<L>::new(org, dir);
        let (ix, iy, iz) = (L::splat(inv.x), L::splat(inv.y), L::splat(inv.z));
        let [onx, ony, onz] = [0, 1, 2].map(|a| L::splat(near_origin[a]));
        let [ofx, ofy, ofz] = [0, 1, 2].map(|a| L::splat(far_origin[a]));
        let nodes = &self.nodes[..];
        // Where row `r` of node 0 starts: row `r` of the node of child `c` is `c.byte_offset()`
        // bytes on, an address a load computes from the child word alone (through `&n.b[r]`,
        // the node's address would be one more addition on the chain from node to node:
        // primary_coherent 2-5% slower).
        let rows: [*const u8; 6] = std::array::from_fn(|r| nodes.as_ptr().cast::<u8>().wrapping_add(32 * r));
        // Stack entries: (child, entry distance; unused by any-hit walks, where `tmax` never
        // shrinks).
        let mut room = Stack::storage();
        let mut stack = Stack::<(Child, f32)>::new(&mut room);
        // The node being visited: the root first.
        let mut cur = Child::ROOT;
        loop {
            if cur.count > 0 {
                if leaf.visit::<L>(cur.index as usize, cur.count as usize, &mut tmax, &ray) {
                    return true;
                }
            } else {
                let n = self.node(cur);
                let at = cur.byte_offset();
                // SAFETY: `n` is node `cur` (a reference to it in `nodes`) and its row `r` is the
                // eight floats `at` bytes past `rows[r]` (`Child::index`).
                let row = |r: usize| L::load(unsafe { &*rows[r].wrapping_add(at).cast::<[f32; 8]>() });
                let tx0 = row(near_row[0]).mul_sub(ix, onx);
                let ty0 = row(near_row[1]).mul_sub(iy, ony);
                let tz0 = row(near_row[2]).mul_sub(iz, onz);
                let tx1 = row(far_row[0]).mul_sub(ix, ofx);
                let ty1 = row(far_row[1]).mul_sub(iy, ofy);
                let tz1 = row(far_row[2]).mul_sub(iz, ofz);
                // The slab test's maxima, minima and comparison on the distances' bits read as
                // integers (as Embree does), which is shorter in latency, the cost of a walk
                // down a tree: the entry distance includes `+0`, so it is exactly the float
                // maximum, and it is `+0` or above; wherever it matters, the exit distance is
                // exactly the float minimum (all four candidates `+0` or above), and otherwise
                // negative, so the box is missed either way. The one difference from floats: an
                // exit at `-0` misses, where floats would enter a box that the ray meets only at
                // its origin.
                let t_enter = tx0.max_bits(ty0).max_bits(tz0.max_bits(L::splat(0.0)));
                let t_exit = tx1.min_bits(ty1).min_bits(tz1.min_bits(L::splat(tmax)));
                let mut mask = !L::bits(t_enter.gt_bits(t_exit)) & 0xff;
                if mask != 0 {
                    let first = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    // Fetch the children the ray enters (nodes, and leaves' primitives) while this
                    // node's work goes on: on incoherent rays, whose next nodes are rarely
                    // cached, this hides part of the memory latency (bench-rays'
                    // random_incoherent 15% faster, and shadow_occluded 5%).
                    prefetch_child(nodes, leaf, n.kids[first]);
                    let mut rest = mask;
                    while rest != 0 {
                        let i = rest.trailing_zeros() as usize;
                        rest &= rest - 1;
                        prefetch_child(nodes, leaf, n.kids[i]);
                    }
                    if !NEAREST_FIRST {
                        // Visit the first, push the others as they come.
                        while mask != 0 {
                            let i = mask.trailing_zeros() as usize;
                            mask &= mask - 1;
                            stack.push((n.kids[i], 0.0));
                        }
                        cur = n.kids[first];
                        continue;
                    }
                    if mask == 0 {
                        // One child entered: visit it next, no stack traffic.
                        cur = n.kids[first];
                        continue;
                    }
                    let te = t_enter.to_array();
                    let second = mask.trailing_zeros() as usize;
                    if mask & (mask - 1) == 0 {
                        // Two (the most common case): push the farther, visit the nearer (the
                        // second on a tie, as the general case below does).
                        let (near, far) = if te[first] < te[second] { (first, second) } else { (second, first) };
                        stack.push((n.kids[far], te[far]));
                        cur = n.kids[near];
                        continue;
                    }
                    // More: push all but the nearest, farthest first; visit the nearest.
                    let mut hits = [(0usize, 0.0f32); WIDTH];
                    hits[0] = (first, te[first]);
                    let mut k = 1;
                    while mask != 0 {
                        let i = mask.trailing_zeros() as usize;
                        mask &= mask - 1;
                        // Insertion into `hits[..k]`, kept sorted by decreasing distance.
                        let mut j = k;
                        while j > 0 && hits[j - 1].1 < te[i] {
                            hits[j] = hits[j - 1];
                            j -= 1;
                        }
                        hits[j] = (i, te[i]);
                        k += 1;
                    }
                    for &(i, t) in &hits[..k - 1] {
                        stack.push((n.kids[i], t));
                    }
                    cur = n.kids[hits[k - 1].0];
                    continue;
                }
            }
            // Pop the next entry that may still be in front of the closest hit.
            loop {
                let Some((c, tnear)) = stack.pop() else { return false };
                if !NEAREST_FIRST || tnear <= tmax {
                    cur = c;
                    break;
                }
            }
        }
    }
}

/// A traversal stack of at most [`STACK`] entries (more are dropped: the depth limit of the
/// build keeps that from happening), over storage the walk owns ([`Stack::storage`]): the
/// stack itself is a pointer and a length, which stay in registers (kept beside a large array
/// in one value, the length went through memory at every push and pop). The storage is left
/// uninitialised: zeroing it per traversal cost more than the traversal itself.
pub(super) struct Stack<'a, T: Copy> {
    items: &'a mut [MaybeUninit<T>; STACK],
    len: usize,
}

impl<'a, T: Copy> Stack<'a, T> {
    /// Room for a stack, uninitialised.
    #[inline(always)]
    pub(super) fn storage() -> [MaybeUninit<T>; STACK] {
        [const { MaybeUninit::uninit() }; STACK]
    }

    #[inline(always)]
    pub(super) fn new(items: &'a mut [MaybeUninit<T>; STACK]) -> Self {
        Stack { items, len: 0 }
    }

    #[inline(always)]
    pub(super) fn push(&mut self, v: T) {
        if let Some(slot) = self.items.get_mut(self.len) {
            slot.write(v);
            self.len += 1;
        }
    }

    #[inline(always)]
    pub(super) fn pop(&mut self) -> Option<T> {
        self.len = self.len.checked_sub(1)?;
        // SAFETY: `len < STACK` (it only grows when `items[len]` exists) and entries below
        // `len` have all been written: `len` only grows right after `items[len]` is written.
        Some(unsafe { self.items.get_unchecked(self.len).assume_init() })
    }
}

/// Whether the CPU runs [`Bvh::walk_avx2`] (and the AVX2 packet queries of `Scene`).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(crate) fn has_avx2_fma() -> bool {
    std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
}

/// Asks the CPU to bring the first cache lines of child `c` into its cache: the node, or the
/// primitives of the leaf (a hint: no effect on results, and none at all off x86_64).
#[inline(always)]
fn prefetch_child<F: Leaf>(nodes: &[Node], leaf: &F, c: Child) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        // Prefetching reads nothing and cannot fault, wherever the address points: no bounds
        // check needed (the index is in bounds anyway). A choice of address, not a branch.
        let node = nodes.as_ptr().cast::<u8>().wrapping_add(c.byte_offset());
        let p = if F::LOCATES_PRIMITIVES && c.count != 0 { leaf.primitives_at(c.index as usize) } else { node };
        for line in 0..size_of::<Node>() / 64 {
            // SAFETY: as above.
            unsafe { _mm_prefetch(p.wrapping_add(64 * line).cast::<i8>(), _MM_HINT_T0) };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (nodes, leaf, c);
}

/// What the single-ray walk's slab test needs of its ray: it computes the distance to a plane
/// `p` on an axis as `p * inv - org * inv`, one fused multiply-subtract in the AVX2 build (four
/// cycles on the chain from one node to the next, where subtracting then multiplying takes
/// six).
struct Slabs {
    /// `1 / d`, its magnitude at most `f32::MAX / 4 / max(|org|, 1)`: finite where `d` is zero
    /// (so that a ray lying exactly in a box's face plane gives a distance of about `0 * big`
    /// there rather than `0 * inf = NaN`), and such that `org * inv` is finite too.
    inv: Vec4,
    /// `org * inv`, rounded (by at most half an ulp), plus and minus `2^-22` of itself: the near
    /// planes subtract the larger, the far planes the smaller, so every entry distance can only
    /// come out lower and every exit distance higher than with the exact product. The other
    /// roundings (the product `p * inv` where it is not fused, the difference) are covered by
    /// the boxes' padding (see `padded` in `node.rs`), as they were when the test
    /// subtracted first.
    near_origin: Vec4,
    far_origin: Vec4,
}

impl Slabs {
    #[inline(always)]
    fn new(org: Vec4, dir: Vec4) -> Slabs {
        let bound = Vec4::splat(f32::MAX / 4.0) / org.abs().max(Vec4::ONE);
        let inv = (Vec4::ONE / dir).clamp(-bound, bound);
        let product = org * inv;
        let slack = product.abs() * (1.0 / (1u32 << 22) as f32);
        Slabs { inv, near_origin: product + slack, far_origin: product - slack }
    }
}
