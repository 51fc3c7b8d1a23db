//! The binned SAH (surface area heuristic) builder: a binary hierarchy over primitive boxes,
//! subtrees built in parallel with rayon for large inputs. [`super::collapse`] turns it into the
//! wide nodes that traversal reads, from costs ([`super::cost`]) each node gets as it is made.
//!
//! Primitive references (box + index, 32 bytes) are partitioned in place, so every pass over a
//! node's primitives is sequential; all three axes are binned in one pass (SIMD on the centroid),
//! a node's bounds come from its parent's bins and its centroid bounds from its parent's
//! partition (big nodes get their bins themselves from it: [`Binned`]), small nodes partition
//! without branches, and the top levels bin in parallel. The SAH counts a leaf's cost in blocks of
//! `block` primitives: meshes test their triangles four at a time (one packet), the top level
//! tests its objects one by one.

use super::aabb::Aabb;
use super::cost::{Costs, inner_costs};
use super::node::WIDTH;
use glam::{Vec3, Vec4};
use rayon::prelude::*;

/// Bins per axis of the SAH sweep (a power of two).
const BINS: usize = 16;
/// Largest leaf the SAH may choose (larger leaves happen only when no split separates anything).
pub const MAX_LEAF: usize = 8;
/// Cost of a traversal step relative to one primitive-packet test.
const TRAVERSAL_COST: f32 = 1.0;
/// Subtrees with at least this many primitives are built in parallel.
const PARALLEL_THRESHOLD: usize = 16 * 1024;
/// Nodes with at least this many primitives are binned in parallel.
const PARALLEL_BINNING: usize = 256 * 1024;
/// Nodes with at least this many primitives bin into two sets of bins (see [`Binner::bin`]).
const TWO_BIN_SETS: usize = 128;
/// Nodes with at least this many primitives bin their halves as they partition them (see
/// [`Binned`]).
const FUSED_BINNING: usize = 8 * 1024;
/// Nodes of at most this many references partition through a buffer (see [`partition_small`]).
const SMALL_PARTITION: usize = 64;
/// Depth limit of the binary tree (the wide tree is no deeper).
pub const MAX_DEPTH: usize = 60;

/// A node of the binary build tree over the primitives in slots `start..start + count` of
/// the permuted order, with what testing them all as one leaf costs (`leaf_cost`: infinite for
/// an inner node of more than [`MAX_LEAF`]) and, for inner nodes, the costs of standing for the
/// subtree with up to `WIDTH` children of a wide node (see [`super::cost`]), worked out as
/// the tree is built.
pub enum BuildNode {
    Leaf { bounds: Aabb, start: usize, count: usize, leaf_cost: f32 },
    Inner { bounds: Aabb, start: usize, count: usize, leaf_cost: f32, wide: Costs, children: Box<[BuildNode; 2]> },
}

impl BuildNode {
    pub fn bounds(&self) -> &Aabb {
        match self {
            BuildNode::Leaf { bounds, .. } | BuildNode::Inner { bounds, .. } => bounds,
        }
    }

    /// Slots `start..start + count`.
    pub fn slots(&self) -> (usize, usize) {
        match self {
            BuildNode::Leaf { start, count, .. } | BuildNode::Inner { start, count, .. } => (*start, *count),
        }
    }

    pub fn leaf_cost(&self) -> f32 {
        match self {
            BuildNode::Leaf { leaf_cost, .. } | BuildNode::Inner { leaf_cost, .. } => *leaf_cost,
        }
    }

    /// Frees the tree, the subtrees that were built in parallel in parallel again (a
    /// million-triangle tree is a million boxes).
    pub fn drop_in_parallel(self) {
        if let BuildNode::Inner { count, children, .. } = self
            && count >= PARALLEL_THRESHOLD
        {
            let [a, b] = *children;
            rayon::join(|| a.drop_in_parallel(), || b.drop_in_parallel());
        }
    }

