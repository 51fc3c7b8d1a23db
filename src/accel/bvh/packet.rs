//! Packet traversal: the rays of a [`RayPacket`] walk the BVH together. A node's eight boxes are
//! tested against every lane still in play; a child is entered when any lane enters it, carrying
//! the mask of the lanes that do, so that leaves test only those. Each lane's slab test is the
//! single-ray test's arithmetic in floats, so a lane enters the boxes its own ray would, and
//! also those it meets only at its origin (an exit at exactly `-0`), which the single-ray walk's
//! integer comparison skips and where no hit can lie. The lanes are the packet's rays, in either
//! build of [`Lanes`] (the same operations, so the same nodes and the same bits: the slab test
//! uses no fused operation).

use super::{Bvh, Stack};
use crate::accel::lanes::{Lanes, Ray8};
use crate::accel::node::{Child, WIDTH};
use crate::geometry::packet::RayPacket;

/// What a packet's walk does at each leaf it enters (the packet form of [`super::Leaf`]): tests
/// the primitives in slots `first..first + count` against the lanes `lanes`, may shrink their
/// `tmax` (closest hit), and returns the lanes it has finished with (any hit: the ones found
/// occluded), which take no further part. The meshes and the scene implement it on types of
/// their own, whose `#[inline(always)]` visit puts their tests inside the walk and so in its AVX2
/// build (a closure would be a function of its own, compiled without AVX, its every lane
/// operation a call).
pub trait PacketLeaf<L: Lanes> {
    fn visit(&mut self, first: usize, count: usize, lanes: u32, tmax: &mut L) -> u32;
}

impl Bvh {
    /// Visits every leaf that some lane of `active` enters (before its `tmax`), calling
    /// `leaf.visit(first_slot, count, lanes, &mut tmax)` with the lanes that enter it
    /// ([`PacketLeaf`]); the lanes it returns take no further part. Leaves are visited nearest
    /// first (by the distance of the lowest lane that enters them) when `NEAREST_FIRST`. `r` is
    /// `p`'s rays in the lanes `L` ([`Ray8::of_packet`]).
    #[inline(always)]
    pub fn traverse_packet<const NEAREST_FIRST: bool, L: Lanes, F: PacketLeaf<L>>(
        &self,
        p: &RayPacket,
        r: &Ray8<L>,
        active: u32,
        tmax: &mut L,
        leaf: &mut F,
    ) {
        let mut active = active & p.finite();
        if self.nodes.is_empty() || active == 0 {
            return;
        }
        let inv = recip8(&r.d);
        let o = r.o;
        let mut room = Stack::storage();
        let mut stack = Stack::<(Child, u32, L)>::new(&mut room);
        let (mut cur, mut lanes) = (Child::ROOT, active);
        loop {
            if cur.count > 0 {
                active &= !leaf.visit(cur.index as usize, cur.count as usize, lanes, tmax);
                if active == 0 {
                    return;
                }
            } else {
                let n = self.node(cur);
                // Entered children: (slot, lanes, entry distance of the first of them).
                let mut hits = [(0usize, 0u32, 0.0f32); WIDTH];
                let mut enters = [L::splat(0.0); WIDTH];
                let mut k = 0;
                for i in 0..WIDTH {
                    if n.b[0][i] > n.b[3][i] {
                        continue; // empty slot
                    }
                    let (x0, x1) = slab(n.b[0][i], n.b[3][i], o[0], inv[0]);
                    let (y0, y1) = slab(n.b[1][i], n.b[4][i], o[1], inv[1]);
                    let (z0, z1) = slab(n.b[2][i], n.b[5][i], o[2], inv[2]);
                    let enter = x0.max(y0).max(z0.max(L::splat(0.0)));
                    let exit = x1.min(y1).min(z1.min(*tmax));
                    let m = L::bits(enter.le(exit)) & lanes;
                    if m != 0 {
                        let first = m.trailing_zeros() as usize;
                        hits[k] = (i, m, enter.to_array()[first]);
                        enters[k] = enter;
                        k += 1;
                    }
                }
                if k > 0 {
                    // Sort the entered children by decreasing distance; visit the last.
                    let mut order: [usize; WIDTH] = std::array::from_fn(|i| i);
                    if NEAREST_FIRST {
                        for a in 1..k {
                            let mut j = a;
                            while j > 0 && hits[order[j - 1]].2 < hits[order[j]].2 {
                                order.swap(j - 1, j);
                                j -= 1;
                            }
                        }
                    }
                    for &h in &order[..k - 1] {
                        let (i, m, _) = hits[h];
                        stack.push((n.kids[i], m, enters[h]));
                    }
                    let (i, m, _) = hits[order[k - 1]];
                    (cur, lanes) = (n.kids[i], m);
                    continue;
                }
            }
            // Pop the next entry that some lane still reaches before its closest hit.
            loop {
                let Some((c, m, enter)) = stack.pop() else { return };
                let m = m & active & L::bits(enter.le(*tmax));
                if m != 0 {
                    (cur, lanes) = (c, m);
                    break;
                }
            }
        }
    }
}

/// The distances, nearer and farther, at which each lane (origin `o`, reciprocal direction
/// `inv` on one axis) crosses the planes `lo` and `hi` of a box on that axis.
#[inline(always)]
fn slab<L: Lanes>(lo: f32, hi: f32, o: L, inv: L) -> (L, L) {
    let t0 = L::splat(lo).sub(o).mul(inv);
    let t1 = L::splat(hi).sub(o).mul(inv);
    (t0.min(t1), t0.max(t1))
}

/// `1 / d` of every lane's direction, infinities clamped to the largest finite value (so that
/// a ray lying exactly in a box's face plane gives `0 * big = 0` in the slab test rather than
/// `0 * inf = NaN`).
#[inline(always)]
fn recip8<L: Lanes>(d: &[L; 3]) -> [L; 3] {
    let big = L::splat(f32::MAX);
    let neg = L::splat(-f32::MAX);
    let one = L::splat(1.0);
    // `Vec4::clamp` is `max` then `min`, as here.
    [one.div(d[0]).max(neg).min(big), one.div(d[1]).max(neg).min(big), one.div(d[2]).max(neg).min(big)]
}
