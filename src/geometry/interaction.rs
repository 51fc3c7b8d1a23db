//! The surface at a ray's hit, as shading reads it: where, which way it faces (geometric and
//! shading normals), and what it is (material, primitive, and the light it is for emitters)
//! ([`SurfaceInteraction`]); and, for the materials that read it, its parameterisation: the
//! object-space point, uv and the tangents dp/du, dp/dv that textures, normal maps and bump maps
//! need ([`UvGeometry`], computed apart because a sphere's costs two inverse trigonometric
//! functions per hit, 12-20% of the course's sphere scenes when every hit paid it).
//!
//! Parameterisations, as the course's references use them (`FORMAT-HW4-6.md` section 1.2):
//! - triangles: the vertices' uv (PLY `u v`) interpolated by the hit's barycentrics, or
//!   (0,0), (1,0), (0,1) at the corners without; `dp/du`, `dp/dv` solve
//!   `[e1 e2] = [dp/du dp/dv] [[du1 du2] [dv1 dv2]]` (the edges when the uvs are degenerate);
//! - spheres, in object space relative to the centre: `u = (pi - atan2(z, x)) / (2 pi)`,
//!   `v = acos(y / r) / pi`, `dp/du = (2 pi z, 0, -2 pi x)`,
//!   `dp/dv = (pi y cos(phi), -pi r sin(theta), pi y sin(phi))`;
//! - planes: coordinates along two unit tangents of the plane through its point.

use glam::{Vec2, Vec3};

/// The shape-side part of a hit, in one space (an object's, or the world's once transformed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalGeometry {
    pub p: Vec3,
    /// Unit geometric normal (the shape's front side).
    pub ng: Vec3,
    /// Unit shading normal, on the same side as `ng`.
    pub ns: Vec3,
    pub uv: Vec2,
    /// Tangents along u and v (not normalised: their lengths are the parameterisation's).
    pub dpdu: Vec3,
    pub dpdv: Vec3,
}

/// Which primitive a hit landed on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Primitive {
    /// Index into the scene's objects, or into its planes when `plane` is set.
    pub index: u32,
    pub plane: bool,
    /// The triangle or sphere within a mesh object (0 for other shapes).
    pub slot: u32,
}

/// The surface at a hit, in world space. Its parameterisation is a [`UvGeometry`], computed
/// apart (`Scene::uv_geometry`) for the materials that read it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceInteraction {
    pub p: Vec3,
    /// Unit geometric normal (the surface's front side, not flipped towards the ray).
    pub ng: Vec3,
    /// Unit shading normal (interpolated for smooth meshes), on the same side as `ng`.
    pub ns: Vec3,
    /// Index into the scene's materials.
    pub material: u32,
    pub primitive: Primitive,
    /// The light this surface is, for emitters (index into the scene's lights).
    pub light: Option<u32>,
}

/// Where on its surface's parameterisation a hit is: what textures, normal maps and bump maps
/// read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UvGeometry {
    /// The hit point in the object's own space (before its transformations and motion).
    pub p_object: Vec3,
    pub uv: Vec2,
    /// World-space tangents along u and v (not normalised).
    pub dpdu: Vec3,
    pub dpdv: Vec3,
}

/// The tangents of a triangle with edges `e1`, `e2` whose corners' uvs differ by `duv1`,
/// `duv2` from the first corner's; the edges themselves when those uvs are degenerate.
#[inline]
pub fn triangle_tangents(e1: Vec3, e2: Vec3, duv1: Vec2, duv2: Vec2) -> (Vec3, Vec3) {
    let det = duv1.x * duv2.y - duv2.x * duv1.y;
    if det.abs() > 1e-20 {
        let (dpdu, dpdv) = ((duv2.y * e1 - duv1.y * e2) / det, (-duv2.x * e1 + duv1.x * e2) / det);
        if dpdu.is_finite() && dpdv.is_finite() {
            return (dpdu, dpdv);
        }
    }
    (e1, e2)
}

/// uv and tangents of the point `q` (relative to the centre) of a sphere of radius `r`.
#[inline]
pub fn sphere_uv(q: Vec3, r: f32) -> (Vec2, Vec3, Vec3) {
    use std::f32::consts::PI;
    let theta = (q.y / r).clamp(-1.0, 1.0).acos();
    let phi = q.z.atan2(q.x);
    let uv = Vec2::new((PI - phi) / (2.0 * PI), theta / PI);
    let dpdu = Vec3::new(2.0 * PI * q.z, 0.0, -2.0 * PI * q.x);
    let dpdv = Vec3::new(PI * q.y * phi.cos(), -PI * r * theta.sin(), PI * q.y * phi.sin());
    (uv, dpdu, dpdv)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::PI;

    #[test]
    fn sphere_uv_follows_the_course() {
        // The camera-facing point (+z) is u = 0.25; the north pole (+y) is v = 0.
        let (uv, _, _) = sphere_uv(Vec3::new(0.0, 0.0, 2.0), 2.0);
        assert!((uv - Vec2::new(0.25, 0.5)).length() < 1e-6);
        assert!(sphere_uv(Vec3::new(0.0, 2.0, 0.0), 2.0).0.y.abs() < 1e-6);
        // The tangents are the derivatives of the point by u and v: a small step in u, v
        // moves the point by dp/du du + dp/dv dv.
        let r = 1.5;
        let point = |u: f32, v: f32| {
            let (theta, phi) = (v * PI, PI - 2.0 * PI * u);
            Vec3::new(r * theta.sin() * phi.cos(), r * theta.cos(), r * theta.sin() * phi.sin())
        };
        for (u, v) in [(0.1, 0.3), (0.6, 0.7), (0.9, 0.5)] {
            let q = point(u, v);
            let (uv, dpdu, dpdv) = sphere_uv(q, r);
            assert!((uv - Vec2::new(u, v)).length() < 1e-5, "{uv} vs {u} {v}");
            let h = 1e-3;
            assert!(((point(u + h, v) - q) / h - dpdu).length() < 1e-2 * dpdu.length());
            assert!(((point(u, v + h) - q) / h - dpdv).length() < 1e-2 * dpdv.length());
        }
    }

    #[test]
    fn triangle_tangents_invert_the_uv_map() {
        let (e1, e2) = (Vec3::new(2.0, 0.0, 0.0), Vec3::new(0.0, 3.0, 1.0));
        let (duv1, duv2) = (Vec2::new(0.5, 0.1), Vec2::new(-0.2, 0.4));
        let (t, b) = triangle_tangents(e1, e2, duv1, duv2);
        assert!((t * duv1.x + b * duv1.y - e1).length() < 1e-5);
        assert!((t * duv2.x + b * duv2.y - e2).length() < 1e-5);
        // Degenerate uvs fall back to the edges.
        assert_eq!(triangle_tangents(e1, e2, Vec2::ZERO, Vec2::ZERO), (e1, e2));
    }
}
