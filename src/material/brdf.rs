//! Reflection models for light that is not perfectly specular: what a surface sends towards the
//! viewer from light arriving from one direction, and how to sample that direction.
//!
//! A [`Bsdf`] is a material's reflection model at one point, with its inputs resolved (today
//! constants of the material; later textures) and the normal it is expressed around. Its three
//! functions agree with each other:
//! - `eval(wo, wi)`: the reflected radiance per unit of what arrives from `wi`, *including* the
//!   cosine at the surface (`f(wo, wi) |n . wi|`, yocto-gl's `eval_bsdfcos`), so that the course's
//!   direct lighting is `eval(wo, wi) * E`;
//! - `sample(wo, u)`: a direction `wi` with `eval(wo, wi)` and the density `pdf(wo, wi)` it was
//!   drawn with (per unit solid angle);
//! - `pdf(wo, wi)`.
//!
//! Directions are unit vectors pointing away from the surface: `wo` towards the viewer, `wi`
//! towards the light.
//!
//! Models ([`Brdf`]):
//! - `BlinnPhong`, the course's HW1-HW3 model: `eval = kd max(0, n.wi) + ks max(0, n.h)^p` for
//!   `n.wi > 0` (h the half vector), sampled as a mixture of a cosine lobe (for `kd`) and a
//!   `cos^p` lobe of half vectors (for `ks`), weighted by their average reflectances.

use crate::sampling::warp::{self, Frame};
use glam::{Vec2, Vec3};

/// The closed set of reflection models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Brdf {
    /// `kd cos + ks (n.h)^p`, as the course's HW1-HW3 define it (not energy conserving: the course
    /// leaves out the 1/pi of a Lambertian surface).
    #[default]
    BlinnPhong,
}

/// A reflection model at one point of a surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bsdf {
    pub model: Brdf,
    /// Diffuse and specular reflectances, and the specular exponent.
    pub kd: Vec3,
    pub ks: Vec3,
    pub exponent: f32,
    /// The unit normal the model is expressed around.
    pub n: Vec3,
}

/// A direction drawn from a [`Bsdf`] (or from a material's specular part).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BsdfSample {
    pub wi: Vec3,
    /// `eval(wo, wi)` (for a specular event: the weight of its direction).
    pub f: Vec3,
    /// Density per unit solid angle (for a specular event: the probability of choosing it).
    pub pdf: f32,
    /// Whether `wi` is one direction of a perfectly specular event (no density to compare).
    pub delta: bool,
}

impl Bsdf {
    /// Whether the model reflects nothing from lights (mirrors and glass usually).
    #[inline]
    pub fn is_black(&self) -> bool {
        self.kd == Vec3::ZERO && self.ks == Vec3::ZERO
    }

    /// `f(wo, wi) |n . wi|`.
    #[inline(always)]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        match self.model {
            Brdf::BlinnPhong => {
                let cos = self.n.dot(wi);
                if cos <= 0.0 {
                    return Vec3::ZERO;
                }
                let mut f = self.kd * cos;
                if self.ks != Vec3::ZERO {
                    let h = (wi + wo).normalize_or_zero();
                    let nh = self.n.dot(h).max(0.0);
                    f += self.ks * phong_lobe(nh, self.exponent);
                }
                f
            }
        }
    }

    /// The share of samples [`Bsdf::sample`] draws from the diffuse lobe.
    #[inline]
    fn diffuse_share(&self) -> f32 {
        let (d, s) = (average(self.kd), if self.ks == Vec3::ZERO { 0.0 } else { average(self.ks) });
        if d + s > 0.0 { d / (d + s) } else { 0.0 }
    }

    /// A direction towards which light is reflected into `wo`, and its weight and density; `None`
    /// when the model reflects nothing or the drawn direction is below the surface.
    pub fn sample(&self, wo: Vec3, u: Vec2) -> Option<BsdfSample> {
        match self.model {
            Brdf::BlinnPhong => {
                if self.is_black() {
                    return None;
                }
                let frame = Frame::new(self.n);
                let share = self.diffuse_share();
                let wi = if u.x < share {
                    let u = Vec2::new(u.x / share, u.y);
                    frame.to_world(warp::cosine_hemisphere(u))
                } else {
                    let u = Vec2::new(((u.x - share) / (1.0 - share)).min(1.0 - f32::EPSILON), u.y);
                    let h = frame.to_world(warp::power_cosine(u, self.exponent));
                    2.0 * wo.dot(h) * h - wo
                };
                let pdf = self.pdf(wo, wi);
                if self.n.dot(wi) <= 0.0 || pdf <= 0.0 || !wi.is_finite() {
                    return None;
                }
                Some(BsdfSample { wi, f: self.eval(wo, wi), pdf, delta: false })
            }
        }
    }

    /// The density of [`Bsdf::sample`] drawing `wi` when seen from `wo`.
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        match self.model {
            Brdf::BlinnPhong => {
                let cos = self.n.dot(wi);
                if cos <= 0.0 || self.is_black() {
                    return 0.0;
                }
                let share = self.diffuse_share();
                let mut pdf = share * warp::pdf_cosine_hemisphere(cos);
                if share < 1.0 {
                    let h = (wi + wo).normalize_or_zero();
                    let wo_h = wo.dot(h);
                    if wo_h > 0.0 {
                        let pdf_h = warp::pdf_power_cosine(self.n.dot(h), self.exponent);
                        pdf += (1.0 - share) * pdf_h / (4.0 * wo_h);
                    }
                }
                pdf
            }
        }
    }
}

