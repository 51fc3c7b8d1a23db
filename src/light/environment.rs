//! Environment maps for `Lights.SphericalDirectionalLight` (HW5, `../shared/FORMAT-HW4-6.md`
//! section 2.6): the radiance arriving from each direction, read from a linear image.
//!
//! This is the map lookup alone; the light (sampling, the loader's `ImageId` and rays that miss
//! seeing it) is to come. Mappings, for a unit direction `d`:
//! - `latlong` (the default): `u = (1 + atan2(d.x, -d.z) / pi) / 2`, `v = acos(d.y) / pi`, with
//!   `v = 0` the top row (+y) and `-z` (the default camera gaze) at `u = 0.5`;
//! - `probe` (angular map): `r = acos(-d.z) / (pi sqrt(d.x^2 + d.y^2))`, `u = (1 + r d.x) / 2`,
//!   `v = (1 - r d.y) / 2`.
//!
//! Texels are looked up nearest (`floor(u W)`, `floor(v H)`, clamped to the image).

use crate::film::Film;
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// How directions map to the image.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EnvMapping {
    #[default]
    LatLong,
    Probe,
}

/// A linear image seen in every direction.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvMap {
    pub image: Film,
    pub mapping: EnvMapping,
}

impl EnvMap {
    /// The image coordinates in [0, 1]^2 of the unit direction `d`.
    pub fn uv(&self, d: Vec3) -> Vec2 {
        match self.mapping {
            EnvMapping::LatLong => Vec2::new((1.0 + d.x.atan2(-d.z) / PI) * 0.5, d.y.clamp(-1.0, 1.0).acos() / PI),
            EnvMapping::Probe => {
                let s = (d.x * d.x + d.y * d.y).sqrt();
                if s < 1e-7 {
                    // Straight ahead (-z) is the centre; straight behind is the rim.
                    return if d.z < 0.0 { Vec2::splat(0.5) } else { Vec2::new(1.0, 0.5) };
                }
                let r = (-d.z).clamp(-1.0, 1.0).acos() / (PI * s);
                Vec2::new((1.0 + r * d.x) * 0.5, (1.0 - r * d.y) * 0.5)
            }
        }
    }

    /// The radiance arriving from the unit direction `d` (black for an empty image).
    pub fn radiance(&self, d: Vec3) -> Vec3 {
        let (w, h) = (self.image.width, self.image.height);
        if w == 0 || h == 0 {
            return Vec3::ZERO;
        }
        let uv = self.uv(d);
        let texel = |t: f32, n: u32| ((t * n as f32) as i64).clamp(0, n as i64 - 1) as usize;
        self.image.pixels[texel(uv.y, h) * w as usize + texel(uv.x, w)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 4x2 map whose texel i has the value i.
    fn map(mapping: EnvMapping) -> EnvMap {
        EnvMap { image: Film { width: 4, height: 2, pixels: (0..8).map(|i| Vec3::splat(i as f32)).collect() }, mapping }
    }

    #[test]
    fn latlong_puts_minus_z_in_the_middle_and_up_on_the_top_row() {
        let m = map(EnvMapping::LatLong);
        assert_eq!(m.uv(-Vec3::Z), Vec2::new(0.5, 0.5));
        assert!(m.uv(Vec3::Y).y.abs() < 1e-6, "up is the top row (u is arbitrary at the poles)");
        assert!((m.uv(-Vec3::Y).y - 1.0).abs() < 1e-6);
        // +x is a quarter turn right of -z: u = 0.75; -x: u = 0.25; +z at the seam.
        assert!((m.uv(Vec3::X) - Vec2::new(0.75, 0.5)).length() < 1e-6);
        assert!((m.uv(-Vec3::X) - Vec2::new(0.25, 0.5)).length() < 1e-6);
        assert!((m.uv(Vec3::Z).x - 1.0).abs() < 1e-6);
        // Texels: a little above the horizon towards +x is row 0, column 3.
        assert_eq!(m.radiance(Vec3::new(1.0, 0.1, 0.0).normalize()), Vec3::splat(3.0));
        assert_eq!(m.radiance(Vec3::new(-1.0, -0.1, 0.0).normalize()), Vec3::splat(5.0));
        assert_eq!(m.radiance(Vec3::Z), Vec3::splat(7.0), "u = 1 is clamped to the last column");
    }

    #[test]
    fn probe_maps_the_sphere_into_the_disk() {
        let m = map(EnvMapping::Probe);
        assert_eq!(m.uv(-Vec3::Z), Vec2::splat(0.5));
        // Sideways (90 degrees from -z) is half way to the rim: r |d_xy| = 1/2.
        assert!((m.uv(Vec3::X) - Vec2::new(0.75, 0.5)).length() < 1e-6);
        assert!((m.uv(Vec3::Y) - Vec2::new(0.5, 0.25)).length() < 1e-6, "up is towards the top row");
        // Almost straight behind: near the rim.
        let uv = m.uv(Vec3::new(1e-3, 0.0, 1.0).normalize());
        assert!((uv - Vec2::new(1.0, 0.5)).length() < 1e-3, "{uv}");
        assert_eq!(m.uv(Vec3::Z), Vec2::new(1.0, 0.5));
        let empty = EnvMap { image: Film { width: 0, height: 0, pixels: vec![] }, mapping: EnvMapping::Probe };
        assert_eq!(empty.radiance(Vec3::X), Vec3::ZERO);
    }
}
