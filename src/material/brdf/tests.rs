//! Tests of the reflection models: `eval` against the course's formulas (written out here
//! independently, in angles), `sample` against `pdf` (chi-square), `sample`'s weight against
//! `eval`, and the estimate `f / pdf` against the integral of `eval`.

use super::*;
use crate::sampling::warp::tests::{Lcg, chi_square, chi_square_passes, integrate_over_sphere};
use crate::sampling::warp::uniform_hemisphere;
use std::f64::consts::PI;

fn bsdf(model: Brdf, kd: f32, ks: f32, exponent: f32) -> Bsdf {
    Bsdf { model, kd: Vec3::splat(kd), ks: Vec3::splat(ks), exponent, n: Vec3::Z }
}

fn blinn(kd: f32, ks: f32, exponent: f32) -> Bsdf {
    bsdf(Brdf::OriginalBlinnPhong, kd, ks, exponent)
}

/// Gold as brdf_torrancesparrow.xml gives it.
const GOLD: Fresnel = Fresnel::Conductor { n: 0.37, k: 2.82 };

/// Every model, each normalized variant and Torrance-Sparrow with and without `kdfresnel`.
fn all_models() -> Vec<(&'static str, Brdf)> {
    vec![
        ("OriginalBlinnPhong", Brdf::OriginalBlinnPhong),
        ("ModifiedBlinnPhong", Brdf::ModifiedBlinnPhong { normalized: false }),
        ("ModifiedBlinnPhong normalized", Brdf::ModifiedBlinnPhong { normalized: true }),
        ("OriginalPhong", Brdf::OriginalPhong),
        ("ModifiedPhong", Brdf::ModifiedPhong { normalized: false }),
        ("ModifiedPhong normalized", Brdf::ModifiedPhong { normalized: true }),
        ("TorranceSparrow", Brdf::TorranceSparrow { kdfresnel: false, fresnel: GOLD }),
        ("TorranceSparrow kdfresnel", Brdf::TorranceSparrow { kdfresnel: true, fresnel: GOLD }),
        (
            "TorranceSparrow dielectric",
            Brdf::TorranceSparrow { kdfresnel: true, fresnel: Fresnel::Dielectric { n: 1.5 } },
        ),
    ]
}

fn angle(a: [f64; 3], b: [f64; 3]) -> f64 {
    let dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let la = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    let lb = (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]).sqrt();
    (dot / (la * lb)).clamp(-1.0, 1.0).acos()
}

/// FORMAT-HW4-6's Rs and Rp at `cos b`.
fn conductor_fresnel(n: f64, k: f64, c: f64) -> f64 {
    let nk = n * n + k * k;
    let rs = (nk - 2.0 * n * c + c * c) / (nk + 2.0 * n * c + c * c);
    let rp = (nk * c * c - 2.0 * n * c + 1.0) / (nk * c * c + 2.0 * n * c + 1.0);
    (rs + rp) / 2.0
}

