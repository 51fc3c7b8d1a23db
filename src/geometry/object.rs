//! The objects the top-level BVH holds: a shape (a shared mesh or a sphere), its material, and an
//! optional transform (absent for the identity, so untransformed objects pay nothing per ray).

use super::interaction::LocalGeometry;
use super::mesh::Mesh;
use super::packet::{PacketHits, RayPacket, lanes};
use super::sphere::{intersect_sphere, sphere_geometry, sphere_normal};
use super::transform::Transform;
use super::{Ray, Tolerance};
use crate::accel::aabb::Aabb;
use crate::accel::lanes::{Lanes, Ray8};
use glam::Vec3;
use std::sync::Arc;

#[derive(Debug, Clone)]
pub enum Shape {
    Mesh(Arc<Mesh>),
    Sphere { center: Vec3, radius: f32 },
}

#[derive(Debug, Clone)]
pub struct Object {
    pub shape: Shape,
    /// Index into the scene's materials.
    pub material: u32,
    pub transform: Option<Transform>,
    /// World-space translation over the shutter interval (`MotionBlur`): at time `t` the object
    /// sits `t * motion` away from where its transform puts it.
    pub motion: Vec3,
}

/// Where on an object a ray landed, in the object's space (`slot` and `u`, `v` for meshes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectHit {
    pub t: f32,
    pub slot: u32,
    pub u: f32,
    pub v: f32,
}

impl Object {
    /// Triangles of the shape (0 for spheres).
    pub fn triangle_count(&self) -> usize {
        match &self.shape {
            Shape::Mesh(m) => m.triangle_count(),
            Shape::Sphere { .. } => 0,
        }
    }

    /// The material at a hit: the mesh's own per-triangle material if it has them.
    #[inline]
    pub fn material_at(&self, slot: u32) -> u32 {
        match &self.shape {
            Shape::Mesh(m) => m.material_at(slot).unwrap_or(self.material),
            Shape::Sphere { .. } => self.material,
        }
    }

    /// World-space bounds.
    pub fn bounds(&self) -> Aabb {
        let local = match &self.shape {
            Shape::Mesh(m) => m.bounds(),
            Shape::Sphere { center, radius } => Aabb::new(center - Vec3::splat(*radius), center + Vec3::splat(*radius)),
        };
        let world = match &self.transform {
            None => local,
            Some(_) if local.is_empty() => local,
            Some(x) => local.corners().iter().fold(Aabb::EMPTY, |b, &p| b.grow(x.point_to_world(p))),
        };
        // Bounded over the whole shutter interval.
        if self.motion == Vec3::ZERO || world.is_empty() {
            world
        } else {
            world.union(Aabb::new(world.min + self.motion, world.max + self.motion))
        }
    }

    #[inline]
    fn local_ray(&self, ray: &Ray) -> (Vec3, Vec3) {
        let o = if self.motion == Vec3::ZERO { ray.o } else { ray.o - self.motion * ray.time };
        match &self.transform {
            None => (o, ray.d),
            Some(x) => (x.point_to_object(o), x.vector_to_object(ray.d)),
        }
    }

    #[inline]
    pub fn intersect(&self, ray: &Ray, tmax: f32, tol: Tolerance) -> Option<ObjectHit> {
        let (o, d) = self.local_ray(ray);
        match &self.shape {
            Shape::Mesh(m) => m.intersect(o, d, tmax, tol).map(|h| ObjectHit { t: h.t, slot: h.slot, u: h.u, v: h.v }),
            Shape::Sphere { center, radius } => {
                intersect_sphere(*center, *radius, o, d, tmax, tol).map(|t| ObjectHit { t, slot: 0, u: 0.0, v: 0.0 })
            }
        }
    }

    #[inline]
    pub fn occluded(&self, ray: &Ray, tmax: f32, tol: Tolerance) -> bool {
        let (o, d) = self.local_ray(ray);
        match &self.shape {
            Shape::Mesh(m) => m.occluded(o, d, tmax, tol),
            Shape::Sphere { center, radius } => intersect_sphere(*center, *radius, o, d, tmax, tol).is_some(),
        }
    }

    /// The lanes `live` of `p` in the object's space, or `None` when that is world space (the
    /// object neither moves nor is transformed). Each lane goes through [`Object::local_ray`],
    /// so a lane's local ray is its single ray's bit for bit.
    #[inline(always)]
    fn local_packet(&self, p: &RayPacket, live: u32) -> Option<RayPacket> {
        if self.motion == Vec3::ZERO && self.transform.is_none() {
            return None;
        }
        let mut rays = p.rays;
        for i in lanes(live) {
            (rays[i].o, rays[i].d) = self.local_ray(&p.rays[i]);
        }
        Some(RayPacket::of(rays, live))
    }

