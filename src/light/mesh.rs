//! Emissive meshes: `Objects.LightMesh`, an ordinary mesh (`Material`, `Faces`, `Transformations`,
//! instancing by nothing else) plus `Radiance` (r g b), emitted equally in all directions from the
//! front of each face (the side its counter-clockwise vertex order faces; FORMAT-HW4-6 Q13: the
//! course's renders are one-sided).
//!
//! Rays that hit the mesh see `Radiance` (through its material's [`crate::material::Emitter`]);
//! integrators sample it as a light: a triangle chosen with probability proportional to its area,
//! a point uniform in it, so the density of a point is `1 / A` over the whole mesh and that of its
//! direction `d^2 / (A |n_l . w_i|)`. One sample contributes `L cos_l A / d^2`, which on the
//! course's cornellbox_jaroslav_diffuse_area agrees with the reference to 0.1% (FORMAT 3.3).

use super::{LightSample, SHADOW_REACH, towards};
use glam::{Vec2, Vec3};

/// A mesh that emits, in world space.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshLight {
    /// The triangles' corners `a`, edges `b - a` and `c - a`, and unit front normals.
    corners: Vec<Vec3>,
    edges: Vec<[Vec3; 2]>,
    normals: Vec<Vec3>,
    /// Cumulative areas: `cdf[i]` is the area of triangles `0..=i`.
    cdf: Vec<f32>,
    pub area: f32,
    pub radiance: Vec3,
}

impl MeshLight {
    /// From world-space triangles `[a, b, c]` with the unit normals of their emitting side;
    /// triangles of zero or non-finite area are left out. `None` when nothing is left.
    pub fn new(triangles: impl IntoIterator<Item = ([Vec3; 3], Vec3)>, radiance: Vec3) -> Option<MeshLight> {
        let mut light = MeshLight {
            corners: Vec::new(),
            edges: Vec::new(),
            normals: Vec::new(),
            cdf: Vec::new(),
            area: 0.0,
            radiance,
        };
        let mut total = 0.0f64;
        for ([a, b, c], n) in triangles {
            let area = 0.5 * (b - a).cross(c - a).length();
            if !(area > 0.0 && area.is_finite() && n.is_finite()) {
                continue;
            }
            total += area as f64;
            light.corners.push(a);
            light.edges.push([b - a, c - a]);
            light.normals.push(n);
            light.cdf.push(total as f32);
        }
        light.area = total as f32;
        (light.area > 0.0).then_some(light)
    }

    pub fn triangle_count(&self) -> usize {
        self.corners.len()
    }

    /// A point of the mesh drawn with `u`: the triangle by `u.x` (reused, rescaled, inside it),
    /// the point uniform in it. Returns the point and its unit normal.
    #[inline]
    pub fn point(&self, u: Vec2) -> (Vec3, Vec3) {
        let target = u.x * self.area;
        let i = self.cdf.partition_point(|&c| c <= target).min(self.cdf.len() - 1);
        let lo = if i == 0 { 0.0 } else { self.cdf[i - 1] };
        let width = self.cdf[i] - lo;
        let ux = if width > 0.0 { ((target - lo) / width).clamp(0.0, 1.0 - f32::EPSILON) } else { 0.5 };
        // Uniform in the triangle (the square-root warp).
        let r = ux.sqrt();
        let (b1, b2) = (1.0 - r, u.y * r);
        let [e1, e2] = self.edges[i];
        (self.corners[i] + e1 * b1 + e2 * b2, self.normals[i])
    }

    /// A point of the mesh seen from `from`: `None` when it is the point itself or faces away.
    #[inline]
    pub fn sample_li(&self, from: Vec3, u: Vec2) -> Option<LightSample> {
        let (p, n) = self.point(u);
        let (wi, dist, d2) = towards(from, p)?;
        let cos = -n.dot(wi);
        if cos <= 0.0 {
            return None;
        }
        let pdf = d2 / (self.area * cos);
        Some(LightSample { wi, dist: dist * SHADOW_REACH, weight: self.radiance / pdf, pdf, delta: false })
    }

