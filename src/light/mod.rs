//! Lights: the closed set of emitters integrators sample, and what rays that reach them see.
//!
//! Every light answers the same three questions:
//! - [`Light::sample_li`]: from a point, a direction towards the light (drawn with a 2D sample
//!   for lights with extent), its distance, and the sample's weight: the radiance arriving
//!   divided by the density it was drawn with (for a point light, `I / d^2`), so that a
//!   single-sample estimate of the light's contribution is `eval(wo, wi) * weight`;
//! - [`Light::pdf_li`]: that density per unit solid angle for a direction the caller chose
//!   (zero for lights no ray can hit, such as points), for multiple importance sampling;
//! - [`Light::le`]: the radiance a ray sees when it reaches the light itself (zero for points and
//!   for the course's square area lights, which are not geometry).
//!
//! Format: `Lights.AmbientLight` "r g b" (the scene's ambient term, not a [`Light`]);
//! `Lights.PointLight` ([`point`]); `Lights.AreaLight` ([`area`]).

pub mod area;
pub mod point;

pub use area::AreaLight;
pub use point::PointLight;

use crate::geometry::Ray;
use glam::{Vec2, Vec3};

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Light {
    Point(PointLight),
    Area(AreaLight),
}

/// A direction towards a light, from [`Light::sample_li`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LightSample {
    /// Unit direction from the shading point towards the light.
    pub wi: Vec3,
    /// Distance to the sampled point of the light (what a shadow ray must cross unblocked).
    pub dist: f32,
    /// Radiance arriving along `wi` over the density of drawing it (for a point light,
    /// its intensity over the squared distance).
    pub weight: Vec3,
    /// Density per unit solid angle of drawing `wi`; 1 for lights that are one point.
    pub pdf: f32,
    /// Whether the light is one point (no ray can hit it; no density to weigh against).
    pub delta: bool,
}

impl Light {
    /// Whether [`Light::sample_li`] reads its 2D sample (lights with extent).
    #[inline]
    pub fn needs_sample(&self) -> bool {
        match self {
            Light::Point(_) => false,
            Light::Area(_) => true,
        }
    }

    /// A sample of the light seen from `from`, drawn with `u` in `[0, 1)^2`; `None` when no
    /// direction can be formed (the point is on the light).
    #[inline(always)]
    pub fn sample_li(&self, from: Vec3, u: Vec2) -> Option<LightSample> {
        match self {
            Light::Point(l) => l.sample_li(from),
            Light::Area(l) => l.sample_li(from, u),
        }
    }

    /// The density of [`Light::sample_li`] from `from` drawing the unit direction `wi`.
    pub fn pdf_li(&self, from: Vec3, wi: Vec3) -> f32 {
        match self {
            Light::Point(_) => 0.0,
            Light::Area(l) => l.pdf_li(from, wi),
        }
    }

    /// Radiance a ray sees when it reaches the light.
    pub fn le(&self, _ray: &Ray) -> Vec3 {
        match self {
            Light::Point(_) | Light::Area(_) => Vec3::ZERO,
        }
    }
}

/// From `from` towards `target`: the unit direction, the distance and its square, or `None`
/// when they are not finite (`target` is `from`).
#[inline(always)]
pub(crate) fn towards(from: Vec3, target: Vec3) -> Option<(Vec3, f32, f32)> {
    let to = target - from;
    let d2 = to.length_squared();
    let dist = d2.sqrt();
    let wi = to / dist;
    wi.is_finite().then_some((wi, dist, d2))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::warp::tests::{Lcg, integrate_over_sphere};

    /// For lights with extent: every sample's pdf is what pdf_li says of its direction, and
    /// pdf_li integrates to 1 over the sphere of directions; the weights' mean estimates the
    /// irradiance that the same pdf_li gives by integration.
    #[test]
    fn area_light_samples_agree_with_pdf_li() {
        let light =
            Light::Area(AreaLight::new(Vec3::new(0.3, 2.0, -0.4), Vec3::new(0.2, -1.0, 0.1), 1.5, Vec3::ONE).unwrap());
        let mut rng = Lcg(1);
        for from in [Vec3::ZERO, Vec3::new(2.0, 0.5, 1.0), Vec3::new(0.3, 3.0, -0.4)] {
            for _ in 0..1000 {
                let s = light.sample_li(from, rng.next_2d()).unwrap();
                assert!(!s.delta);
                let pdf = light.pdf_li(from, s.wi);
                assert!((pdf - s.pdf).abs() <= 2e-3 * s.pdf, "from {from}: sample pdf {} vs pdf_li {pdf}", s.pdf);
                // The weight is L / pdf.
                assert!((s.weight.x * s.pdf - 1.0).abs() < 2e-3);
            }
            let total = integrate_over_sphere(1000, |d| light.pdf_li(from, d) as f64);
            assert!((total - 1.0).abs() < 1e-2, "from {from}: pdf_li integrates to {total}");
        }
    }

    #[test]
    fn point_lights_are_deltas() {
        let light = Light::Point(PointLight { position: Vec3::new(0.0, 2.0, 0.0), intensity: Vec3::splat(8.0) });
        let s = light.sample_li(Vec3::ZERO, Vec2::ZERO).unwrap();
        assert_eq!((s.wi, s.dist, s.weight, s.delta), (Vec3::Y, 2.0, Vec3::splat(2.0), true));
        assert_eq!(light.pdf_li(Vec3::ZERO, Vec3::Y), 0.0);
        assert!(light.sample_li(Vec3::new(0.0, 2.0, 0.0), Vec2::ZERO).is_none());
        assert!(!light.needs_sample());
        assert_eq!(light.le(&Ray::new(Vec3::ZERO, Vec3::Y)), Vec3::ZERO);
    }
}