    /// [`Object::intersect`] for the lanes `live` of a packet `p`, each before its `tmax`; `r`
    /// is `p`'s rays in the lanes `L` ([`Ray8::of_packet`]).
    #[inline(always)]
    pub fn intersect_packet<L: Lanes>(
        &self,
        p: &RayPacket,
        r: &Ray8<L>,
        live: u32,
        tmax: L,
        tol: Tolerance,
    ) -> PacketHits {
        let local = self.local_packet(p, live);
        match (&self.shape, &local) {
            (Shape::Mesh(m), None) => m.intersect_packet(p, r, live, tmax, tol),
            (Shape::Mesh(m), Some(q)) => m.intersect_packet(q, &Ray8::of_packet(q), live, tmax, tol),
            (Shape::Sphere { center, radius }, _) => {
                sphere_packet(*center, *radius, local.as_ref().unwrap_or(p), live, tmax, tol)
            }
        }
    }

    /// The mask of the lanes `live` of a packet that [`Object::occluded`] finds blocked before
    /// their `tmax`.
    #[inline(always)]
    pub fn occluded_packet<L: Lanes>(&self, p: &RayPacket, r: &Ray8<L>, live: u32, tmax: L, tol: Tolerance) -> u32 {
        let local = self.local_packet(p, live);
        match (&self.shape, &local) {
            (Shape::Mesh(m), None) => m.occluded_packet(p, r, live, tmax, tol),
            (Shape::Mesh(m), Some(q)) => m.occluded_packet(q, &Ray8::of_packet(q), live, tmax, tol),
            (Shape::Sphere { center, radius }, _) => {
                sphere_packet(*center, *radius, local.as_ref().unwrap_or(p), live, tmax, tol).mask
            }
        }
    }

    /// World-space unit geometric and shading normals at a hit point `p_world` of `ray`.
    #[inline(always)]
    pub fn normals(&self, ray: &Ray, hit: &ObjectHit) -> (Vec3, Vec3) {
        let (ng, ns) = match &self.shape {
            Shape::Mesh(m) => {
                let (o, d) = self.local_ray(ray);
                m.normals_at(&super::mesh::MeshHit { t: hit.t, slot: hit.slot, u: hit.u, v: hit.v }, o, d)
            }
            Shape::Sphere { center, .. } => {
                let (o, d) = self.local_ray(ray);
                let n = sphere_normal(*center, o, d, hit.t);
                (n, n)
            }
        };
        match &self.transform {
            None => (ng, ns),
            Some(x) => (x.normal_to_world(ng).normalize_or_zero(), x.normal_to_world(ns).normalize_or_zero()),
        }
    }

    /// The surface at a hit of `ray`: in the object's space (`p` there; on a merged mesh, in the
    /// space of the object its slot came from: [`super::mesh::Mesh::space_at`]), with normals
    /// and tangents carried to the world.
    #[inline(always)]
    pub fn geometry(&self, ray: &Ray, hit: &ObjectHit) -> LocalGeometry {
        let (o, d) = self.local_ray(ray);
        let g = match &self.shape {
            Shape::Mesh(m) => {
                m.geometry_at(&super::mesh::MeshHit { t: hit.t, slot: hit.slot, u: hit.u, v: hit.v }, o, d)
            }
            Shape::Sphere { center, radius } => sphere_geometry(*center, *radius, o, d, hit.t),
        };
        match &self.transform {
            None => match &self.shape {
                // A merged mesh's slot from a textured object with a space of its own.
                Shape::Mesh(m) => match m.space_at(hit.slot) {
                    Some(x) => LocalGeometry { p: x.point_to_object(g.p), ..g },
                    None => g,
                },
                Shape::Sphere { .. } => g,
            },
            Some(x) => LocalGeometry {
                ng: x.normal_to_world(g.ng).normalize_or_zero(),
                ns: x.normal_to_world(g.ns).normalize_or_zero(),
                dpdu: x.vector_to_world(g.dpdu),
                dpdv: x.vector_to_world(g.dpdv),
                ..g
            },
        }
    }
}

