//! Infinite planes. They have no finite bounds, so the scene tests them outside the BVH.

use super::Tolerance;
use super::interaction::LocalGeometry;
use glam::{Vec2, Vec3};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    pub point: Vec3,
    /// Unit normal.
    pub normal: Vec3,
    pub material: u32,
}

impl Plane {
    /// The surface at the point `p` of the plane: uv along two unit tangents through `point`.
    #[inline]
    pub fn geometry(&self, p: Vec3) -> LocalGeometry {
        let (s, t) = self.normal.any_orthonormal_pair();
        let q = p - self.point;
        LocalGeometry { p, ng: self.normal, ns: self.normal, uv: Vec2::new(q.dot(s), q.dot(t)), dpdu: s, dpdv: t }
    }

    #[inline]
    pub fn intersect(&self, o: Vec3, d: Vec3, tmax: f32, tol: Tolerance) -> Option<f32> {
        let denom = self.normal.dot(d);
        if denom == 0.0 || (tol.cull_backfaces && denom > 0.0) {
            return None;
        }
        let t = (self.point - o).dot(self.normal) / denom;
        (t > tol.t_min && t < tmax).then_some(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hits_from_both_sides_and_misses_parallel() {
        let p = Plane { point: Vec3::new(0.0, -1.0, 0.0), normal: Vec3::Y, material: 0 };
        let tol = Tolerance::new(1e-6);
        assert_eq!(p.intersect(Vec3::ZERO, -Vec3::Y, 10.0, tol), Some(1.0));
        assert_eq!(p.intersect(Vec3::new(0.0, -3.0, 0.0), Vec3::Y, 10.0, tol), Some(2.0));
        assert_eq!(p.intersect(Vec3::ZERO, Vec3::X, 10.0, tol), None);
        assert_eq!(p.intersect(Vec3::ZERO, Vec3::Y, 10.0, tol), None);
    }
}
