//! The objects the top-level BVH holds: a shape (a shared mesh or a sphere), its material, and an
//! optional transform (absent for the identity, so untransformed objects pay nothing per ray).

use super::mesh::Mesh;
use super::sphere::intersect_sphere;
use super::transform::Transform;
use super::{Ray, Tolerance};
use crate::accel::aabb::Aabb;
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
        match &self.transform {
            None => local,
            Some(_) if local.is_empty() => local,
            Some(x) => local.corners().iter().fold(Aabb::EMPTY, |b, &p| b.grow(x.point_to_world(p))),
        }
    }

    #[inline]
    fn local_ray(&self, ray: &Ray) -> (Vec3, Vec3) {
        match &self.transform {
            None => (ray.o, ray.d),
            Some(x) => (x.point_to_object(ray.o), x.vector_to_object(ray.d)),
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

    /// World-space unit geometric and shading normals at a hit point `p_world` of `ray`.
    pub fn normals(&self, ray: &Ray, hit: &ObjectHit) -> (Vec3, Vec3) {
        let (ng, ns) = match &self.shape {
            Shape::Mesh(m) => m.normals_at(&super::mesh::MeshHit { t: hit.t, slot: hit.slot, u: hit.u, v: hit.v }),
            Shape::Sphere { center, .. } => {
                let (o, d) = self.local_ray(ray);
                let n = (o + d * hit.t - *center).normalize_or_zero();
                (n, n)
            }
        };
        match &self.transform {
            None => (ng, ns),
            Some(x) => (x.normal_to_world(ng).normalize_or_zero(), x.normal_to_world(ns).normalize_or_zero()),
        }
    }
}
