//! Environment lights: `Lights.SphericalDirectionalLight` (HW5, `../shared/FORMAT-HW4-6.md`
//! section 2.6), an image of the radiance arriving from every direction, infinitely far away.
//!
//! ```json
//! "Textures": {"Images": {"Image": {"_id": "1", "_data": "textures/pisa_latlong.exr"}}},
//! "Lights": {"SphericalDirectionalLight": {"_id": "1", "_type": "latlong", "ImageId": "1", "Sampler": "cosine"}}
//! ```
//! (XML: `<SphericalDirectionalLight id="1" type="probe"><ImageId>1</ImageId>...`.) `_type` is
//! `latlong` (the default) or `probe`; `Sampler` is `uniform`, `cosine` or `importance` (the
//! default, glint's choice where the scene names none: see [`EnvSampling`]).
//!
//! Mappings, for a unit direction `d` ([`EnvMap::uv`]; [`EnvMap::direction`] inverts them):
//! - `latlong`: `u = (1 + atan2(d.x, -d.z) / pi) / 2`, `v = acos(d.y) / pi`, with `v = 0` the top
//!   row (+y) and `-z` (the default camera gaze) at `u = 0.5`;
//! - `probe` (angular map): `r = acos(-d.z) / (pi sqrt(d.x^2 + d.y^2))`, `u = (1 + r d.x) / 2`,
//!   `v = (1 - r d.y) / 2`; the disk of radius 1/2 holds the sphere, `-z` at its centre, `+z`
//!   on its rim.
//!
//! Texels are looked up nearest (`floor(u W)`, `floor(v H)`, clamped to the image); a texel is its
//! raw value (an HDR image's float; 0-255 for an 8-bit image, the units of `BackgroundColor`).
//!
//! Importance sampling draws a texel with probability proportional to its luminance times the
//! solid angle it covers (a [`Distribution2D`] over the image), a point uniformly inside it, and
//! its direction; the density per solid angle is the density over the image divided by the
//! mapping's Jacobian `dw / (du dv)`: `2 pi^2 sin(theta)` for latlong (`theta = pi v`), and
//! `4 pi sin(pi rho) / rho` for probe (`rho = 2 |(u, v) - (1/2, 1/2)|`, the angle from `-z` being
//! `pi rho`; texels whose centre is outside the disk are never drawn).

use super::LightSample;
use crate::develop::luminance;
use crate::sampling::distribution::Distribution2D;
use crate::sampling::warp::{Frame, cosine_hemisphere, uniform_hemisphere};
use crate::texture::Image;
use glam::{Vec2, Vec3};
use std::f32::consts::{FRAC_1_PI, PI, TAU};
use std::sync::Arc;

/// How directions map to the image (`_type`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EnvMapping {
    #[default]
    LatLong,
    Probe,
}

impl EnvMapping {
    /// The accepted `_type` words.
    pub const NAMES: &'static str = "latlong, probe";

    pub fn parse(s: &str) -> Option<EnvMapping> {
        match s.trim().to_ascii_lowercase().as_str() {
            "latlong" => Some(EnvMapping::LatLong),
            "probe" => Some(EnvMapping::Probe),
            _ => None,
        }
    }
}

/// How a surface point draws its direction towards the environment (`Sampler`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EnvSampling {
    /// Uniformly over the hemisphere of the normal, pdf `1 / (2 pi)` (the 2022 course text).
    Uniform,
    /// Cosine-weighted over the hemisphere of the normal, pdf `cos(theta) / pi` (2025).
    Cosine,
    /// By the map's luminance times solid angle (glint's default: at equal samples far less noise
    /// under a map with a small bright source, BENCH.md).
    #[default]
    Importance,
}

impl EnvSampling {
    /// The accepted `Sampler` words.
    pub const NAMES: &'static str = "uniform, cosine, importance";

    pub fn parse(s: &str) -> Option<EnvSampling> {
        match s.trim().to_ascii_lowercase().as_str() {
            "uniform" => Some(EnvSampling::Uniform),
            "cosine" => Some(EnvSampling::Cosine),
            "importance" => Some(EnvSampling::Importance),
            _ => None,
        }
    }
}

