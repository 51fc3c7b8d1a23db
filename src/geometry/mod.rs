//! Shapes and how rays meet them: rays, triangles, spheres, planes, meshes, and the transformed
//! objects (instances) that the top-level BVH holds.

pub mod interaction;
pub mod mesh;
pub mod object;
pub mod packet;
pub mod plane;
pub mod sphere;
pub mod transform;
pub mod triangle;

use glam::Vec3;

/// A ray `o + t*d` at a moment `time` of the shutter interval [0, 1). `d` need not be unit
/// length in object space; world rays are normalised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    pub o: Vec3,
    pub d: Vec3,
    pub time: f32,
}

impl Ray {
    /// A ray at time 0.
    pub fn new(o: Vec3, d: Vec3) -> Self {
        Ray { o, d, time: 0.0 }
    }
    /// A ray at the same moment as `self` (secondary rays share their camera sample's time).
    #[inline]
    pub fn spawn(&self, o: Vec3, d: Vec3) -> Ray {
        Ray { o, d, time: self.time }
    }
    #[inline]
    pub fn at(&self, t: f32) -> Vec3 {
        self.o + self.d * t
    }
}

/// The tolerances of intersection tests, from the scene's `IntersectionTestEpsilon`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    /// Hits closer than this along the ray are ignored.
    pub t_min: f32,
    /// Barycentric slack: a hit this far outside an edge still counts (closes cracks between triangles).
    pub edge: f32,
    /// Ignore surfaces whose front faces away from the ray (back-face culling).
    pub cull_backfaces: bool,
}

impl Tolerance {
    pub fn new(eps: f32) -> Self {
        Tolerance { t_min: eps, edge: eps, cull_backfaces: false }
    }

    /// The same tolerance with back-face culling on or off.
    pub fn culling(self, cull_backfaces: bool) -> Self {
        Tolerance { cull_backfaces, ..self }
    }
}
