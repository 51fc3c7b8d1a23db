//! Packet queries on a [`Scene`]: the closest hits and the occlusion of up to eight rays at once.
//!
//! A scene whose finite objects were merged into one untransformed, unmoving mesh (every small
//! scene) walks that mesh's BVH with the whole packet; other scenes answer lane by lane with the
//! single-ray queries. Either way each lane gets what [`Scene::intersect`] and
//! [`Scene::occluded`] give its ray.

use super::{Hit, Scene};
use crate::geometry::mesh::Mesh;
use crate::geometry::object::{ObjectHit, Shape};
use crate::geometry::packet::{F8, LANES, RayPacket, lanes};
use glam::Vec3;

impl Scene {
    /// The one mesh that holds every finite object, when it needs no transform or motion.
    #[inline]
    fn lone_mesh(&self) -> Option<&Mesh> {
        match &self.objects[..] {
            [only] if only.transform.is_none() && only.motion == Vec3::ZERO => match &only.shape {
                Shape::Mesh(m) => Some(m),
                Shape::Sphere { .. } => None,
            },
            _ => None,
        }
    }

    /// [`Scene::intersect`] (without a distance limit) for each active lane of `p`.
    #[inline(always)]
    pub fn intersect_packet(&self, p: &RayPacket, cull: bool) -> [Option<Hit>; LANES] {
        let mut out = [None; LANES];
        let Some(mesh) = self.lone_mesh() else {
            for i in lanes(p.active) {
                out[i] = self.intersect(&p.rays[i], f32::INFINITY, cull);
            }
            return out;
        };
        let tol = self.tolerance.culling(cull);
        let mut tmax = [f32::INFINITY; LANES];
        if !self.planes.is_empty() {
            for i in lanes(p.active) {
                out[i] = self.nearest_plane(&p.rays[i], f32::INFINITY, tol);
                tmax[i] = out[i].map_or(f32::INFINITY, |h| h.t);
            }
        }
        let h = mesh.intersect_packet(p, p.active, F8::from_array(tmax), tol);
        for i in lanes(h.mask) {
            let local = ObjectHit { t: h.t[i], slot: h.slot[i], u: h.u[i], v: h.v[i] };
            out[i] = Some(Hit { t: h.t[i], index: 0, plane: false, local });
        }
        out
    }

    /// The mask of the active lanes of `p` that [`Scene::occluded`] finds blocked before their
    /// `tmax`.
    #[inline(always)]
    pub fn occluded_packet(&self, p: &RayPacket, tmax: &[f32; LANES]) -> u32 {
        let Some(mesh) = self.lone_mesh() else {
            return lanes(p.active).filter(|&i| self.occluded(&p.rays[i], tmax[i])).fold(0, |m, i| m | 1 << i);
        };
        let blocked = lanes(p.active).filter(|&i| self.plane_blocks(&p.rays[i], tmax[i])).fold(0, |m, i| m | 1 << i);
        blocked | mesh.occluded_packet(p, p.active & !blocked, F8::from_array(*tmax), self.tolerance)
    }
}