    /// `costs()[i - 1]`: the cheapest way to stand for this subtree with at most `i` children
    /// of a wide node (a leaf can only be itself).
    pub fn costs(&self) -> Costs {
        match self {
            BuildNode::Leaf { leaf_cost, .. } => [*leaf_cost; WIDTH],
            BuildNode::Inner { wide, .. } => *wide,
        }
    }
}

/// A primitive reference: its box, the primitive's index in the `w` lane of `lo` (as bits) and
/// its weight in the `w` lane of `hi` (as a value).
#[derive(Clone, Copy)]
struct PrimRef {
    lo: Vec4,
    hi: Vec4,
}

impl PrimRef {
    #[inline]
    fn index(&self) -> u32 {
        self.lo.w.to_bits()
    }
    /// What testing the primitive costs, in units of a block's share (see [`LeafCost`]).
    #[inline]
    fn weight(&self) -> u32 {
        // SAFETY: weights are small whole numbers (1 to `MAX_LEAF`), set by `build_tree`; the
        // unchecked conversion spares the saturation tests `as` makes in the hottest loops.
        unsafe { self.hi.w.to_int_unchecked() }
    }
    /// Twice the centroid (x, y, z; `w` is junk).
    #[inline]
    fn c2(&self) -> Vec4 {
        self.lo + self.hi
    }
}

/// A box in four lanes (`w` ignored).
#[derive(Clone, Copy)]
struct Box4 {
    lo: Vec4,
    hi: Vec4,
}

impl Box4 {
    const EMPTY: Box4 = Box4 { lo: Vec4::splat(f32::INFINITY), hi: Vec4::splat(f32::NEG_INFINITY) };
    #[inline]
    fn grow(&mut self, lo: Vec4, hi: Vec4) {
        self.lo = self.lo.min(lo);
        self.hi = self.hi.max(hi);
    }
    #[inline]
    fn union(self, o: Box4) -> Box4 {
        Box4 { lo: self.lo.min(o.lo), hi: self.hi.max(o.hi) }
    }
    #[inline]
    fn half_area(&self) -> f32 {
        let e = (self.hi - self.lo).max(Vec4::ZERO);
        if self.lo.x > self.hi.x {
            return 0.0;
        }
        e.x * e.y + e.y * e.z + e.z * e.x
    }
    fn aabb(&self) -> Aabb {
        Aabb::new(self.lo.truncate(), self.hi.truncate())
    }
}

/// Bounds and (twice-)centroid bounds of a range of references.
#[derive(Clone, Copy)]
struct Info {
    bounds: Box4,
    /// Exact, except for nodes their parent binned ([`Binned`]): a box that holds them.
    cbounds: Box4,
    /// Sum of the references' weights.
    weight: usize,
}

impl Info {
    const EMPTY: Info = Info { bounds: Box4::EMPTY, cbounds: Box4::EMPTY, weight: 0 };
    #[inline]
    fn add(&mut self, r: &PrimRef) {
        self.bounds.grow(r.lo, r.hi);
        let c = r.c2();
        self.cbounds.grow(c, c);
        self.weight += r.weight() as usize;
    }
    fn merge(self, o: Info) -> Info {
        Info {
            bounds: self.bounds.union(o.bounds),
            cbounds: self.cbounds.union(o.cbounds),
            weight: self.weight + o.weight,
        }
    }
    fn of(refs: &[PrimRef]) -> Info {
        let fold = |refs: &[PrimRef]| {
            let mut i = Info::EMPTY;
            refs.iter().for_each(|r| i.add(r));
            i
        };
        if refs.len() >= PARALLEL_BINNING {
            refs.par_chunks(32 * 1024).map(fold).reduce(|| Info::EMPTY, Info::merge)
        } else {
            fold(refs)
        }
    }
}

/// Per-axis bins: boxes and summed weights.
#[derive(Clone, Copy)]
struct Bins<const N: usize> {
    boxes: [[Box4; N]; 3],
    counts: [[u32; N]; 3],
}

