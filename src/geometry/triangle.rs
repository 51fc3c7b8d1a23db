//! Ray-triangle intersection (Möller-Trumbore on a precomputed vertex and two edges).

use super::Tolerance;
use glam::Vec3;

/// A triangle laid out for intersection: one vertex and the two edges from it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriAccel {
    pub v0: Vec3,
    pub e1: Vec3,
    pub e2: Vec3,
}

impl TriAccel {
    pub fn new(a: Vec3, b: Vec3, c: Vec3) -> Self {
        TriAccel { v0: a, e1: b - a, e2: c - a }
    }

    /// Unnormalised geometric normal (counter-clockwise a, b, c faces towards it); length is twice the area.
    #[inline]
    pub fn normal(&self) -> Vec3 {
        self.e1.cross(self.e2)
    }

    /// The hit distance and barycentrics (u at b, v at c) if the ray `o + t*d` meets the triangle
    /// with `tol.t_min < t < tmax`. Both faces count unless `tol.cull_backfaces`.
    #[inline(always)]
    pub fn intersect(&self, o: Vec3, d: Vec3, tmax: f32, tol: Tolerance) -> Option<(f32, f32, f32)> {
        let p = d.cross(self.e2);
        let det = self.e1.dot(p);
        // det = -d.n: negative when the ray meets the back face.
        if det == 0.0 || !det.is_finite() || (tol.cull_backfaces && det < 0.0) {
            return None;
        }
        let inv = 1.0 / det;
        let s = o - self.v0;
        let u = s.dot(p) * inv;
        if u < -tol.edge || u > 1.0 + tol.edge {
            return None;
        }
        let q = s.cross(self.e1);
        let v = d.dot(q) * inv;
        if v < -tol.edge || u + v > 1.0 + tol.edge {
            return None;
        }
        let t = self.e2.dot(q) * inv;
        (t > tol.t_min && t < tmax).then_some((t, u, v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOL: Tolerance = Tolerance { t_min: 1e-6, edge: 1e-6, cull_backfaces: false };

    fn tri() -> TriAccel {
        TriAccel::new(Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0))
    }

    #[test]
    fn hits_inside_with_barycentrics_and_both_faces() {
        let (t, u, v) = tri().intersect(Vec3::new(0.25, 0.5, 2.0), Vec3::new(0.0, 0.0, -1.0), 10.0, TOL).unwrap();
        assert!((t - 2.0).abs() < 1e-6 && (u - 0.25).abs() < 1e-6 && (v - 0.5).abs() < 1e-6);
        // From behind.
        assert!(tri().intersect(Vec3::new(0.25, 0.25, -2.0), Vec3::new(0.0, 0.0, 1.0), 10.0, TOL).is_some());
        assert!(tri().normal().z > 0.0);
    }

    #[test]
    fn misses_outside_behind_beyond_and_parallel() {
        let t = tri();
        let down = Vec3::new(0.0, 0.0, -1.0);
        assert!(t.intersect(Vec3::new(0.6, 0.6, 1.0), down, 10.0, TOL).is_none()); // past the hypotenuse
        assert!(t.intersect(Vec3::new(-0.1, 0.5, 1.0), down, 10.0, TOL).is_none());
        assert!(t.intersect(Vec3::new(0.2, 0.2, -1.0), down, 10.0, TOL).is_none()); // behind origin
        assert!(t.intersect(Vec3::new(0.2, 0.2, 1.0), down, 0.5, TOL).is_none()); // beyond tmax
        assert!(t.intersect(Vec3::new(-1.0, 0.2, 0.0), Vec3::X, 10.0, TOL).is_none()); // in-plane
    }

    #[test]
    fn edges_and_vertices_are_hit_within_tolerance() {
        let t = tri();
        let down = Vec3::new(0.0, 0.0, -1.0);
        assert!(t.intersect(Vec3::new(0.5, 0.5, 1.0), down, 10.0, TOL).is_some()); // on the hypotenuse
        assert!(t.intersect(Vec3::new(0.0, 0.0, 1.0), down, 10.0, TOL).is_some()); // on a vertex
        assert!(t.intersect(Vec3::new(0.5, -1e-7, 1.0), down, 10.0, TOL).is_some()); // just outside
    }

    #[test]
    fn culling_drops_back_faces_only() {
        let cull = TOL.culling(true);
        assert!(tri().intersect(Vec3::new(0.25, 0.25, 2.0), Vec3::new(0.0, 0.0, -1.0), 10.0, cull).is_some());
        assert!(tri().intersect(Vec3::new(0.25, 0.25, -2.0), Vec3::new(0.0, 0.0, 1.0), 10.0, cull).is_none());
    }

    #[test]
    fn degenerate_triangle_is_never_hit() {
        let flat = TriAccel::new(Vec3::ZERO, Vec3::X, Vec3::X * 2.0);
        assert!(flat.intersect(Vec3::new(0.5, 0.0, 1.0), Vec3::new(0.0, 0.0, -1.0), 10.0, TOL).is_none());
    }
}
