//! Axis-aligned bounding boxes, and a scalar ray-box slab test: the plain reference that the
//! wide BVH's four-box SIMD test (accel/bvh.rs) is checked against in its tests.

use glam::Vec3;

/// An axis-aligned box; `Aabb::EMPTY` contains nothing and is the identity of `union`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    pub const EMPTY: Aabb = Aabb { min: Vec3::splat(f32::INFINITY), max: Vec3::splat(f32::NEG_INFINITY) };

    pub fn new(min: Vec3, max: Vec3) -> Self {
        Aabb { min, max }
    }

    pub fn from_points(points: &[Vec3]) -> Self {
        points.iter().fold(Aabb::EMPTY, |b, &p| b.grow(p))
    }

    #[inline]
    pub fn grow(self, p: Vec3) -> Self {
        Aabb { min: self.min.min(p), max: self.max.max(p) }
    }

    #[inline]
    pub fn union(self, o: Aabb) -> Self {
        Aabb { min: self.min.min(o.min), max: self.max.max(o.max) }
    }

    pub fn is_empty(&self) -> bool {
        !(self.min.x <= self.max.x && self.min.y <= self.max.y && self.min.z <= self.max.z)
    }

    #[inline]
    pub fn centroid(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    #[inline]
    pub fn extent(&self) -> Vec3 {
        (self.max - self.min).max(Vec3::ZERO)
    }

    /// Half the surface area (all the SAH needs is proportionality); 0 for an empty box.
    #[inline]
    pub fn half_area(&self) -> f32 {
        if self.is_empty() {
            return 0.0;
        }
        let e = self.extent();
        e.x * e.y + e.y * e.z + e.z * e.x
    }

    pub fn contains(&self, o: &Aabb) -> bool {
        o.is_empty() || (self.min.cmple(o.min).all() && self.max.cmpge(o.max).all())
    }

    /// The eight corners, for transforming a box.
    pub fn corners(&self) -> [Vec3; 8] {
        let (a, b) = (self.min, self.max);
        [
            Vec3::new(a.x, a.y, a.z),
            Vec3::new(b.x, a.y, a.z),
            Vec3::new(a.x, b.y, a.z),
            Vec3::new(b.x, b.y, a.z),
            Vec3::new(a.x, a.y, b.z),
            Vec3::new(b.x, a.y, b.z),
            Vec3::new(a.x, b.y, b.z),
            Vec3::new(b.x, b.y, b.z),
        ]
    }
}

/// Slab test: the entry distance of the ray into the box if it enters within `[0, tmax]`.
/// `inv_dir` is `1 / dir` per component (infinite components are fine).
#[inline(always)]
pub fn slab(min: Vec3, max: Vec3, org: Vec3, inv_dir: Vec3, tmax: f32) -> Option<f32> {
    let t0 = (min - org) * inv_dir;
    let t1 = (max - org) * inv_dir;
    let near = t0.min(t1).max_element().max(0.0);
    let far = t0.max(t1).min_element().min(tmax);
    if near <= far { Some(near) } else { None }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn union_grow_and_area() {
        let b = Aabb::EMPTY.grow(Vec3::ZERO).grow(Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(b.half_area(), 2.0 + 6.0 + 3.0);
        assert!(Aabb::EMPTY.is_empty());
        assert_eq!(Aabb::EMPTY.half_area(), 0.0);
        assert_eq!(Aabb::EMPTY.union(b), b);
        assert!(b.contains(&Aabb::new(Vec3::splat(0.5), Vec3::splat(1.0))));
    }

    #[test]
    fn slab_hits_misses_and_axis_parallel_rays() {
        let (lo, hi) = (Vec3::splat(-1.0), Vec3::splat(1.0));
        let d = Vec3::new(0.0, 0.0, -1.0);
        let inv = d.recip();
        assert_eq!(slab(lo, hi, Vec3::new(0.0, 0.0, 5.0), inv, 100.0), Some(4.0));
        assert_eq!(slab(lo, hi, Vec3::new(2.0, 0.0, 5.0), inv, 100.0), None);
        assert_eq!(slab(lo, hi, Vec3::new(0.0, 0.0, 5.0), inv, 3.0), None);
        // Origin inside: entry distance clamps to 0.
        assert_eq!(slab(lo, hi, Vec3::ZERO, inv, 100.0), Some(0.0));
        // Behind the origin.
        assert_eq!(slab(lo, hi, Vec3::new(0.0, 0.0, -5.0), inv, 100.0), None);
    }
}