impl<const N: usize> Bins<N> {
    fn empty() -> Bins<N> {
        Bins { boxes: [[Box4::EMPTY; N]; 3], counts: [[0; N]; 3] }
    }
    #[inline]
    fn add(&mut self, bins: [usize; 3], r: &PrimRef) {
        for (a, &b) in bins.iter().enumerate() {
            self.boxes[a][b].grow(r.lo, r.hi);
            self.counts[a][b] += r.weight();
        }
    }
    fn merge(mut self, o: Bins<N>) -> Bins<N> {
        for a in 0..3 {
            for b in 0..N {
                self.boxes[a][b] = self.boxes[a][b].union(o.boxes[a][b]);
                self.counts[a][b] += o.counts[a][b];
            }
        }
        self
    }
}

/// Maps a twice-centroid to its bin on each axis.
#[derive(Clone, Copy)]
struct Binner<const N: usize> {
    lo: Vec4,
    scale: Vec4,
    /// Bins in use (at most `N`, a power of two).
    bins: usize,
}

impl<const N: usize> Binner<N> {
    /// `nbins` bins over the twice-centroids in `range`.
    #[inline]
    fn over(range: Box4, nbins: usize) -> Binner<N> {
        let extent = (range.hi - range.lo).max(Vec4::ZERO);
        let scale = Vec4::new(
            if extent.x > 0.0 { nbins as f32 / extent.x } else { 0.0 },
            if extent.y > 0.0 { nbins as f32 / extent.y } else { 0.0 },
            if extent.z > 0.0 { nbins as f32 / extent.z } else { 0.0 },
            0.0,
        );
        Binner { lo: range.lo, scale, bins: nbins }
    }
    #[inline]
    fn bins(&self, c2: Vec4) -> [usize; 3] {
        let b = ((c2 - self.lo) * self.scale).min(Vec4::splat((self.bins - 1) as f32)).max(Vec4::ZERO);
        // In [0, N - 1] by the clamp: truncate all lanes at once (`as usize` checks each).
        #[cfg(target_arch = "x86_64")]
        let i: [i32; 4] = unsafe {
            use std::arch::x86_64::{__m128, _mm_cvttps_epi32};
            std::mem::transmute(_mm_cvttps_epi32(__m128::from(b)))
        };
        #[cfg(not(target_arch = "x86_64"))]
        let i = [b.x as i32, b.y as i32, b.z as i32, 0];
        // A NaN lane truncates to i32::MIN: masking (N is a power of two) keeps every index
        // in range, so such a lane can only pick a wrong bin, and does so the same way when
        // binning and when partitioning.
        let wrap = |v: i32| v as u32 as usize & (N - 1);
        [wrap(i[0]), wrap(i[1]), wrap(i[2])]
    }
    fn bin(&self, refs: &[PrimRef]) -> Bins<N> {
        let run = |refs: &[PrimRef]| {
            let mut bins = Bins::empty();
            if refs.len() < TWO_BIN_SETS {
                refs.iter().for_each(|r| bins.add(self.bins(r.c2()), r));
                return bins;
            }
            // Neighbouring references mostly fall in the same bins (meshes store nearby
            // triangles together): growing one set of bins, each reference would wait for the
            // one before to be stored and loaded again. Two sets, one for even and one for odd
            // references, halve that chain.
            let mut odd = Bins::empty();
            let mut pairs = refs.chunks_exact(2);
            for p in &mut pairs {
                bins.add(self.bins(p[0].c2()), &p[0]);
                odd.add(self.bins(p[1].c2()), &p[1]);
            }
            pairs.remainder().iter().for_each(|r| bins.add(self.bins(r.c2()), r));
            bins.merge(odd)
        };
        if refs.len() >= PARALLEL_BINNING {
            refs.par_chunks(32 * 1024).map(run).reduce(Bins::empty, Bins::merge)
        } else {
            run(refs)
        }
    }
}

/// A node's references already binned, by its parent's partition: a big node's references
/// come from memory, not cache, and reading them once more for the binning pass cost as much as
/// the partition itself. The parent has not seen its halves' centroid bounds yet, so each half
/// bins over a range that holds them: its box (twice, as centroids are doubled) within its
/// parent's centroid range and, on the split axis, on its side of the split's bin boundary.
struct Binned {
    binner: Binner<BINS>,
    bins: Bins<BINS>,
}

