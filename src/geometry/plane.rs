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
    /// Whether `point` lies beyond [`F32_REACH`] of the origin on some axis: rays then meet the
    /// plane in f64 (see [`Plane::intersect`]).
    far: bool,
}

impl Plane {
    pub fn new(point: Vec3, normal: Vec3, material: u32) -> Plane {
        let far = !(point.abs().cmple(Vec3::splat(F32_REACH)).all());
        Plane { point, normal, material, far }
    }

    /// The surface at the point `p` of the plane: uv along two unit tangents through `point`.
    #[inline]
    pub fn geometry(&self, p: Vec3) -> LocalGeometry {
        let (s, t) = self.normal.any_orthonormal_pair();
        let q = p - self.point;
        LocalGeometry { p, ng: self.normal, ns: self.normal, uv: Vec2::new(q.dot(s), q.dot(t)), dpdu: s, dpdv: t }
    }

    /// The distance along `o + t*d` to the plane: in f32 while that is as precise as the hit
    /// point can be, else in f64. `(point - o) . n` in f32 errs by a few ulps of the terms of
    /// `point - o`, each at most `|point| + |o|` per axis: with `point` within [`F32_REACH`] of
    /// the origin (the course's planes), no more than the rounding of the hit point's own
    /// coordinates, which the offset of secondary rays allows for
    /// ([`crate::integrator::surface::origin_error`]). A plane whose point lies far away (a floor
    /// through a vertex thousands of units off, a wall placed by a rotation about a distant
    /// point) would be missed by more than `ShadowRayEpsilon` (3e-3 with the point 1e5 away)
    /// and speckle with acne: rays meet it in f64, to within the rounding of `t` itself.
    #[inline]
    pub fn intersect(&self, o: Vec3, d: Vec3, tmax: f32, tol: Tolerance) -> Option<f32> {
        let denom = self.normal.dot(d);
        if denom == 0.0 || (tol.cull_backfaces && denom > 0.0) {
            return None;
        }
        let t = if self.far { self.distance_f64(o, d) } else { (self.point - o).dot(self.normal) / denom };
        (t > tol.t_min && t < tmax).then_some(t)
    }

    #[cold]
    #[inline(never)]
    fn distance_f64(&self, o: Vec3, d: Vec3) -> f32 {
        let n = self.normal.as_dvec3();
        ((self.point.as_dvec3() - o.as_dvec3()).dot(n) / n.dot(d.as_dvec3())) as f32
    }
}

/// How far from the origin (on every axis) a plane's point may lie for the f32 test: its error
/// then stays below 1.5e-4 and within the hit point's own rounding.
pub const F32_REACH: f32 = 256.0;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hits_from_both_sides_and_misses_parallel() {
        let p = Plane::new(Vec3::new(0.0, -1.0, 0.0), Vec3::Y, 0);
        let tol = Tolerance::new(1e-6);
        assert_eq!(p.intersect(Vec3::ZERO, -Vec3::Y, 10.0, tol), Some(1.0));
        assert_eq!(p.intersect(Vec3::new(0.0, -3.0, 0.0), Vec3::Y, 10.0, tol), Some(2.0));
        assert_eq!(p.intersect(Vec3::ZERO, Vec3::X, 10.0, tol), None);
        assert_eq!(p.intersect(Vec3::ZERO, Vec3::Y, 10.0, tol), None);
    }

    /// A tilted plane whose point lies 1e5 away from where rays meet it: the hits are on the
    /// plane to within the rounding of the coordinates (an f32 `(point - o) . n` missed it by
    /// about 1e-2, ten times `ShadowRayEpsilon`); near its point the f32 test gives the same.
    #[test]
    fn far_points_do_not_cost_precision() {
        let normal = Vec3::new(0.3, 1.0, 0.2).normalize();
        let (s, _) = normal.any_orthonormal_pair();
        let near = Vec3::new(1.0, 2.0, -3.0);
        let p = Plane::new(near + s * 1e5, normal, 0);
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
        // A plane through a point near the origin keeps the f32 test.
        let q = Plane::new(Vec3::new(3.0, -255.0, 7.0), normal, 0);
        let (o, d) = (Vec3::new(1.0, 2.0, 3.0), -Vec3::Y);
        let t = q.intersect(o, d, f32::INFINITY, tol).unwrap();
        assert_eq!(t, (q.point - o).dot(normal) / normal.dot(d));
        assert!(!q.far && p.far);
    }
}
