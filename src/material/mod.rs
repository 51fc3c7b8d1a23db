//! Materials of the course: Blinn-Phong for all, plus perfect mirrors, conductors and dielectrics.
//!
//! Scene format (`Scene.Materials.Material`, `_type` absent = plain):
//! `AmbientReflectance`, `DiffuseReflectance`, `SpecularReflectance` (r g b, default 0),
//! `PhongExponent` (default 1), `MirrorReflectance` (mirror, conductor), `RefractionIndex`
//! (conductor n, dielectric eta), `AbsorptionIndex` (conductor k), `AbsorptionCoefficient`
//! (dielectric, per channel, Beer's law), `Roughness` (glossy, later homeworks).

pub mod fresnel;

use glam::Vec3;

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MaterialKind {
    Plain,
    Mirror,
    Conductor { eta: f32, k: f32 },
    Dielectric { eta: f32, absorption: Vec3 },
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    pub ambient: Vec3,
    pub diffuse: Vec3,
    pub specular: Vec3,
    pub phong_exponent: f32,
    pub mirror: Vec3,
    pub roughness: f32,
    pub kind: MaterialKind,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            ambient: Vec3::ZERO,
            diffuse: Vec3::ZERO,
            specular: Vec3::ZERO,
            phong_exponent: 1.0,
            mirror: Vec3::ZERO,
            roughness: 0.0,
            kind: MaterialKind::Plain,
        }
    }
}

impl Material {
    /// Blinn-Phong response to a light of irradiance `e` from unit direction `wi`, seen from `wo`,
    /// with unit normal `n`: `(kd * max(0, n.wi) + ks * max(0, n.h)^p) * E`.
    #[inline(always)]
    pub fn blinn_phong(&self, n: Vec3, wo: Vec3, wi: Vec3, e: Vec3) -> Vec3 {
        let cos = n.dot(wi);
        if cos <= 0.0 {
            return Vec3::ZERO;
        }
        let mut f = self.diffuse * cos;
        if self.specular != Vec3::ZERO {
            let h = (wi + wo).normalize_or_zero();
            let nh = n.dot(h).max(0.0);
            f += self.specular * phong_lobe(nh, self.phong_exponent);
        }
        f * e
    }
}

/// `nh^p`. The course's exponents are whole numbers, for which repeated squaring is several
/// times cheaper than `powf` (and as accurate to a few ulps).
#[inline]
fn phong_lobe(nh: f32, p: f32) -> f32 {
    if p == p.trunc() && (0.0..=65536.0).contains(&p) { nh.powi(p as i32) } else { nh.powf(p) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn whole_exponents_take_the_fast_path_and_agree_with_powf() {
        for p in [0.0f32, 1.0, 2.0, 50.0, 300.0, 1000.0, 2.5, 0.3] {
            for nh in [0.0f32, 0.1, 0.5, 0.9, 0.999, 1.0] {
                let (fast, slow) = (phong_lobe(nh, p), nh.powf(p));
                assert!((fast - slow).abs() <= 1e-5 * slow.max(1e-30), "{nh}^{p}: {fast} vs {slow}");
            }
        }
    }

    #[test]
    fn blinn_phong_terms() {
        let m = Material {
            diffuse: Vec3::splat(0.5),
            specular: Vec3::splat(1.0),
            phong_exponent: 10.0,
            ..Default::default()
        };
        // Light and viewer along the normal: h = n, full diffuse and specular.
        let r = m.blinn_phong(Vec3::Z, Vec3::Z, Vec3::Z, Vec3::ONE);
        assert!((r - Vec3::splat(1.5)).length() < 1e-6);
        // Light below the horizon: nothing.
        assert_eq!(m.blinn_phong(Vec3::Z, Vec3::Z, -Vec3::Z, Vec3::ONE), Vec3::ZERO);
        // Grazing viewer: specular falls off with the exponent.
        let wi = Vec3::new(1.0, 0.0, 1.0).normalize();
        let wo = Vec3::new(-1.0, 0.0, 1.0).normalize();
        let r = m.blinn_phong(Vec3::Z, wo, wi, Vec3::ONE);
        assert!((r.x - (0.5 * wi.z + 1.0)).abs() < 1e-5); // h = n here
    }
}