/// How leaves are costed: primitives of weight 1 are tested `block` at a time (a packet), so a
/// leaf of total weight `w` costs `ceil(w / block)` tests; a primitive tested alone in a
/// packeted leaf (a sphere among triangles) has weight `block`. Nodes of weight at most `block`
/// (at least 2) stay leaves.
#[derive(Clone, Copy)]
struct LeafCost {
    /// A power of two.
    block: usize,
}

impl LeafCost {
    #[inline]
    fn blocks(self, n: usize) -> f32 {
        // A shift, not a division: this runs twice per bin and axis of every node.
        ((n + self.block - 1) >> self.block.trailing_zeros()) as f32
    }
    #[inline]
    fn min_split(self) -> usize {
        self.block.max(2)
    }
}

/// Builds the binary tree over `n` primitives whose boxes `box_of` gives, costing leaves in
/// blocks of `block` primitives (tested together; rounded up to a power of two), except those
/// for which `alone(i)` holds, which cost a block each; `order` receives the permutation leaves
/// refer to.
pub fn build_tree(
    n: usize,
    box_of: impl Fn(usize) -> Aabb + Sync,
    block: usize,
    alone: impl Fn(usize) -> bool + Sync,
    order: &mut [u32],
) -> BuildNode {
    let cost = LeafCost { block: block.clamp(1, MAX_LEAF).next_power_of_two() };
    let mut refs: Vec<PrimRef> = (0..n)
        .into_par_iter()
        .map(|i| {
            let b = box_of(i);
            // An empty box becomes a point at the origin (its centroid in the old builder).
            let (lo, hi) = if b.is_empty() { (Vec3::ZERO, Vec3::ZERO) } else { (b.min, b.max) };
            let weight = if alone(i) { cost.block } else { 1 };
            PrimRef { lo: lo.extend(f32::from_bits(i as u32)), hi: hi.extend(weight as f32) }
        })
        .collect();
    let root = Half::of(&refs);
    let root = build(&mut refs, root, cost, 0, 0);
    order.par_iter_mut().zip(refs.par_iter()).for_each(|(o, r)| *o = r.index());
    root
}

/// What a node's builder is given: the node's info and, for big nodes, its references binned.
struct Half {
    info: Info,
    binned: Option<Box<Binned>>,
}

impl Half {
    fn of(refs: &[PrimRef]) -> Half {
        Half { info: Info::of(refs), binned: None }
    }
}

fn build(refs: &mut [PrimRef], half: Half, cost: LeafCost, offset: usize, depth: usize) -> BuildNode {
    let (n, info) = (refs.len(), half.info);
    let bounds = info.bounds.aabb();
    let leaf_cost = bounds.half_area() * cost.blocks(info.weight);
    let leaf = BuildNode::Leaf { bounds, start: offset, count: n, leaf_cost };
    // A lone primitive always stops here: no weight exceeds a block.
    if info.weight <= cost.min_split() || depth >= MAX_DEPTH {
        return leaf;
    }
    let (mid, left, right) = match split(refs, &info, half.binned, cost) {
        Some(s) => s,
        None if n <= MAX_LEAF => return leaf,
        // All centroids coincide (or no split helps) but the leaf would be too big:
        // split in the middle of the order, which at least bounds leaf size.
        None => {
            let mid = n / 2;
            (mid, Half::of(&refs[..mid]), Half::of(&refs[mid..]))
        }
    };
    let (l, r) = refs.split_at_mut(mid);
    let (a, b) = if n >= PARALLEL_THRESHOLD {
        rayon::join(|| build(l, left, cost, offset, depth + 1), || build(r, right, cost, offset + mid, depth + 1))
    } else {
        (build(l, left, cost, offset, depth + 1), build(r, right, cost, offset + mid, depth + 1))
    };
    let leaf_cost = if n <= MAX_LEAF { leaf_cost } else { f32::INFINITY };
    let wide = inner_costs(&a.costs(), &b.costs(), bounds.half_area(), leaf_cost);
    BuildNode::Inner { bounds, start: offset, count: n, leaf_cost, wide, children: Box::new([a, b]) }
}

