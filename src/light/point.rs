//! Point lights: `Lights.PointLight` with `Position`, `Intensity` (r g b) and optional
//! `Transformations`; a point at distance d receives `I / d^2`.

use super::{LightSample, towards};
use glam::Vec3;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointLight {
    pub position: Vec3,
    pub intensity: Vec3,
}

impl PointLight {
    #[inline(always)]
    pub fn sample_li(&self, from: Vec3) -> Option<LightSample> {
        let (wi, dist, d2) = towards(from, self.position)?;
        Some(LightSample { wi, dist, weight: self.intensity / d2, pdf: 1.0, delta: true })
    }
}