/// An image seen in every direction.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvMap {
    pub image: Arc<Image>,
    pub mapping: EnvMapping,
}

impl EnvMap {
    /// The image coordinates in [0, 1]^2 of the unit direction `d`.
    #[inline]
    pub fn uv(&self, d: Vec3) -> Vec2 {
        match self.mapping {
            // acos(y) as atan2(sqrt(x^2 + z^2), y): the same angle, precise near the poles too.
            EnvMapping::LatLong => {
                Vec2::new((1.0 + d.x.atan2(-d.z) / PI) * 0.5, (d.x * d.x + d.z * d.z).sqrt().atan2(d.y) / PI)
            }
            EnvMapping::Probe => {
                let s = (d.x * d.x + d.y * d.y).sqrt();
                if s < 1e-7 {
                    // Straight ahead (-z) is the centre; straight behind is the rim.
                    return if d.z < 0.0 { Vec2::splat(0.5) } else { Vec2::new(1.0, 0.5) };
                }
                // acos(-z) as atan2(s, -z), precise next to -z and +z.
                let r = s.atan2(-d.z) / (PI * s);
                Vec2::new((1.0 + r * d.x) * 0.5, (1.0 - r * d.y) * 0.5)
            }
        }
    }

    /// The unit direction at image coordinates `uv` (the inverse of [`EnvMap::uv`]); `None`
    /// outside a probe's disk.
    #[inline]
    pub fn direction(&self, uv: Vec2) -> Option<Vec3> {
        match self.mapping {
            EnvMapping::LatLong => {
                let (sin_t, cos_t) = (PI * uv.y).sin_cos();
                let (sin_p, cos_p) = (PI * (2.0 * uv.x - 1.0)).sin_cos();
                Some(Vec3::new(sin_t * sin_p, cos_t, -sin_t * cos_p))
            }
            EnvMapping::Probe => {
                let (x, y) = (2.0 * uv.x - 1.0, 1.0 - 2.0 * uv.y);
                let rho = (x * x + y * y).sqrt();
                if rho > 1.0 {
                    return None;
                }
                if rho < 1e-7 {
                    return Some(-Vec3::Z);
                }
                // theta = pi rho, from the nearer pole (1 - rho is exact for rho >= 1/2).
                let (sin_t, cos_t) = if rho <= 0.5 {
                    (PI * rho).sin_cos()
                } else {
                    let (s, c) = (PI * (1.0 - rho)).sin_cos();
                    (s, -c)
                };
                Some(Vec3::new(sin_t * x / rho, sin_t * y / rho, -cos_t))
            }
        }
    }

    /// The solid angle per unit image area at `uv`, `dw / (du dv)` (0 outside a probe's disk).
    #[inline]
    pub fn jacobian(&self, uv: Vec2) -> f32 {
        match self.mapping {
            EnvMapping::LatLong => 2.0 * PI * PI * (PI * uv.y).sin(),
            EnvMapping::Probe => {
                let rho = (2.0 * uv - Vec2::ONE).length();
                match rho {
                    r if r > 1.0 => 0.0,
                    r if r < 1e-6 => 4.0 * PI * PI,
                    r => 4.0 * PI * (PI * r.min(1.0 - r)).sin() / r,
                }
            }
        }
    }

    /// The radiance arriving from the unit direction `d`.
    #[inline]
    pub fn radiance(&self, d: Vec3) -> Vec3 {
        let uv = self.uv(d);
        self.image.nearest(uv)
    }

