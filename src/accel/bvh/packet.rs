//! Packet traversal: the rays of a [`RayPacket`] walk the BVH together. A node's eight boxes are
//! tested against every lane still in play; a child is entered when any lane enters it, carrying
//! the mask of the lanes that do, so that leaves test only those. Each lane's slab test is the
//! single-ray test's arithmetic in floats, so a lane enters the boxes its own ray would, and
//! also those it meets only at its origin (an exit at exactly `-0`), which the single-ray walk's
//! integer comparison skips and where no hit can lie.

use super::{Bvh, Stack};
use crate::accel::node::{Child, WIDTH};
use crate::geometry::packet::{F8, RayPacket, V8};

impl Bvh {
    /// Visits every leaf that some lane of `active` enters (before its `tmax`), calling
    /// `leaf(first_slot, count, lanes, &mut tmax)` with the lanes that enter it. `leaf` may
    /// shrink lanes' `tmax` (closest hit) and returns the lanes it has finished with (any hit:
    /// the ones found occluded), which take no further part. Leaves are visited nearest first
    /// (by the distance of the lowest lane that enters them) when `NEAREST_FIRST`.
    #[inline(always)]
    pub fn traverse_packet<const NEAREST_FIRST: bool, F>(&self, p: &RayPacket, active: u32, tmax: &mut F8, mut leaf: F)
    where
        F: FnMut(usize, usize, u32, &mut F8) -> u32,
    {
        let mut active = active & p.finite();
        if self.nodes.is_empty() || active == 0 {
            return;
        }
        let inv = recip8(&p.d.0);
        let o = p.o.0;
        let mut room = Stack::storage();
        let mut stack = Stack::<(Child, u32, F8)>::new(&mut room);
        let (mut cur, mut lanes) = (Child::ROOT, active);
        loop {
            if cur.count > 0 {
                active &= !leaf(cur.index as usize, cur.count as usize, lanes, tmax);
                if active == 0 {
                    return;
                }
            } else {
                let n = self.node(cur);
                // Entered children: (slot, lanes, entry distance of the first of them).
                let mut hits = [(0usize, 0u32, 0.0f32); WIDTH];
                let mut enters = [F8::ZERO; WIDTH];
                let mut k = 0;
                for i in 0..WIDTH {
                    if n.b[0][i] > n.b[3][i] {
                        continue; // empty slot
                    }
                    let slab = |axis: usize| {
                        let t0 = (F8::splat(n.b[axis][i]) - o[axis]) * inv.0[axis];
                        let t1 = (F8::splat(n.b[axis + 3][i]) - o[axis]) * inv.0[axis];
                        (t0.min(t1), t0.max(t1))
                    };
                    let ((x0, x1), (y0, y1), (z0, z1)) = (slab(0), slab(1), slab(2));
                    let enter = x0.max(y0).max(z0.max(F8::ZERO));
                    let exit = x1.min(y1).min(z1.min(*tmax));
                    let m = enter.le(exit).bits() & lanes;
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
                let m = m & active & enter.le(*tmax).bits();
                if m != 0 {
                    (cur, lanes) = (c, m);
                    break;
                }
            }
        }
    }
}

/// `1 / d` of every lane's direction, infinities clamped to the largest finite value (so that
/// a ray lying exactly in a box's face plane gives `0 * big = 0` in the slab test rather than
/// `0 * inf = NaN`).
#[inline(always)]
fn recip8(d: &[F8; 3]) -> V8 {
    let big = F8::splat(f32::MAX);
    let neg = F8::splat(-f32::MAX);
    let one = F8::splat(1.0);
    // `Vec4::clamp` is `max` then `min`, as here.
    V8(d.map(|a| (one / a).max(neg).min(big)))
}
