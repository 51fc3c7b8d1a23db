//! Ray-sphere intersection in the sphere's own space (transformed spheres are ellipsoids in the
//! world; the object transform brings the ray here, and `t` keeps its meaning because the
//! direction is not renormalised).

use super::Tolerance;
use super::interaction::{LocalGeometry, sphere_uv};
use super::packet::{F8, RayPacket, V8};
use glam::Vec3;

/// The outward unit normal where the ray `o + t*d` meets the sphere around `center`.
#[inline]
pub fn sphere_normal(center: Vec3, o: Vec3, d: Vec3, t: f32) -> Vec3 {
    (o + d * t - center).normalize_or_zero()
}

/// The surface where the ray `o + t*d` meets the sphere around `center`, in the sphere's space.
#[inline]
pub fn sphere_geometry(center: Vec3, radius: f32, o: Vec3, d: Vec3, t: f32) -> LocalGeometry {
    let n = sphere_normal(center, o, d, t);
    let p = o + d * t;
    let (uv, dpdu, dpdv) = sphere_uv(p - center, radius);
    LocalGeometry { p, ng: n, ns: n, uv, dpdu, dpdv }
}

/// The nearest `t` in `(tol.t_min, tmax)` where `o + t*d` meets the sphere. (Inlined into its
/// callers, so that the packet walks' AVX2 builds test their lanes with it in theirs.)
#[inline(always)]
pub fn intersect_sphere(center: Vec3, radius: f32, o: Vec3, d: Vec3, tmax: f32, tol: Tolerance) -> Option<f32> {
    // Most rays that reach a sphere's box pass it by a wide margin: an f32 discriminant, well
    // below zero even allowing for its rounding (a few ulps of the terms it subtracts, here
    // bounded by 1e-4 of them), rejects those without the f64 arithmetic below.
    let oc32 = o - center;
    let (a32, b32) = (d.length_squared(), oc32.dot(d));
    let c32 = oc32.length_squared() - radius * radius;
    if b32 * b32 - a32 * c32 < -1e-4 * (b32 * b32 + (a32 * c32).abs()) {
        return None;
    }
    // In f64: silhouettes are decided by a discriminant near zero, where f32 loses pixels.
    let (oc, d) = (oc32.as_dvec3(), d.as_dvec3());
    let radius = radius as f64;
    let a = d.length_squared();
    let b = oc.dot(d);
    let c = oc.length_squared() - radius * radius;
    let disc = b * b - a * c;
    if disc < 0.0 || a == 0.0 {
        return None;
    }
    let s = disc.sqrt();
    // Numerically stable roots.
    let q = -b - s.copysign(b);
    let (mut t0, mut t1) = (q / a, if q != 0.0 { c / q } else { -b / a });
    if t0 > t1 {
        std::mem::swap(&mut t0, &mut t1);
    }
    let (t_min, tmax) = (tol.t_min as f64, tmax as f64);
    if t0 > t_min && t0 < tmax {
        Some(t0 as f32)
    } else if t1 > t_min && t1 < tmax && !tol.cull_backfaces {
        // The far root is where the ray leaves: the sphere's inner (back) side.
        Some(t1 as f32)
    } else {
        None
    }
}

/// The lanes of `lanes` that [`intersect_sphere`]'s f32 test does not reject, computed for all
/// lanes at once with the same arithmetic; only these need the exact test.
#[inline(always)]
pub fn sphere_candidates(center: Vec3, radius: f32, r: &RayPacket, lanes: u32) -> u32 {
    let oc = r.o.sub(&V8::splat(center));
    let (a, b) = (r.d.dot(&r.d), oc.dot(&r.d));
    let c = oc.dot(&oc) - F8::splat(radius * radius);
    let (bb, ac) = (b * b, a * c);
    let rejected = (bb - ac).lt(F8::splat(-1e-4) * (bb + ac.abs()));
    !rejected.bits() & lanes
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOL: Tolerance = Tolerance { t_min: 1e-4, edge: 0.0, cull_backfaces: false };

    #[test]
    fn front_hit_inside_hit_and_misses() {
        let c = Vec3::new(0.0, 0.0, -5.0);
        let d = Vec3::new(0.0, 0.0, -1.0);
        assert!((intersect_sphere(c, 1.0, Vec3::ZERO, d, 100.0, TOL).unwrap() - 4.0).abs() < 1e-5);
        // From the centre, the far side.
        assert!((intersect_sphere(c, 1.0, c, d, 100.0, TOL).unwrap() - 1.0).abs() < 1e-5);
        assert!(intersect_sphere(c, 1.0, Vec3::new(2.0, 0.0, 0.0), d, 100.0, TOL).is_none());
        assert!(intersect_sphere(c, 1.0, Vec3::ZERO, -d, 100.0, TOL).is_none());
        assert!(intersect_sphere(c, 1.0, Vec3::ZERO, d, 3.0, TOL).is_none());
    }

    #[test]
    fn the_f32_rejection_never_drops_a_hit() {
        // Rays aimed ever closer to the silhouette of spheres far and near: whatever f64 finds,
        // the function (with its f32 early exit) must find too.
        for (center, radius) in [(Vec3::new(0.0, 0.0, -5.0), 1.0), (Vec3::new(3.0, -2.0, -400.0), 37.0)] {
            for k in -2000i32..2000 {
                let off = radius * (1.0 - 1e-7 * (k * k.abs()) as f32 / 400.0);
                let target = center + Vec3::new(off, 0.0, 0.0);
                let d = target.normalize();
                let (oc, dd) = ((-center).as_dvec3(), d.as_dvec3());
                let (r, b) = (radius as f64, oc.dot(dd));
                let disc = b * b - dd.length_squared() * (oc.length_squared() - r * r);
                assert_eq!(
                    intersect_sphere(center, radius, Vec3::ZERO, d, f32::INFINITY, TOL).is_some(),
                    disc >= 0.0,
                    "k {k}"
                );
            }
        }
    }

    #[test]
    fn culling_ignores_the_inside() {
        let c = Vec3::new(0.0, 0.0, -5.0);
        assert!(intersect_sphere(c, 1.0, c, Vec3::Z, 100.0, TOL.culling(true)).is_none());
        assert!(intersect_sphere(c, 1.0, Vec3::ZERO, -Vec3::Z, 100.0, TOL.culling(true)).is_some());
    }

    #[test]
    fn unnormalised_direction_keeps_t_meaning_and_tangent_counts() {
        let c = Vec3::new(0.0, 0.0, -5.0);
        let t = intersect_sphere(c, 1.0, Vec3::ZERO, Vec3::new(0.0, 0.0, -2.0), 100.0, TOL).unwrap();
        assert!((t - 2.0).abs() < 1e-5);
        assert!(intersect_sphere(c, 1.0, Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 0.0, -1.0), 100.0, TOL).is_some());
    }

    #[test]
    fn leaving_a_surface_the_ray_starts_on_is_not_a_hit_at_zero() {
        // A ray starting on the surface going outwards must not hit it again at t ~ 0.
        let o = Vec3::new(0.0, 0.0, 1.0);
        assert!(intersect_sphere(Vec3::ZERO, 1.0, o, Vec3::Z, 100.0, TOL).is_none());
    }
}