/// The hits of the lanes `live` of `q` on a sphere, lane by lane.
#[inline(always)]
fn sphere_packet<L: Lanes>(center: Vec3, radius: f32, q: &RayPacket, live: u32, tmax: L, tol: Tolerance) -> PacketHits {
    let (mut h, tmax) = (PacketHits::NONE, tmax.to_array());
    for i in lanes(live) {
        if let Some(t) = intersect_sphere(center, radius, q.rays[i].o, q.rays[i].d, tmax[i], tol) {
            (h.t[i], h.mask) = (t, h.mask | 1 << i);
        }
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moving_objects_are_bounded_over_the_shutter_and_hit_where_they_are() {
        let motion = Vec3::new(4.0, 0.0, 0.0);
        let o =
            Object { shape: Shape::Sphere { center: Vec3::ZERO, radius: 1.0 }, material: 0, transform: None, motion };
        let b = o.bounds();
        let tol = Tolerance::new(1e-6);
        for k in 0..=10 {
            let time = k as f32 / 10.0;
            let centre = motion * time;
            // The box contains the sphere at every moment...
            assert!(b.contains(&Aabb::new(centre - Vec3::ONE, centre + Vec3::ONE)));
            // ... and a ray aimed at the moving centre hits it at distance 4.
            let ray = Ray { o: centre + Vec3::new(0.0, 0.0, 5.0), d: -Vec3::Z, time };
            let hit = o.intersect(&ray, f32::INFINITY, tol).unwrap();
            assert!((hit.t - 4.0).abs() < 1e-4, "time {time}: {}", hit.t);
        }
        // At time 0 the sphere is not yet at x = 4.
        let late = Ray { o: Vec3::new(4.0, 0.0, 5.0), d: -Vec3::Z, time: 0.0 };
        assert!(o.intersect(&late, f32::INFINITY, tol).is_none());
    }

    #[test]
    fn transformed_spheres_take_uv_in_their_own_space() {
        use crate::geometry::transform::build;
        // A unit sphere scaled by 2 along x and moved to (10, 0, 0), seen from +z.
        let m = build::translation([10.0, 0.0, 0.0]) * build::scaling([2.0, 1.0, 1.0]);
        let transform = Transform::from_dmat4(m);
        let o = Object {
            shape: Shape::Sphere { center: Vec3::ZERO, radius: 1.0 },
            material: 0,
            transform,
            motion: Vec3::ZERO,
        };
        let ray = Ray::new(Vec3::new(10.0, 0.0, 5.0), -Vec3::Z);
        let hit = o.intersect(&ray, f32::INFINITY, Tolerance::new(1e-6)).unwrap();
        let g = o.geometry(&ray, &hit);
        assert!((g.p - Vec3::Z).length() < 1e-5, "object-space point {}", g.p);
        assert!((g.uv - glam::Vec2::new(0.25, 0.5)).length() < 1e-5);
        assert!((g.ng - Vec3::Z).length() < 1e-5);
        // dp/du at +z is (2 pi, 0, 0) in object space, stretched by the scaling in the world.
        assert!((g.dpdu - Vec3::new(4.0 * std::f32::consts::PI, 0.0, 0.0)).length() < 1e-4, "{}", g.dpdu);
    }

    /// A mirroring transform (`1 -1 1`) flips which way a shape faces in the world: the world
    /// normal is the inverse transpose of the object's, so it stays on the transformed front
    /// side (the side secondary rays are offset to when the viewer is there), for meshes and
    /// ellipsoids alike, and hit points are where the mirrored shape is.
    #[test]
    fn mirroring_transforms_keep_the_front_side() {
        use super::super::mesh::{Mesh, Shading};
        use crate::geometry::transform::build;
        let tol = Tolerance::new(1e-6);
        // A triangle in y = 1 facing +y (counter-clockwise from above) and a unit sphere
        // stretched along x, both mirrored: in the world the triangle lies in y = -1 facing -y.
        let tri = vec![Vec3::new(-1.0, 1.0, -1.0), Vec3::new(0.0, 1.0, 1.0), Vec3::new(1.0, 1.0, -1.0)];
        let (mesh, _) = Mesh::new(tri, vec![[0, 1, 2]], Shading::Flat, None);
        let mirror = build::scaling([1.0, -1.0, 1.0]);
        let shapes = [
            (Shape::Mesh(Arc::new(mesh)), mirror, -1.0),
            (Shape::Sphere { center: Vec3::ZERO, radius: 1.0 }, mirror * build::scaling([2.0, 1.0, 1.0]), -1.0),
        ];
        for (shape, m, y) in shapes {
            let o = Object { shape, material: 0, transform: Transform::from_dmat4(m), motion: Vec3::ZERO };
            let ray = Ray::new(Vec3::new(0.0, -5.0, 0.0), Vec3::Y);
            let hit = o.intersect(&ray, f32::INFINITY, tol).expect("hit from below");
            assert!((ray.at(hit.t).y - y).abs() < 1e-5, "{}", ray.at(hit.t));
            let g = o.geometry(&ray, &hit);
            assert!((g.ng - -Vec3::Y).length() < 1e-5, "world normal {}", g.ng);
            assert!((g.ns - -Vec3::Y).length() < 1e-5, "world shading normal {}", g.ns);
        }
    }
}
