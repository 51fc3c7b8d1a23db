//! The Phong models (`OriginalPhong`; `ModifiedPhong`, plain or `normalized`): a specular term in
//! `cos^p(alpha_r)`, the angle between `wo` and the mirror image of `wi` about the normal
//! (`../shared/FORMAT-HW4-6.md` 3.2). The cosine is clamped at 0.
//!
//! Scene format: `BRDFs.OriginalPhong` / `BRDFs.ModifiedPhong` (`_normalized`, default false),
//! read by `scene::load::brdfs`.

use super::{Bsdf, phong_lobe};
use glam::Vec3;
use std::f32::consts::{FRAC_1_PI, PI};

/// `cos(alpha_r)`, clamped at 0: `r . wo` with `r` the mirror image of `wi` about `n`
/// (`cos_i = n . wi`).
#[inline]
fn cos_alpha_r(n: Vec3, wo: Vec3, wi: Vec3, cos_i: f32) -> f32 {
    let r = 2.0 * cos_i * n - wi;
    r.dot(wo).max(0.0)
}

/// `kd cos(theta_i) + ks cos^p(alpha_r)` (`f cos(theta_i)` with the course's
/// `f = kd + ks cos^p(alpha_r) / cos(theta_i)`).
pub(super) fn original(b: &Bsdf, wo: Vec3, wi: Vec3) -> Vec3 {
    let cos = b.n.dot(wi);
    if cos <= 0.0 {
        return Vec3::ZERO;
    }
    let mut f = b.kd * cos;
    if b.ks != Vec3::ZERO {
        f += b.ks * phong_lobe(cos_alpha_r(b.n, wo, wi, cos), b.exponent);
    }
    f
}

/// `(kd + ks cos^p(alpha_r)) cos(theta_i)`, or normalized
/// `(kd / pi + ks (p + 2) / (2 pi) cos^p(alpha_r)) cos(theta_i)`.
pub(super) fn modified(b: &Bsdf, wo: Vec3, wi: Vec3, normalized: bool) -> Vec3 {
    let cos = b.n.dot(wi);
    if cos <= 0.0 {
        return Vec3::ZERO;
    }
    let mut f = b.kd * if normalized { FRAC_1_PI } else { 1.0 };
    if b.ks != Vec3::ZERO {
        let cs = if normalized { (b.exponent + 2.0) / (2.0 * PI) } else { 1.0 };
        f += b.ks * (cs * phong_lobe(cos_alpha_r(b.n, wo, wi, cos), b.exponent));
    }
    f * cos
}
