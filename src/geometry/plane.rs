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

    /// The distance along `o + t*d` to the plane. In f64: a plane's point may lie far from
    /// where rays meet it (a wall placed by a rotation about a distant point, a floor whose
    /// point is a vertex thousands of units away), and `(point - o) . n` in f32 then cancels
    /// to an error of a few ulps of `|point - o|` (1e-2 at 1e5), which puts hit points off the
    /// plane by more than `ShadowRayEpsilon` and speckles it with acne. In f64 the plane as
    /// stored is met to within the rounding of `t` itself.
    #[inline]
    pub fn intersect(&self, o: Vec3, d: Vec3, tmax: f32, tol: Tolerance) -> Option<f32> {
        let n = self.normal.as_dvec3();
        let denom = n.dot(d.as_dvec3());
        if denom == 0.0 || (tol.cull_backfaces && denom > 0.0) {
            return None;
        }
        let t = ((self.point.as_dvec3() - o.as_dvec3()).dot(n) / denom) as f32;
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

    /// A tilted plane whose point lies 1e5 away from where a ray meets it: the hit is on the
    /// plane to within the rounding of the coordinates (an f32 `(point - o) . n` missed it by
    /// about 1e-2, ten times `ShadowRayEpsilon`).
    #[test]
    fn far_points_do_not_cost_precision() {
        let normal = Vec3::new(0.3, 1.0, 0.2).normalize();
        let (s, _) = normal.any_orthonormal_pair();
        let near = Vec3::new(1.0, 2.0, -3.0);
        let p = Plane { point: near + s * 1e5, normal, material: 0 };
        // The exact plane through the stored (f32) point with the stored normal, in f64.
        let off = |q: Vec3| (q.as_dvec3() - p.point.as_dvec3()).dot(normal.as_dvec3());
        let tol = Tolerance::new(1e-6);
        let mut worst = 0.0f64;
        for k in 0..200 {
            let o = near + Vec3::new(k as f32 * 0.37, 5.0 + k as f32 * 0.01, -(k as f32) * 0.21);
            let d = (near + Vec3::new(0.01 * k as f32, 0.0, 0.0) - o).normalize();
            let t = p.intersect(o, d, f32::INFINITY, tol).expect("the ray is aimed at the plane");
            worst = worst.max(off(o + d * t).abs());
        }
        assert!(worst < 1e-4, "hit points up to {worst} off the plane");
    }
}