/// Finds the best binned SAH split and partitions `refs` by it; returns the split point and
/// what the two sides' builders are given, or `None` when a leaf is cheaper (and small enough)
/// or nothing separates. `binned`: the references' bins, when the parent made them.
fn split(
    refs: &mut [PrimRef],
    info: &Info,
    binned: Option<Box<Binned>>,
    leaf: LeafCost,
) -> Option<(usize, Half, Half)> {
    if let Some(b) = binned {
        return split_with(refs, info, leaf, &b.binner, &b.bins);
    }
    // Small nodes, the most numerous by far, sweep fewer bins: a quarter as many as they have
    // primitives, at least 4. With n bins (1.22-1.39 s against 1.42-1.54 s for BINS on
    // dump_david16) the sweep still cost more than binning; n / 4 builds dump_david with 10.6%
    // fewer instructions and traces its rays with the same number (callgrind, 0.2% apart).
    // They also set up only that many bins (rounded up to a power of two), not `BINS`: nine
    // in ten of the nodes dump_david16's build splits have fewer than 64 primitives, and this
    // made its binary build 2-3% faster.
    let nbins = (refs.len() / 4).clamp(4, BINS);
    match nbins {
        ..=4 => split_in::<4>(refs, info, leaf, nbins),
        5..=8 => split_in::<8>(refs, info, leaf, nbins),
        _ => split_in::<BINS>(refs, info, leaf, nbins),
    }
}

/// [`split`] with `nbins` of at most `N` bins, binning here.
#[inline(always)]
fn split_in<const N: usize>(
    refs: &mut [PrimRef],
    info: &Info,
    leaf: LeafCost,
    nbins: usize,
) -> Option<(usize, Half, Half)> {
    let binner = Binner::<N>::over(info.cbounds, nbins);
    let bins = binner.bin(refs);
    split_with(refs, info, leaf, &binner, &bins)
}

