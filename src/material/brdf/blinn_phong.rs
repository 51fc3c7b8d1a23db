//! The Blinn-Phong models (`OriginalBlinnPhong`, the course's HW1-HW3 shading and the default;
//! `ModifiedBlinnPhong`, plain or `normalized`): a specular term in `cos^p(alpha_h)`, the angle
//! between the normal and the half vector `h = norm(wi + wo)` (`../shared/FORMAT-HW4-6.md` 3.2,
//! which notes that the BRDF document's `cos^n(alpha_r)` for the modified model is a typo).
//!
//! Scene format: `BRDFs.OriginalBlinnPhong` / `BRDFs.ModifiedBlinnPhong` (`_normalized`,
//! default false), read by `scene::load::brdfs`.

use super::{Bsdf, phong_lobe};
use glam::Vec3;
use std::f32::consts::{FRAC_1_PI, PI};

/// `kd cos(theta_i) + ks cos^p(alpha_h)` (this is `f cos(theta_i)` with the course's
/// `f = kd + ks cos^p(alpha_h) / cos(theta_i)`).
#[inline(always)]
pub(super) fn original(b: &Bsdf, wo: Vec3, wi: Vec3) -> Vec3 {
    let cos = b.n.dot(wi);
    if cos <= 0.0 {
        return Vec3::ZERO;
    }
    let mut f = b.kd * cos;
    if b.ks != Vec3::ZERO {
        let h = (wi + wo).normalize_or_zero();
        let nh = b.n.dot(h).max(0.0);
        f += b.ks * phong_lobe(nh, b.exponent);
    }
    f
}

/// `(kd + ks cos^p(alpha_h)) cos(theta_i)`, or normalized
/// `(kd / pi + ks (p + 8) / (8 pi) cos^p(alpha_h)) cos(theta_i)`.
pub(super) fn modified(b: &Bsdf, wo: Vec3, wi: Vec3, normalized: bool) -> Vec3 {
    let cos = b.n.dot(wi);
    if cos <= 0.0 {
        return Vec3::ZERO;
    }
    let mut f = b.kd * if normalized { FRAC_1_PI } else { 1.0 };
    if b.ks != Vec3::ZERO {
        let cs = if normalized { (b.exponent + 8.0) / (8.0 * PI) } else { 1.0 };
        let h = (wi + wo).normalize_or_zero();
        let nh = b.n.dot(h).max(0.0);
        f += b.ks * (cs * phong_lobe(nh, b.exponent));
    }
    f * cos
}
