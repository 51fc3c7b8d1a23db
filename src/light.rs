//! Lights: the scene-wide ambient term and point lights (area lights arrive with HW3).
//!
//! Format: `Lights.AmbientLight` "r g b"; `Lights.PointLight` with `Position`, `Intensity` and
//! optional `Transformations`. A point light of intensity I gives irradiance I / d^2.

use glam::Vec3;

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Light {
    Point { position: Vec3, intensity: Vec3 },
}