/// [`split`] given the references' bins.
#[inline(always)]
fn split_with<const N: usize>(
    refs: &mut [PrimRef],
    info: &Info,
    leaf: LeafCost,
    binner: &Binner<N>,
    bins: &Bins<N>,
) -> Option<(usize, Half, Half)> {
    let (n, nbins) = (refs.len(), binner.bins);
    let mut best: Option<(f32, usize, usize)> = None; // (cost, axis, bin)
    for axis in 0..3 {
        // A zero scale: all centroids in one bin (no extent on this axis).
        if binner.scale[axis] <= 0.0 {
            continue;
        }
        let (boxes, counts) = (&bins.boxes[axis], &bins.counts[axis]);
        let mut right_area = [0.0f32; N];
        let mut right_count = [0usize; N];
        let (mut acc, mut cnt) = (Box4::EMPTY, 0);
        for b in (1..nbins).rev() {
            acc = acc.union(boxes[b]);
            cnt += counts[b] as usize;
            right_area[b] = acc.half_area();
            right_count[b] = cnt;
        }
        let (mut acc, mut cnt) = (Box4::EMPTY, 0);
        for b in 0..nbins - 1 {
            acc = acc.union(boxes[b]);
            cnt += counts[b] as usize;
            if cnt == 0 || right_count[b + 1] == 0 {
                continue;
            }
            let cost = acc.half_area() * leaf.blocks(cnt) + right_area[b + 1] * leaf.blocks(right_count[b + 1]);
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, axis, b));
            }
        }
    }
    let (cost, axis, bin) = best?;
    let parent_area = info.bounds.half_area().max(f32::MIN_POSITIVE);
    let split_cost = TRAVERSAL_COST + cost / parent_area;
    if n <= MAX_LEAF && split_cost >= leaf.blocks(info.weight) {
        return None;
    }
    // Each side's bounds and weight are its bins': the union and sum of exactly what the
    // partition below sends there.
    let side = |bins_of_side: std::ops::Range<usize>| {
        let mut info = Info::EMPTY;
        for b in bins_of_side {
            info.bounds = info.bounds.union(bins.boxes[axis][b]);
            info.weight += bins.counts[axis][b] as usize;
        }
        info
    };
    let (mut left, mut right) = (side(0..bin + 1), side(bin + 1..nbins));
    let goes_left = |r: &PrimRef| binner.bins(r.c2())[axis] <= bin;
    let (mid, [lbinned, rbinned]) = if n <= SMALL_PARTITION {
        let mid = partition_small(refs, goes_left);
        refs[..mid].iter().for_each(|r| left.cbounds.grow(r.c2(), r.c2()));
        refs[mid..].iter().for_each(|r| right.cbounds.grow(r.c2(), r.c2()));
        (mid, [None, None])
    } else if n < FUSED_BINNING {
        // Gather each side's centroid bounds on the way.
        let (lc, rc) = (&mut left.cbounds, &mut right.cbounds);
        (partition(refs, goes_left, |c, _| lc.grow(c, c), |c, _| rc.grow(c, c)), [None, None])
    } else {
        // Bin each side for its own split (see `Binned`), over a range that holds its centroids.
        let plane = binner.lo[axis] + (bin + 1) as f32 / binner.scale[axis];
        let range = |side: &Info, lo: f32, hi: f32| {
            let (lo2, hi2) = (side.bounds.lo * 2.0, side.bounds.hi * 2.0);
            let mut r = Box4 { lo: lo2.max(info.cbounds.lo), hi: hi2.min(info.cbounds.hi) };
            r.lo[axis] = r.lo[axis].max(lo);
            r.hi[axis] = r.hi[axis].min(hi);
            r
        };
        left.cbounds = range(&left, f32::NEG_INFINITY, plane);
        right.cbounds = range(&right, plane, f32::INFINITY);
        let (lb, rb) = (Binner::<BINS>::over(left.cbounds, BINS), Binner::<BINS>::over(right.cbounds, BINS));
        let (mut lbins, mut rbins) = (Bins::empty(), Bins::empty());
        let mid = partition(refs, goes_left, |c, r| lbins.add(lb.bins(c), r), |c, r| rbins.add(rb.bins(c), r));
        let binned = |binner, bins| Some(Box::new(Binned { binner, bins }));
        (mid, [binned(lb, lbins), binned(rb, rbins)])
    };
    let (left, right) = (Half { info: left, binned: lbinned }, Half { info: right, binned: rbinned });
    (mid > 0 && mid < n).then_some((mid, left, right))
}

/// Partitions a small `refs` (at most [`SMALL_PARTITION`]) by `goes_left` through a buffer,
/// without a branch per reference: each is written to both the next left and the next right
/// slot, and only one of the two cursors moves. The left side keeps its order, the right side is
/// reversed. Returns the size of the left side.
#[inline(always)]
fn partition_small(refs: &mut [PrimRef], goes_left: impl Fn(&PrimRef) -> bool) -> usize {
    let n = refs.len();
    debug_assert!(n <= SMALL_PARTITION);
    let mut tmp = [std::mem::MaybeUninit::<PrimRef>::uninit(); SMALL_PARTITION];
    let (mut l, mut r) = (0usize, n);
    for x in refs.iter() {
        // Slots `l..r` are free: writing both of their ends leaves every placed reference be.
        tmp[l].write(*x);
        tmp[r - 1].write(*x);
        let g = goes_left(x);
        l += g as usize;
        r -= !g as usize;
    }
    for (d, t) in refs.iter_mut().zip(&tmp) {
        // SAFETY: the loop above wrote `tmp[..n]`: the left side to `..l`, the right to `l..n`
        // (`l == r` at the end).
        *d = unsafe { t.assume_init() };
    }
    l
}