fn average(v: Vec3) -> f32 {
    (v.x + v.y + v.z) / 3.0
}

/// `nh^p`. The course's exponents are whole numbers, for which repeated squaring is several
/// times cheaper than `powf` (and as accurate to a few ulps).
#[inline]
pub(crate) fn phong_lobe(nh: f32, p: f32) -> f32 {
    if p == p.trunc() && (0.0..=65536.0).contains(&p) { nh.powi(p as i32) } else { nh.powf(p) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::warp::tests::{Lcg, chi_square, chi_square_passes, integrate_over_sphere};

    fn blinn(kd: f32, ks: f32, exponent: f32) -> Bsdf {
        Bsdf { model: Brdf::BlinnPhong, kd: Vec3::splat(kd), ks: Vec3::splat(ks), exponent, n: Vec3::Z }
    }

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
        let m = blinn(0.5, 1.0, 10.0);
        // Light and viewer along the normal: h = n, full diffuse and specular.
        assert!((m.eval(Vec3::Z, Vec3::Z) - Vec3::splat(1.5)).length() < 1e-6);
        // Light below the horizon: nothing.
        assert_eq!(m.eval(Vec3::Z, -Vec3::Z), Vec3::ZERO);
        // Mirror-symmetric light and viewer: h = n.
        let wi = Vec3::new(1.0, 0.0, 1.0).normalize();
        let wo = Vec3::new(-1.0, 0.0, 1.0).normalize();
        assert!((m.eval(wo, wi).x - (0.5 * wi.z + 1.0)).abs() < 1e-5);
    }

    /// Sampled directions follow `pdf` (chi-square), `pdf` integrates to at most 1 (what falls
    /// below the horizon is lost), and each sample carries `eval` and `pdf` of its direction.
    fn check_sampling(name: &str, m: &Bsdf, wo: Vec3) {
        let mut rng = Lcg(5);
        let mut samples = Vec::new();
        let tries = 200_000;
        for _ in 0..tries {
            if let Some(s) = m.sample(wo, rng.next_2d()) {
                assert!((s.pdf - m.pdf(wo, s.wi)).abs() <= 1e-4 * s.pdf, "{name}: pdf of a sample");
                assert_eq!(s.f, m.eval(wo, s.wi), "{name}: eval of a sample");
                assert!(!s.delta);
                samples.push(s.wi);
            }
        }
        let total = integrate_over_sphere(600, |d| m.pdf(wo, d) as f64);
        let kept = samples.len() as f64 / tries as f64;
        assert!(total <= 1.0 + 3e-3, "{name}: pdf integrates to {total}");
        assert!((total - kept).abs() < 1e-2, "{name}: pdf integrates to {total}, {kept} of samples kept");
        // The chi-square test of the kept samples against the pdf renormalised to them.
        let (stat, dof) = chi_square(&samples, |d| m.pdf(wo, d) as f64 / total);
        assert!(chi_square_passes(stat, dof), "{name}: chi-square {stat:.1} for {dof} degrees of freedom");
    }

    #[test]
    fn blinn_phong_samples_follow_its_pdf() {
        let oblique = Vec3::new(0.6, 0.0, 0.8);
        check_sampling("diffuse", &blinn(0.7, 0.0, 1.0), oblique);
        check_sampling("specular 20", &blinn(0.0, 1.0, 20.0), oblique);
        check_sampling("mixed 5", &blinn(0.3, 0.6, 5.0), Vec3::Z);
        check_sampling("mixed 100, grazing", &blinn(0.5, 0.5, 100.0), Vec3::new(0.95, 0.0, 0.312).normalize());
    }

    #[test]
    fn a_black_model_samples_nothing() {
        let m = blinn(0.0, 0.0, 1.0);
        assert!(m.sample(Vec3::Z, Vec2::splat(0.3)).is_none());
        assert_eq!(m.pdf(Vec3::Z, Vec3::Z), 0.0);
    }

    #[test]
    fn the_diffuse_term_reflects_pi_times_kd() {
        // The course's diffuse term has no 1/pi: under uniform light from the hemisphere it
        // reflects pi * kd. The estimate through sample() (f / pdf) must say so.
        let m = blinn(0.25, 0.0, 1.0);
        let mut rng = Lcg(9);
        let n = 100_000;
        let mut sum = 0.0f64;
        for _ in 0..n {
            if let Some(s) = m.sample(Vec3::Z, rng.next_2d()) {
                sum += (s.f.x / s.pdf) as f64;
            }
        }
        let albedo = sum / n as f64;
        assert!((albedo - std::f64::consts::PI * 0.25).abs() < 1e-3, "{albedo}");
    }
}
