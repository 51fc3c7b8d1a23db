//! Emissive spheres: `Objects.LightSphere`, an ordinary sphere (`Material`, `Center`, `Radius`,
//! `Transformations`) plus `Radiance` (r g b), emitted equally in all directions from its outside.
//!
//! Rays that hit the sphere see `Radiance` (through its material's [`crate::material::Emitter`]).
//! Sampled as a light, a sphere in the world (untransformed, or placed by a similarity) is
//! sampled by the cone of directions it covers seen from the shading point, density
//! `1 / (2 pi (1 - cos theta_max))` with `sin theta_max = r / d_c` (FORMAT-HW4-6 3.3). A sphere
//! under any other transformation (an ellipsoid, as in `glossy_area_ellipsoid`) is sampled
//! uniformly by area in its own space and carried to the world; the density of a world point is
//! then `1 / (4 pi r^2)` over the area scale `|det M| |M^-T n|` of the map at that point (points
//! facing away contribute nothing; the estimate stays unbiased).

use super::{LightSample, SHADOW_REACH, towards};
use crate::geometry::transform::Transform;
use crate::sampling::warp::{self, Frame};
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// A sphere that emits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphereLight {
    /// Centre and radius in the sphere's own space (the world's when `transform` is `None`).
    pub center: Vec3,
    pub radius: f32,
    pub transform: Option<Transform>,
    pub radiance: Vec3,
}

impl SphereLight {
    /// A sample of the sphere seen from `from` (`None` from inside it, or for a point of an
    /// ellipsoid that faces away).
    #[inline]
    pub fn sample_li(&self, from: Vec3, u: Vec2) -> Option<LightSample> {
        match &self.transform {
            None => self.sample_cone(from, u),
            Some(x) => self.sample_area(x, from, u),
        }
    }

    fn sample_cone(&self, from: Vec3, u: Vec2) -> Option<LightSample> {
        let to_c = self.center - from;
        let dc2 = to_c.length_squared();
        let r2 = self.radius * self.radius;
        if dc2 <= r2 {
            return None;
        }
        let dc = dc2.sqrt();
        let axis = to_c / dc;
        let sin2_max = r2 / dc2;
        let cos_max = (1.0 - sin2_max).max(0.0).sqrt();
        let local = warp::uniform_cone(u, cos_max);
        let wi = Frame::new(axis).to_world(local);
        // The near intersection of the direction with the sphere: the distance along `wi` to the
        // closest approach, less the half chord (at the cone's rim, tangent).
        let tc = dc * local.z;
        let h2 = (r2 - (dc2 - tc * tc)).max(0.0);
        let dist = tc - h2.sqrt();
        if !(dist > 0.0 && wi.is_finite()) {
            return None;
        }
        let pdf = warp::pdf_uniform_cone(cos_max);
        Some(LightSample { wi, dist: dist * SHADOW_REACH, weight: self.radiance / pdf, pdf, delta: false })
    }

    fn sample_area(&self, x: &Transform, from: Vec3, u: Vec2) -> Option<LightSample> {
        let m = warp::uniform_sphere(u);
        let p = x.point_to_world(self.center + m * self.radius);
        let n = x.normal_to_world(m);
        let (wi, dist, d2) = towards(from, p)?;
        let cos_l = -wi.dot(n) / n.length();
        if cos_l <= 0.0 {
            return None;
        }
        let pdf = self.area_density(x, m) * d2 / cos_l;
        (pdf > 0.0 && pdf.is_finite()).then(|| LightSample {
            wi,
            dist: dist * SHADOW_REACH,
            weight: self.radiance / pdf,
            pdf,
            delta: false,
        })
    }

    /// The density per unit world area of [`SphereLight::sample_area`] at the point of object
    /// normal `m`.
    fn area_density(&self, x: &Transform, m: Vec3) -> f32 {
        let det = x.world_from_object.matrix3.determinant().abs();
        1.0 / (4.0 * PI * self.radius * self.radius * det * x.normal_to_world(m).length())
    }

