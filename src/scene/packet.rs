//! Packet queries on a [`Scene`]: the closest hits and the occlusion of up to eight rays at once.
//!
//! The packet walks the top-level BVH together (a lone object, such as a small scene merged into
//! one mesh, needs none), and each object it reaches is tested with the lanes that reach it:
//! meshes walk their own BVH with the packet, in object space for moving or transformed
//! objects, and spheres lane by lane. Each lane gets what [`Scene::intersect`] and
//! [`Scene::occluded`] give its ray.
//!
//! The walks compute in eight lanes ([`Lanes`]): where the CPU has AVX2 and FMA, in one AVX
//! register, through a function compiled for them (one call per packet); else in two SSE
//! registers. Both builds run the same operations, so they visit the same nodes and give the
//! same bits (the AVX2 build halves the instructions of the box and triangle tests).

use super::{Hit, Scene};
use crate::accel::bvh::PacketLeaf;
use crate::accel::lanes::{Lanes, Ray8};
use crate::geometry::Tolerance;
use crate::geometry::object::{Object, ObjectHit};
use crate::geometry::packet::{F8, LANES, PacketHits, RayPacket, lanes};

impl Scene {
    /// [`Scene::intersect`] (without a distance limit) for each active lane of `p`.
    #[inline]
    pub fn intersect_packet(&self, p: &RayPacket, cull: bool) -> [Option<Hit>; LANES] {
        #[cfg(target_arch = "x86_64")]
        if crate::accel::bvh::has_avx2_fma() {
            // SAFETY: the CPU has AVX2 and FMA.
            return unsafe { self.intersect_packet_avx2(p, cull) };
        }
        self.intersect_packet_in::<F8>(p, cull)
    }

    /// [`Scene::intersect_packet`] compiled for AVX2 and FMA, its lanes in one AVX register.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn intersect_packet_avx2(&self, p: &RayPacket, cull: bool) -> [Option<Hit>; LANES] {
        self.intersect_packet_in::<crate::accel::lanes::Avx8>(p, cull)
    }

    /// [`Scene::intersect_packet`] in the lanes `L` (either build: the same bits).
    #[inline(always)]
    pub(super) fn intersect_packet_in<L: Lanes>(&self, p: &RayPacket, cull: bool) -> [Option<Hit>; LANES] {
        let r = Ray8::<L>::of_packet(p);
        let mut out = [None; LANES];
        let tol = self.tolerance.culling(cull);
        let mut tmax = [f32::INFINITY; LANES];
        if !self.planes.is_empty() {
            for i in lanes(p.active) {
                out[i] = self.nearest_plane(&p.rays[i], f32::INFINITY, tol);
                tmax[i] = out[i].map_or(f32::INFINITY, |h| h.t);
            }
        }
        let mut tmax = L::from_array(tmax);
        match &self.objects[..] {
            [] => {}
            [only] => record(&mut out, &only.intersect_packet(p, &r, p.active, tmax, tol), 0, &mut tmax),
            objects => {
                let mut leaf = Closest { objects, p, r: &r, tol, out: &mut out };
                self.tlas.traverse_packet::<true, L, _>(p, &r, p.active, &mut tmax, &mut leaf);
            }
        }
        out
    }

    /// The mask of the active lanes of `p` that [`Scene::occluded`] finds blocked before their
    /// `tmax`.
    #[inline]
    pub fn occluded_packet(&self, p: &RayPacket, tmax: &[f32; LANES]) -> u32 {
        #[cfg(target_arch = "x86_64")]
        if crate::accel::bvh::has_avx2_fma() {
            // SAFETY: the CPU has AVX2 and FMA.
            return unsafe { self.occluded_packet_avx2(p, tmax) };
        }
        self.occluded_packet_in::<F8>(p, tmax)
    }

    /// [`Scene::occluded_packet`] compiled for AVX2 and FMA, its lanes in one AVX register.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn occluded_packet_avx2(&self, p: &RayPacket, tmax: &[f32; LANES]) -> u32 {
        self.occluded_packet_in::<crate::accel::lanes::Avx8>(p, tmax)
    }

    /// [`Scene::occluded_packet`] in the lanes `L` (either build: the same lanes).
    #[inline(always)]
    pub(super) fn occluded_packet_in<L: Lanes>(&self, p: &RayPacket, tmax: &[f32; LANES]) -> u32 {
        let tol = self.tolerance;
        let r = Ray8::<L>::of_packet(p);
        let blocked = lanes(p.active).filter(|&i| self.plane_blocks(&p.rays[i], tmax[i])).fold(0, |m, i| m | 1 << i);
        let (active, mut tmax) = (p.active & !blocked, L::from_array(*tmax));
        match &self.objects[..] {
            [] => blocked,
            [only] => blocked | only.occluded_packet(p, &r, active, tmax, tol),
            objects => {
                let mut leaf = Blocked { objects, p, r: &r, tol, blocked: 0 };
                self.tlas.traverse_packet::<false, L, _>(p, &r, active, &mut tmax, &mut leaf);
                blocked | leaf.blocked
            }
        }
    }
}

/// Records the hits `h` on object `index` in `out` and shortens their lanes' rays.
#[inline(always)]
fn record<L: Lanes>(out: &mut [Option<Hit>; LANES], h: &PacketHits, index: usize, tmax: &mut L) {
    *tmax = L::blend(h.mask, L::from_array(h.t), *tmax);
    for i in lanes(h.mask) {
        let local = ObjectHit { t: h.t[i], slot: h.slot[i], u: h.u[i], v: h.v[i] };
        out[i] = Some(Hit { t: h.t[i], index: index as u32, plane: false, local });
    }
}

/// The closest hits of a packet at the leaves of the top-level BVH (objects).
struct Closest<'a, L> {
    objects: &'a [Object],
    p: &'a RayPacket,
    r: &'a Ray8<L>,
    tol: Tolerance,
    out: &'a mut [Option<Hit>; LANES],
}

impl<L: Lanes> PacketLeaf<L> for Closest<'_, L> {
    #[inline(always)]
    fn visit(&mut self, first: usize, count: usize, live: u32, tmax: &mut L) -> u32 {
        for (index, obj) in self.objects.iter().enumerate().skip(first).take(count) {
            let h = obj.intersect_packet(self.p, self.r, live, *tmax, self.tol);
            if h.mask != 0 {
                record(self.out, &h, index, tmax);
            }
        }
        0
    }
}

/// The occlusion of a packet at the leaves of the top-level BVH: the lanes found blocked so far.
struct Blocked<'a, L> {
    objects: &'a [Object],
    p: &'a RayPacket,
    r: &'a Ray8<L>,
    tol: Tolerance,
    blocked: u32,
}

impl<L: Lanes> PacketLeaf<L> for Blocked<'_, L> {
    #[inline(always)]
    fn visit(&mut self, first: usize, count: usize, live: u32, tmax: &mut L) -> u32 {
        let mut done = 0u32;
        for obj in &self.objects[first..first + count] {
            done |= obj.occluded_packet(self.p, self.r, live & !done, *tmax, self.tol);
            if live & !done == 0 {
                break;
            }
        }
        self.blocked |= done;
        done
    }
}
