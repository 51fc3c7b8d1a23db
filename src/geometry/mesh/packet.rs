//! A mesh's packet queries: the closest hits and the occlusion of the lanes of a [`RayPacket`],
//! walking the mesh's BVH together ([`Bvh::traverse_packet`]). Each lane gets what the single
//! ray's [`Mesh::intersect`] and [`Mesh::occluded`] give it: triangles are tested for all lanes
//! at once with the single-ray test's arithmetic, spheres lane by lane after a packet-wide
//! rejection.
//!
//! The leaves are types of their own ([`PacketLeaf`]), so that their tests are inlined into the
//! walk and computed in its lanes `L` (one AVX register in the AVX2 build).

use super::{Item, Mesh};
use crate::accel::bvh::PacketLeaf;
use crate::accel::lanes::{Lanes, Ray8};
use crate::geometry::Tolerance;
use crate::geometry::packet::{PacketHits, RayPacket, lanes};
use crate::geometry::sphere::{intersect_sphere, sphere_candidates};

impl Mesh {
    /// [`Mesh::intersect`] for the lanes `active` of a packet `r`, each before its `tmax`: every
    /// lane gets the hit its own ray gets (on an exact tie in distance between two primitives,
    /// possibly the other one). `q` is `r`'s rays in the lanes `L` ([`Ray8::of_packet`]).
    #[inline(always)]
    pub fn intersect_packet<L: Lanes>(
        &self,
        r: &RayPacket,
        q: &Ray8<L>,
        active: u32,
        tmax: L,
        tol: Tolerance,
    ) -> PacketHits {
        let mut leaf = Closest { items: &self.items, r, q, tol, best: PacketHits::NONE };
        let mut tmax = tmax;
        self.bvh.traverse_packet::<true, L, _>(r, q, active, &mut tmax, &mut leaf);
        leaf.best.t = tmax.to_array();
        leaf.best
    }

    /// [`Mesh::occluded`] for the lanes `active` of a packet `r`, each up to its `tmax`: the mask
    /// of the lanes something blocks. `q` is `r`'s rays in the lanes `L`.
    #[inline(always)]
    pub fn occluded_packet<L: Lanes>(&self, r: &RayPacket, q: &Ray8<L>, active: u32, tmax: L, tol: Tolerance) -> u32 {
        let mut leaf = Blocked { items: &self.items, r, q, tol, blocked: 0 };
        let mut tmax = tmax;
        self.bvh.traverse_packet::<false, L, _>(r, q, active, &mut tmax, &mut leaf);
        leaf.blocked
    }
}

/// The closest hits of a packet at the leaves of a mesh's BVH.
struct Closest<'a, L> {
    items: &'a [Item],
    r: &'a RayPacket,
    q: &'a Ray8<L>,
    tol: Tolerance,
    best: PacketHits,
}

impl<L: Lanes> PacketLeaf<L> for Closest<'_, L> {
    #[inline(always)]
    fn visit(&mut self, first: usize, count: usize, live: u32, tmax: &mut L) -> u32 {
        let (best, tol) = (&mut self.best, self.tol);
        for item in &self.items[first..first + count] {
            match item {
                Item::Triangles(p) => {
                    for k in 0..p.used() {
                        let (m, t, u, v) = p.triangle(k).hits_packet(self.q, live, *tmax, tol);
                        if m != 0 {
                            *tmax = L::blend(m, t, *tmax);
                            let (u, v) = (u.to_array(), v.to_array());
                            for i in lanes(m) {
                                (best.slot[i], best.u[i], best.v[i]) = (p.slot[k], u[i], v[i]);
                            }
                            best.mask |= m;
                        }
                    }
                }
                Item::Sphere { center, radius, slot } => {
                    let cand = sphere_candidates(*center, *radius, self.r, live);
                    if cand == 0 {
                        continue;
                    }
                    let mut tm = tmax.to_array();
                    for i in lanes(cand) {
                        let ray = &self.r.rays[i];
                        if let Some(t) = intersect_sphere(*center, *radius, ray.o, ray.d, tm[i], tol) {
                            tm[i] = t;
                            (best.slot[i], best.u[i], best.v[i]) = (*slot, 0.0, 0.0);
                            best.mask |= 1 << i;
                        }
                    }
                    *tmax = L::from_array(tm);
                }
            }
        }
        0
    }
}

/// The occlusion of a packet at the leaves of a mesh's BVH: the lanes found blocked so far.
struct Blocked<'a, L> {
    items: &'a [Item],
    r: &'a RayPacket,
    q: &'a Ray8<L>,
    tol: Tolerance,
    blocked: u32,
}

impl<L: Lanes> PacketLeaf<L> for Blocked<'_, L> {
    #[inline(always)]
    fn visit(&mut self, first: usize, count: usize, live: u32, tmax: &mut L) -> u32 {
        let tol = self.tol;
        let mut live = live;
        let mut done = 0u32;
        for item in &self.items[first..first + count] {
            match item {
                Item::Triangles(p) => {
                    for k in 0..p.used() {
                        if live & !done == 0 {
                            break;
                        }
                        done |= p.triangle(k).hits_packet(self.q, live & !done, *tmax, tol).0;
                    }
                }
                Item::Sphere { center, radius, .. } => {
                    let tm = tmax.to_array();
                    for i in lanes(sphere_candidates(*center, *radius, self.r, live & !done)) {
                        let ray = &self.r.rays[i];
                        if intersect_sphere(*center, *radius, ray.o, ray.d, tm[i], tol).is_some() {
                            done |= 1 << i;
                        }
                    }
                }
            }
            live &= !done;
            if live == 0 {
                break;
            }
        }
        self.blocked |= done;
        done
    }
}
