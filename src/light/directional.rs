//! Directional lights: `Lights.DirectionalLight` with `Direction` (the way the light travels),
//! `Radiance` (r g b) and optional `Transformations` (they turn the direction; translations do
//! nothing to it). Every point receives `Radiance` from `-Direction`, with no distance
//! attenuation, and its shadow ray is unbounded (`../shared/FORMAT-HW4-6.md` section 2.4,
//! checked against `hw5/reference/cube_directional.png`).

use super::LightSample;
use glam::Vec3;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DirectionalLight {
    /// Unit direction towards the light (minus the direction it travels).
    pub to_light: Vec3,
    pub radiance: Vec3,
}

impl DirectionalLight {
    /// The light travelling along `direction`; `None` when it has no direction (zero or not
    /// finite).
    pub fn new(direction: Vec3, radiance: Vec3) -> Option<Self> {
        let to_light = -direction.normalize_or_zero();
        (to_light != Vec3::ZERO && to_light.is_finite()).then_some(Self { to_light, radiance })
    }

    #[inline(always)]
    pub fn sample_li(&self) -> Option<LightSample> {
        Some(LightSample { wi: self.to_light, dist: f32::INFINITY, weight: self.radiance, pdf: 1.0, delta: true })
    }
}