    /// The density per unit solid angle of [`MeshLight::sample_li`] from `from` drawing the point
    /// `p` of the mesh whose normal is `n` (as the caller found it, by hitting it).
    #[inline]
    pub fn pdf_hit(&self, from: Vec3, p: Vec3, n: Vec3) -> f32 {
        let to = p - from;
        let d2 = to.length_squared();
        let cos = n.dot(to).abs() / d2.sqrt();
        if cos > 0.0 { d2 / (self.area * cos) } else { 0.0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::warp::tests::Lcg;

    /// A unit square facing down at height 1 (two triangles), radiance 2.
    fn square() -> MeshLight {
        let (a, b, c, d) = (Vec3::new(0., 1., 0.), Vec3::new(1., 1., 0.), Vec3::new(1., 1., 1.), Vec3::new(0., 1., 1.));
        MeshLight::new([([a, b, c], -Vec3::Y), ([a, c, d], -Vec3::Y)], Vec3::splat(2.0)).unwrap()
    }

    #[test]
    fn points_are_uniform_by_area_and_on_the_mesh() {
        // Two triangles of areas 1 and 3: a quarter of the points land in the first.
        let small = ([Vec3::ZERO, Vec3::X * 2.0, Vec3::Y], Vec3::Z);
        let big = ([Vec3::new(10., 0., 0.), Vec3::new(16., 0., 0.), Vec3::new(10., 1., 0.)], Vec3::Z);
        let light = MeshLight::new([small, big], Vec3::ONE).unwrap();
        assert_eq!((light.area, light.triangle_count()), (4.0, 2));
        let mut rng = Lcg(3);
        let n = 40_000;
        let mut first = 0;
        let mut mean_x_small = 0.0;
        for _ in 0..n {
            let (p, normal) = light.point(rng.next_2d());
            assert_eq!((p.z, normal), (0.0, Vec3::Z));
            if p.x < 5.0 {
                first += 1;
                mean_x_small += p.x;
                assert!(p.x >= 0.0 && p.y >= 0.0 && p.x / 2.0 + p.y <= 1.0 + 1e-5);
            }
        }
        let share = first as f32 / n as f32;
        assert!((share - 0.25).abs() < 0.01, "{share}");
        // The centroid of the small triangle is at x = 2/3.
        assert!((mean_x_small / first as f32 - 2.0 / 3.0).abs() < 0.02);
        // Degenerate triangles are left out; nothing left is none.
        assert!(MeshLight::new([([Vec3::ZERO, Vec3::X, Vec3::X * 2.0], Vec3::Z)], Vec3::ONE).is_none());
    }

    #[test]
    fn samples_agree_with_pdf_hit_and_estimate_the_irradiance() {
        // Irradiance at the origin, facing up, under the unit square at height 1 spanning
        // x, z in [0, 1]: the integral of L cos cos / d^2 over the square, by quadrature.
        let light = square();
        let n = 500;
        let mut quad = 0.0f64;
        for i in 0..n {
            for j in 0..n {
                let p = Vec3::new((i as f32 + 0.5) / n as f32, 1.0, (j as f32 + 0.5) / n as f32);
                let d2 = p.length_squared();
                quad += (2.0 / (d2 * d2)) as f64 / (n * n) as f64; // L cos_i cos_l / d^2, cos = 1/d
            }
        }
        let mut rng = Lcg(11);
        let m = 200_000;
        let mut est = 0.0f64;
        for _ in 0..m {
            let s = light.sample_li(Vec3::ZERO, rng.next_2d()).unwrap();
            let p = s.wi * s.dist / SHADOW_REACH;
            assert!((light.pdf_hit(Vec3::ZERO, p, -Vec3::Y) - s.pdf).abs() < 1e-3 * s.pdf);
            est += (s.weight.x * s.wi.y) as f64 / m as f64;
        }
        assert!((est - quad).abs() / quad < 5e-3, "{est} vs {quad}");
        // From above, the light faces away: nothing.
        assert!(light.sample_li(Vec3::new(0.5, 2.0, 0.5), Vec2::splat(0.5)).is_none());
    }
}