    /// The density per unit solid angle of [`SphereLight::sample_li`] from `from` drawing the
    /// point `p` of the sphere (world space, as the caller found it by hitting it) whose unit
    /// normal is `n`.
    pub fn pdf_hit(&self, from: Vec3, p: Vec3, n: Vec3) -> f32 {
        match &self.transform {
            None => {
                let dc2 = (self.center - from).length_squared();
                let r2 = self.radius * self.radius;
                if dc2 <= r2 {
                    return 0.0;
                }
                warp::pdf_uniform_cone((1.0 - r2 / dc2).max(0.0).sqrt())
            }
            Some(x) => {
                let to = p - from;
                let d2 = to.length_squared();
                let cos_l = n.dot(to).abs() / d2.sqrt();
                let m = ((x.point_to_object(p) - self.center) / self.radius).normalize_or_zero();
                if cos_l > 0.0 { self.area_density(x, m) * d2 / cos_l } else { 0.0 }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::transform::build;
    use crate::sampling::warp::tests::Lcg;

    /// Irradiance at the origin (normal +y) from a sphere of radiance L above it: by the
    /// estimator, against `pi L sin^2(theta_max)` (a sphere seen face on, centred on the normal).
    fn irradiance(light: &SphereLight, n: usize) -> f64 {
        let mut rng = Lcg(21);
        let mut sum = 0.0f64;
        for _ in 0..n {
            if let Some(s) = light.sample_li(Vec3::ZERO, rng.next_2d()) {
                // The sampled point is on the sphere, facing the origin; pdf_hit agrees.
                let p = s.wi * s.dist / SHADOW_REACH;
                let n_l = match &light.transform {
                    None => (p - light.center).normalize(),
                    Some(x) => x.normal_to_world(x.point_to_object(p) - light.center).normalize(),
                };
                let pdf = light.pdf_hit(Vec3::ZERO, p, n_l);
                // (At grazing points the density is as ill-conditioned as the cosine it divides by.)
                if -n_l.dot(s.wi) > 0.05 {
                    assert!((pdf - s.pdf).abs() <= 2e-3 * s.pdf, "pdf {} vs pdf_hit {pdf}", s.pdf);
                }
                sum += (s.weight.x * s.wi.y.max(0.0)) as f64;
            }
        }
        sum / n as f64
    }

    #[test]
    fn a_sphere_gives_the_closed_form_irradiance() {
        let (r, h, l) = (0.5f32, 2.0f32, 3.0f32);
        let light =
            SphereLight { center: Vec3::new(0.0, h, 0.0), radius: r, transform: None, radiance: Vec3::splat(l) };
        let closed = (PI * l * (r / h).powi(2)) as f64;
        let e = irradiance(&light, 100_000);
        assert!((e - closed).abs() / closed < 5e-3, "{e} vs {closed}");
        assert!(light.sample_li(Vec3::new(0.0, h, 0.1), Vec2::splat(0.5)).is_none(), "inside");
    }

    #[test]
    fn a_transformed_sphere_samples_the_same_irradiance() {
        // A unit sphere scaled by 0.5 and moved up 2 is the sphere above, sampled by area in its
        // own space; so is one stretched along y (the irradiance is then a quadrature).
        let (r, h, l) = (0.5f32, 2.0f32, 3.0f32);
        let x = Transform::from_dmat4(build::translation([0.0, h as f64, 0.0]) * build::scaling([r as f64; 3]));
        let light = SphereLight { center: Vec3::ZERO, radius: 1.0, transform: x, radiance: Vec3::splat(l) };
        let closed = (PI * l * (r / h).powi(2)) as f64;
        let e = irradiance(&light, 400_000);
        assert!((e - closed).abs() / closed < 1e-2, "{e} vs {closed}");
        // Stretched to an ellipsoid of semi-axes (0.5, 0.25, 0.5): against a quadrature over
        // the directions (inside the cone of its bounding sphere) that hit it.
        let axes = Vec3::new(0.5, 0.25, 0.5);
        let x =
            Transform::from_dmat4(build::translation([0.0, h as f64, 0.0]) * build::scaling(axes.as_dvec3().into()));
        let ellipsoid = SphereLight { center: Vec3::ZERO, radius: 1.0, transform: x, radiance: Vec3::splat(l) };
        let cos_max = (1.0f64 - (0.5f64 / 2.0).powi(2)).sqrt();
        let (nz, nphi) = (800, 800);
        let mut quad = 0.0f64;
        for i in 0..nz {
            let z = cos_max + (1.0 - cos_max) * (i as f64 + 0.5) / nz as f64;
            for j in 0..nphi {
                let phi = std::f64::consts::TAU * (j as f64 + 0.5) / nphi as f64;
                let rr = (1.0 - z * z).sqrt();
                // Direction with y up (the cone's axis): (r cos, z, r sin).
                let d = glam::DVec3::new(rr * phi.cos(), z, rr * phi.sin());
                let (o, a) = (glam::DVec3::new(0.0, -h as f64, 0.0), axes.as_dvec3());
                let (o, d2) = (o / a, d / a);
                let disc = o.dot(d2).powi(2) - d2.length_squared() * (o.length_squared() - 1.0);
                if disc > 0.0 {
                    quad += l as f64 * z * (1.0 - cos_max) * std::f64::consts::TAU / (nz * nphi) as f64;
                }
            }
        }
        let e1 = irradiance(&ellipsoid, 400_000);
        assert!((e1 - quad).abs() / quad < 1e-2, "{e1} vs {quad}");
    }
}