/// The course's `f(wi, wo)` of FORMAT-HW4-6 3.2 for the normal (0, 0, 1), in angles and f64.
fn course_f(model: Brdf, kd: f64, ks: f64, p: f64, wo: Vec3, wi: Vec3) -> f64 {
    let (wo, wi) = (wo.as_dvec3().to_array(), wi.as_dvec3().to_array());
    let n = [0.0, 0.0, 1.0];
    let theta_i = angle(n, wi);
    let theta_o = angle(n, wo);
    if theta_i >= PI / 2.0 {
        return 0.0;
    }
    let mirror_wi = [-wi[0], -wi[1], wi[2]];
    let alpha_r = angle(wo, mirror_wi);
    let h = [wi[0] + wo[0], wi[1] + wo[1], wi[2] + wo[2]];
    let alpha_h = angle(n, h);
    let cos_p = |a: f64| a.cos().max(0.0).powf(p);
    match model {
        Brdf::OriginalBlinnPhong => kd + ks * cos_p(alpha_h) / theta_i.cos(),
        Brdf::OriginalPhong => kd + ks * cos_p(alpha_r) / theta_i.cos(),
        Brdf::ModifiedPhong { normalized: false } => kd + ks * cos_p(alpha_r),
        Brdf::ModifiedPhong { normalized: true } => kd / PI + ks * (p + 2.0) / (2.0 * PI) * cos_p(alpha_r),
        Brdf::ModifiedBlinnPhong { normalized: false } => kd + ks * cos_p(alpha_h),
        Brdf::ModifiedBlinnPhong { normalized: true } => kd / PI + ks * (p + 8.0) / (8.0 * PI) * cos_p(alpha_h),
        Brdf::TorranceSparrow { kdfresnel, fresnel } => {
            let hl = (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt();
            let h = [h[0] / hl, h[1] / hl, h[2] / hl];
            let cos_beta = wo[0] * h[0] + wo[1] * h[1] + wo[2] * h[2];
            // FORMAT-HW4-6 says F at wo.h; the reference image says at cos(theta_i) (see
            // torrance_sparrow's module doc), which is what glint follows.
            let cos_f = theta_i.cos();
            let f = match fresnel {
                Fresnel::Conductor { n, k } => conductor_fresnel(n as f64, k as f64, cos_f),
                // Air into glass: the exact dielectric formula.
                Fresnel::Dielectric { n: eta } => {
                    let eta = eta as f64;
                    let cos_t = (1.0 - (1.0 - cos_f * cos_f) / (eta * eta)).sqrt();
                    let rs = (cos_f - eta * cos_t) / (cos_f + eta * cos_t);
                    let rp = (eta * cos_f - cos_t) / (eta * cos_f + cos_t);
                    (rs * rs + rp * rp) / 2.0
                }
                Fresnel::One => 1.0,
            };
            let d = (p + 2.0) / (2.0 * PI) * cos_p(alpha_h);
            let (nh, no, ni) = (alpha_h.cos(), theta_o.cos(), theta_i.cos());
            let g = 1f64.min(2.0 * nh * no / cos_beta).min(2.0 * nh * ni / cos_beta);
            let diffuse = if kdfresnel { (1.0 - f) * kd / PI } else { kd / PI };
            diffuse + ks * d * f * g / (4.0 * ni * no)
        }
    }
}

#[test]
fn every_model_evaluates_the_course_formula() {
    let mut rng = Lcg(3);
    // Random pairs on the upper hemisphere, plus the mirror configuration (h = n, alpha_r = 0).
    let mut pairs: Vec<(Vec3, Vec3)> =
        (0..400).map(|_| (uniform_hemisphere(rng.next_2d()), uniform_hemisphere(rng.next_2d()))).collect();
    let wi = Vec3::new(0.6, 0.0, 0.8);
    pairs.push((Vec3::new(-0.6, 0.0, 0.8), wi));
    pairs.push((Vec3::Z, Vec3::Z));
    // And a light below the surface: nothing.
    pairs.push((Vec3::Z, Vec3::new(0.6, 0.0, -0.8)));
    for (name, model) in all_models() {
        for p in [1.0f32, 7.0, 50.0] {
            let m = bsdf(model, 0.4, 0.7, p);
            for &(wo, wi) in &pairs {
                let expected = course_f(model, 0.4, 0.7, p as f64, wo, wi) * (wi.z.max(0.0) as f64);
                let got = m.eval(wo, wi);
                assert!(got.x == got.y && got.y == got.z, "{name}: grey in, grey out");
                let tol = 2e-4 * expected.abs().max(1e-2);
                assert!(
                    (got.x as f64 - expected).abs() <= tol,
                    "{name} p={p}: eval({wo}, {wi}) = {} against the formula's {expected}",
                    got.x
                );
            }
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

#[test]
fn torrance_sparrow_uses_the_conductor_fresnel_of_the_reference() {
    // Viewer and light along the normal: D = (p+2)/(2 pi), G = 1, F = F(1), so
    // eval = kd/pi + ks D F / 4 (FORMAT-HW4-6 3.2: the HW1 conductor formula, not Schlick).
    // Here cos(theta_i) = wo.h = 1, so the angle F is taken at does not matter; the grazing
    // case below does.
    let (kd, ks, p) = (0.5f32, 1.0f32, 50.0f32);
    let f0 = ((0.37f32 - 1.0).powi(2) + 2.82f32.powi(2)) / ((0.37f32 + 1.0).powi(2) + 2.82f32.powi(2));
    let d = (p + 2.0) / (2.0 * std::f32::consts::PI);
    for kdfresnel in [false, true] {
        let m = bsdf(Brdf::TorranceSparrow { kdfresnel, fresnel: GOLD }, kd, ks, p);
        let diffuse = if kdfresnel { (1.0 - f0) * kd } else { kd } / std::f32::consts::PI;
        let expected = diffuse + ks * d * f0 / 4.0;
        assert!((m.eval(Vec3::Z, Vec3::Z).x - expected).abs() < 1e-5, "kdfresnel {kdfresnel}");
    }
    // Light at grazing incidence, viewer along n: F is taken at cos(theta_i) = 0.1, not at
    // wo.h = 0.74 (what brdf_torrancesparrow.png shows on its rim).
    let wi = Vec3::new((1.0f32 - 0.01).sqrt(), 0.0, 0.1);
    let gold = bsdf(Brdf::TorranceSparrow { kdfresnel: false, fresnel: GOLD }, 0.0, 1.0, 5.0);
    let one = bsdf(Brdf::TorranceSparrow { kdfresnel: false, fresnel: Fresnel::One }, 0.0, 1.0, 5.0);
    let ratio = gold.eval(Vec3::Z, wi).x / one.eval(Vec3::Z, wi).x;
    assert!((ratio - crate::material::fresnel::conductor(0.1, 0.37, 2.82)).abs() < 1e-5, "{ratio}");
    // A viewer below the surface sees no specular term (and no division by zero).
    let m = bsdf(Brdf::TorranceSparrow { kdfresnel: false, fresnel: GOLD }, 0.0, 1.0, p);
    assert_eq!(m.eval(Vec3::new(0.0, 0.6, -0.8), Vec3::Z), Vec3::ZERO);
    // Without an index the microfacets reflect everything and kdfresnel changes nothing.
    let one = bsdf(Brdf::TorranceSparrow { kdfresnel: true, fresnel: Fresnel::One }, kd, 0.0, p);
    assert!((one.eval(Vec3::Z, Vec3::Z).x - kd / std::f32::consts::PI).abs() < 1e-6);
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
fn every_model_samples_follow_its_pdf() {
    let oblique = Vec3::new(0.6, 0.0, 0.8);
    let grazing = Vec3::new(0.95, 0.0, 0.312).normalize();
    for (name, model) in all_models() {
        check_sampling(&format!("{name}, specular 20"), &bsdf(model, 0.0, 1.0, 20.0), oblique);
        check_sampling(&format!("{name}, mixed 50"), &bsdf(model, 0.4, 0.6, 50.0), oblique);
        check_sampling(&format!("{name}, mixed 5, grazing"), &bsdf(model, 0.3, 0.6, 5.0), grazing);
    }
}

/// `E[f / pdf]` over [`Bsdf::sample`] (missed samples count 0) against a quadrature of `eval`
/// over the sphere: sampling reaches every direction the model reflects from.
fn check_estimate(name: &str, m: &Bsdf, wo: Vec3) {
    let integral = integrate_over_sphere(800, |d| m.eval(wo, d).x as f64);
    let mut rng = Lcg(11);
    let n = 200_000;
    let (mut sum, mut sq) = (0.0f64, 0.0f64);
    for _ in 0..n {
        if let Some(s) = m.sample(wo, rng.next_2d()) {
            let w = (s.f.x / s.pdf) as f64;
            sum += w;
            sq += w * w;
        }
    }
    let mean = sum / n as f64;
    let stderr = ((sq / n as f64 - mean * mean).max(0.0) / n as f64).sqrt();
    // Four standard errors, plus what the quadrature of a sharp lobe may miss.
    assert!(
        (mean - integral).abs() <= 4.0 * stderr + 3e-3 * integral,
        "{name}: estimate {mean} +- {stderr} against the integral {integral}"
    );
}

#[test]
fn every_model_estimates_its_reflectance_without_bias() {
    for (name, model) in all_models() {
        check_estimate(&format!("{name} along n"), &bsdf(model, 0.3, 0.6, 10.0), Vec3::Z);
        check_estimate(&format!("{name} oblique"), &bsdf(model, 0.3, 0.6, 50.0), Vec3::new(0.6, 0.0, 0.8));
    }
}

#[test]
fn the_normalized_phong_lobe_reflects_exactly_ks_along_the_normal() {
    // Seen along n, alpha_r = theta_i, so the integral of (p+2)/(2 pi) cos^(p+1) is exactly 1;
    // the normalized diffuse part reflects kd.
    for p in [1.0f32, 10.0, 50.0] {
        let m = bsdf(Brdf::ModifiedPhong { normalized: true }, 0.0, 1.0, p);
        let r = integrate_over_sphere(800, |d| m.eval(Vec3::Z, d).x as f64);
        assert!((r - 1.0).abs() < 3e-3, "p = {p}: {r}");
    }
    let m = bsdf(Brdf::ModifiedBlinnPhong { normalized: true }, 0.5, 0.0, 1.0);
    let r = integrate_over_sphere(800, |d| m.eval(Vec3::Z, d).x as f64);
    assert!((r - 0.5).abs() < 1e-3, "{r}");
}

#[test]
fn a_black_model_samples_nothing() {
    for (_, model) in all_models() {
        let m = bsdf(model, 0.0, 0.0, 1.0);
        assert!(m.sample(Vec3::Z, Vec2::splat(0.3)).is_none());
        assert_eq!(m.pdf(Vec3::Z, Vec3::Z), 0.0);
    }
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
    assert!((albedo - PI * 0.25).abs() < 1e-3, "{albedo}");
}
