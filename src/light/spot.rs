//! Spot lights: `Lights.SpotLight` with `Position`, `Direction` (the cone's axis, pointing away
//! from the light), `Intensity` (r g b), `CoverageAngle` and `FalloffAngle` (degrees, the full
//! apex angles of two cones; `FallOffAngle` is read too) and optional `Transformations`.
//!
//! With `a` the angle between the axis and the way from the light to the point, and `d` the
//! distance (`../shared/FORMAT-HW4-6.md` section 2.5, checked against
//! `hw5/reference/dragon_spot_light_msaa.png`):
//! - `a <= FalloffAngle/2`: the point receives `I / d^2`, as from a point light;
//! - `FalloffAngle/2 < a <= CoverageAngle/2`: `s * I / d^2` with
//!   `s = ((cos a - cos(Coverage/2)) / (cos(Falloff/2) - cos(Coverage/2)))^4`;
//! - beyond `CoverageAngle/2`: nothing.
//!
//! The 2022 assignment text prints the numerator as `cos a - cos(Falloff/2)`, a typo (negative
//! inside the band): the reference follows the coverage cosine, as does this light.

use super::{LightSample, towards};
use glam::Vec3;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpotLight {
    pub position: Vec3,
    /// Unit axis of the cone, from the light outwards.
    pub axis: Vec3,
    pub intensity: Vec3,
    /// Cosine of half the coverage angle: no light arrives at or beyond it.
    pub cos_coverage: f32,
    /// Cosine of half the falloff angle: the full intensity arrives within it.
    pub cos_falloff: f32,
}

impl SpotLight {
    /// A spot light from the format's full apex angles in degrees; `None` when the axis is zero
    /// or not finite.
    pub fn new(position: Vec3, direction: Vec3, intensity: Vec3, coverage_deg: f32, falloff_deg: f32) -> Option<Self> {
        let axis = direction.normalize_or_zero();
        let half_cos = |deg: f32| (0.5 * deg.to_radians()).cos();
        (axis != Vec3::ZERO && axis.is_finite()).then(|| Self {
            position,
            axis,
            intensity,
            cos_coverage: half_cos(coverage_deg),
            cos_falloff: half_cos(falloff_deg),
        })
    }

    /// The share of the intensity that leaves the light at cosine `cos_a` to its axis.
    #[inline(always)]
    pub fn falloff(&self, cos_a: f32) -> f32 {
        if cos_a <= self.cos_coverage {
            0.0
        } else if cos_a >= self.cos_falloff {
            1.0
        } else {
            // Here cos_coverage < cos_a < cos_falloff, so the denominator is positive.
            let s = (cos_a - self.cos_coverage) / (self.cos_falloff - self.cos_coverage);
            (s * s) * (s * s)
        }
    }

    /// `None` when the point is on the light or outside its cone.
    #[inline(always)]
    pub fn sample_li(&self, from: Vec3) -> Option<LightSample> {
        let (wi, dist, d2) = towards(from, self.position)?;
        let s = self.falloff(self.axis.dot(-wi));
        (s > 0.0).then(|| LightSample { wi, dist, weight: self.intensity * (s / d2), pdf: 1.0, delta: true })
    }
}
