//! Packet queries on a [`Scene`]: the closest hits and the occlusion of up to eight rays at once.
//!
//! The packet walks the top-level BVH together (a lone object, such as a small scene merged into
//! one mesh, needs none), and each object it reaches is tested with the lanes that reach it:
//! meshes walk their own BVH with the packet, in object space for moving or transformed
//! objects, and spheres lane by lane. Each lane gets what [`Scene::intersect`] and
//! [`Scene::occluded`] give its ray.

use super::{Hit, Scene};
use crate::geometry::object::ObjectHit;
use crate::geometry::packet::{F8, LANES, M8, PacketHits, RayPacket, lanes};

impl Scene {
    /// [`Scene::intersect`] (without a distance limit) for each active lane of `p`.
    #[inline(always)]
    pub fn intersect_packet(&self, p: &RayPacket, cull: bool) -> [Option<Hit>; LANES] {
        let mut out = [None; LANES];
        let tol = self.tolerance.culling(cull);
        let mut tmax = [f32::INFINITY; LANES];
        if !self.planes.is_empty() {
            for i in lanes(p.active) {
                out[i] = self.nearest_plane(&p.rays[i], f32::INFINITY, tol);
                tmax[i] = out[i].map_or(f32::INFINITY, |h| h.t);
            }
        }
        let mut tmax = F8::from_array(tmax);
        // Records the hits `h` on object `index` and shortens their lanes' rays.
        let mut record = |h: &PacketHits, index: usize, tmax: &mut F8| {
            *tmax = F8::select(M8::from_bits(h.mask), F8::from_array(h.t), *tmax);
            for i in lanes(h.mask) {
                let local = ObjectHit { t: h.t[i], slot: h.slot[i], u: h.u[i], v: h.v[i] };
                out[i] = Some(Hit { t: h.t[i], index: index as u32, plane: false, local });
            }
        };
        match &self.objects[..] {
            [] => {}
            [only] => record(&only.intersect_packet(p, p.active, tmax, tol), 0, &mut tmax),
            objects => self.tlas.traverse_packet::<true, _>(p, p.active, &mut tmax, |first, count, live, tmax| {
                for (index, obj) in objects.iter().enumerate().skip(first).take(count) {
                    let h = obj.intersect_packet(p, live, *tmax, tol);
                    if h.mask != 0 {
                        record(&h, index, tmax);
                    }
                }
                0
            }),
        }
        out
    }

    /// The mask of the active lanes of `p` that [`Scene::occluded`] finds blocked before their
    /// `tmax`.
    #[inline(always)]
    pub fn occluded_packet(&self, p: &RayPacket, tmax: &[f32; LANES]) -> u32 {
        let tol = self.tolerance;
        let blocked = lanes(p.active).filter(|&i| self.plane_blocks(&p.rays[i], tmax[i])).fold(0, |m, i| m | 1 << i);
        let (active, mut tmax) = (p.active & !blocked, F8::from_array(*tmax));
        match &self.objects[..] {
            [] => blocked,
            [only] => blocked | only.occluded_packet(p, active, tmax, tol),
            objects => {
                let mut hit = 0u32;
                self.tlas.traverse_packet::<false, _>(p, active, &mut tmax, |first, count, live, tmax| {
                    let mut done = 0u32;
                    for obj in &objects[first..first + count] {
                        done |= obj.occluded_packet(p, live & !done, *tmax, tol);
                        if live & !done == 0 {
                            break;
                        }
                    }
                    hit |= done;
                    done
                });
                blocked | hit
            }
        }
    }
}