/// Hoare partition of `refs` by `goes_left`, showing each reference (with its twice-centroid)
/// once to `on_left` or `on_right`, by the side it ends on; returns the size of the left side.
#[inline(always)]
fn partition(
    refs: &mut [PrimRef],
    goes_left: impl Fn(&PrimRef) -> bool,
    mut on_left: impl FnMut(Vec4, &PrimRef),
    mut on_right: impl FnMut(Vec4, &PrimRef),
) -> usize {
    let (mut i, mut j) = (0usize, refs.len());
    loop {
        while i < j && goes_left(&refs[i]) {
            on_left(refs[i].c2(), &refs[i]);
            i += 1;
        }
        while i < j && !goes_left(&refs[j - 1]) {
            on_right(refs[j - 1].c2(), &refs[j - 1]);
            j -= 1;
        }
        if i >= j {
            return i;
        }
        refs.swap(i, j - 1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `n` boxes from a small deterministic generator, a few of them large where `big` (as a
    /// ground plane's triangles among a mesh's small ones).
    fn boxes(n: usize, seed: u64, big: bool) -> Vec<Aabb> {
        let mut s = seed;
        let mut next = move || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 40) as f32 / (1u64 << 24) as f32
        };
        (0..n)
            .map(|i| {
                // Along a diagonal, so that the two sides of a split differ on every axis.
                let t = next();
                let c = Vec3::new(100.0 * t * t, 50.0 * t, 20.0 * t) + Vec3::new(next(), next(), next()) * 5.0;
                let e = if big && i % 997 == 0 { Vec3::splat(40.0) } else { Vec3::new(next(), next(), next()) };
                Aabb::new(c - e, c + e)
            })
            .collect()
    }

    /// Checks that `node` covers slots `start..start + count`, its halves the two parts of them
    /// in order, and that its box is exactly the union of its primitives' boxes.
    fn check(node: &BuildNode, boxes: &[Aabb], order: &[u32]) {
        let (start, count) = node.slots();
        let mut union = Aabb::EMPTY;
        for &p in &order[start..start + count] {
            union = union.union(boxes[p as usize]);
        }
        assert_eq!((node.bounds().min, node.bounds().max), (union.min, union.max), "slots {start}..+{count}");
        if let BuildNode::Inner { children, .. } = node {
            let [(a, na), (b, nb)] = [children[0].slots(), children[1].slots()];
            assert!(a == start && b == a + na && na + nb == count && na > 0 && nb > 0);
            children.iter().for_each(|c| check(c, boxes, order));
        }
    }

    #[test]
    fn every_node_is_bounded_exactly_by_its_primitives() {
        // Three times `FUSED_BINNING`: the top nodes' halves are binned by their partition.
        let (f, s) = (FUSED_BINNING, SMALL_PARTITION);
        for (n, seed, big) in [(3 * f, 1, false), (3 * f, 2, true), (1000, 3, true), (s + 1, 4, false), (9, 5, true)] {
            let b = boxes(n, seed, big);
            let mut order = vec![0; n];
            // Every seventh primitive tested alone (a sphere among triangles: weight 4).
            let root = build_tree(n, |i| b[i], 4, |i| i % 7 == 3, &mut order);
            let mut sorted = order.clone();
            sorted.sort();
            assert!(sorted.iter().enumerate().all(|(i, &p)| p as usize == i), "not a permutation");
            check(&root, &b, &order);
        }
    }

    #[test]
    fn the_small_partition_keeps_the_left_in_order_and_reverses_the_right() {
        for n in [1, 2, 3, 17, SMALL_PARTITION] {
            let mut refs: Vec<PrimRef> = (0..n)
                .map(|i| PrimRef { lo: Vec4::new(0.0, 0.0, 0.0, f32::from_bits(i as u32)), hi: Vec4::ONE })
                .collect();
            let goes_left = |r: &PrimRef| r.index() % 3 != 1;
            let mid = partition_small(&mut refs, goes_left);
            let got: Vec<u32> = refs.iter().map(|r| r.index()).collect();
            let left: Vec<u32> = (0..n as u32).filter(|i| i % 3 != 1).collect();
            let right: Vec<u32> = (0..n as u32).rev().filter(|i| i % 3 == 1).collect();
            assert_eq!(mid, left.len(), "n = {n}");
            assert_eq!(got, [left, right].concat(), "n = {n}");
        }
    }
}