    /// What importance sampling draws texels by: luminance (negative counts as 0) times the solid
    /// angle per unit image area at the texel's centre.
    fn importance(&self) -> Vec<f32> {
        let (w, h) = (self.image.width as usize, self.image.height as usize);
        let mut f = Vec::with_capacity(w * h);
        for y in 0..h {
            for x in 0..w {
                let centre = Vec2::new((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
                let y_lum = luminance(self.image.texel(x as i64, y as i64).max(Vec3::ZERO));
                f.push(y_lum * self.jacobian(centre));
            }
        }
        f
    }
}

/// A `SphericalDirectionalLight`: the map, how surfaces sample it, and the distribution that
/// importance samples it (built once, shared by clones).
#[derive(Clone, PartialEq)]
pub struct EnvironmentLight {
    pub map: EnvMap,
    pub sampling: EnvSampling,
    distribution: Arc<Distribution2D>,
}

impl std::fmt::Debug for EnvironmentLight {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EnvironmentLight")
            .field("image", &self.map.image)
            .field("mapping", &self.map.mapping)
            .field("sampling", &self.sampling)
            .finish()
    }
}

impl EnvironmentLight {
    pub fn new(map: EnvMap, sampling: EnvSampling) -> EnvironmentLight {
        let (w, h) = (map.image.width as usize, map.image.height as usize);
        let distribution = Arc::new(Distribution2D::new(&map.importance(), w, h));
        EnvironmentLight { map, sampling, distribution }
    }

    /// The radiance a ray escaping along the unit direction `d` sees.
    #[inline]
    pub fn le(&self, d: Vec3) -> Vec3 {
        self.map.radiance(d)
    }

    /// A direction drawn by the map's importance (whatever [`EnvironmentLight::sampling`] says:
    /// this is the sampler that needs no surface).
    // Kept out of line: the Whitted light loop that calls it for every light stays small.
    #[inline(never)]
    pub fn sample_importance(&self, u: Vec2) -> Option<LightSample> {
        let (uv, pdf_uv) = self.distribution.sample(u);
        let jacobian = self.map.jacobian(uv);
        if !(pdf_uv > 0.0 && jacobian > 0.0) {
            return None;
        }
        let wi = self.map.direction(uv)?;
        let pdf = pdf_uv / jacobian;
        Some(LightSample { wi, dist: f32::INFINITY, weight: self.le(wi) / pdf, pdf, delta: false })
    }

    /// The density per solid angle of [`EnvironmentLight::sample_importance`] drawing `wi`.
    #[inline]
    pub fn pdf_importance(&self, wi: Vec3) -> f32 {
        let uv = self.map.uv(wi);
        let jacobian = self.map.jacobian(uv);
        if jacobian > 0.0 { self.distribution.pdf(uv) / jacobian } else { 0.0 }
    }

    /// A direction for a surface point with unit normal `n`, drawn as [`EnvironmentLight::sampling`]
    /// says (uniform and cosine over the hemisphere of `n`).
    // Kept out of line: the Whitted light loop that calls it for every light stays small.
    #[inline(never)]
    pub fn sample_surface(&self, n: Vec3, u: Vec2) -> Option<LightSample> {
        let (local, pdf) = match self.sampling {
            EnvSampling::Importance => return self.sample_importance(u),
            EnvSampling::Uniform => (uniform_hemisphere(u), 0.5 * FRAC_1_PI),
            EnvSampling::Cosine => {
                let d = cosine_hemisphere(u);
                (d, d.z * FRAC_1_PI)
            }
        };
        if pdf <= 0.0 || pdf.is_nan() {
            return None;
        }
        let wi = Frame::new(n).to_world(local);
        Some(LightSample { wi, dist: f32::INFINITY, weight: self.le(wi) / pdf, pdf, delta: false })
    }

    /// The density of [`EnvironmentLight::sample_surface`] drawing `wi` for the normal `n`.
    #[inline]
    pub fn pdf_surface(&self, n: Vec3, wi: Vec3) -> f32 {
        let cos = n.dot(wi);
        match self.sampling {
            EnvSampling::Importance => self.pdf_importance(wi),
            EnvSampling::Uniform if cos > 0.0 => 1.0 / TAU,
            EnvSampling::Cosine if cos > 0.0 => cos * FRAC_1_PI,
            EnvSampling::Uniform | EnvSampling::Cosine => 0.0,
        }
    }
}

#[cfg(test)]
mod tests;
