//! Importance sampling of the reflection models: a mixture of a cosine lobe around the normal
//! (for the diffuse part) and a `cos^p` lobe (for the specular part), one chosen per sample.
//!
//! The specular lobe follows the model's highlight:
//! - Phong models: directions `wi` with density `(p + 1) / (2 pi) cos^p` of their angle to the
//!   mirror direction of `wo` (which is `alpha_r`: the angle between `wo` and the mirror image of
//!   `wi`);
//! - Blinn-Phong and Torrance-Sparrow: half vectors `h` with density `(p + 1) / (2 pi) cos^p` of
//!   `alpha_h`, reflected into `wi = 2 (wo.h) h - wo`, whose density is that over `4 (wo.h)`.
//!
//! Directions that fall below the surface are lost (`Bsdf::sample` returns `None`; `pdf`
//! integrates to less than 1 by as much), so the estimate `f / pdf` stays unbiased wherever
//! `eval` is non-zero: both lobes together cover every direction the model reflects from.
//!
//! The lobe is chosen in proportion to an estimate of each part's reflectance at normal
//! incidence: `avg(kd)` times pi for the models without the Lambertian 1/pi, and `avg(ks)` times
//! the integral of the specular term's lobe (see [`specular_scale`]). The choice only affects
//! noise, never the expected value.

use super::{Brdf, Bsdf, average};
use crate::sampling::warp::{self, Frame};
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// What the specular part is sampled around.
enum Lobe {
    /// The mirror direction of `wo` (Phong).
    Mirror,
    /// Half vectors around the normal (Blinn-Phong, Torrance-Sparrow).
    Half,
}

fn lobe(model: Brdf) -> Lobe {
    match model {
        Brdf::OriginalPhong | Brdf::ModifiedPhong { .. } => Lobe::Mirror,
        _ => Lobe::Half,
    }
}

/// The exponent of a half-vector lobe `cos^q(alpha_h)` about as wide as the model's specular
/// lobe of exponent `p`: `p` itself for Blinn-Phong and Torrance-Sparrow; `4 p` for the Phong
/// models, whose `alpha_r` (from the mirror direction) is about twice `alpha_h` near the
/// highlight, so that `cos^p(2 a) ~ exp(-2 p a^2) ~ cos^(4 p)(a)`.
pub fn half_vector_exponent(model: Brdf, p: f32) -> f32 {
    match lobe(model) {
        Lobe::Mirror => 4.0 * p,
        Lobe::Half => p,
    }
}

/// The reflectance of a unit `kd` under uniform light.
fn diffuse_scale(model: Brdf) -> f32 {
    match model {
        Brdf::OriginalBlinnPhong
        | Brdf::OriginalPhong
        | Brdf::ModifiedBlinnPhong { normalized: false }
        | Brdf::ModifiedPhong { normalized: false } => PI,
        _ => 1.0,
    }
}

/// About the reflectance of a unit `ks` seen along the normal: the integral of the specular
/// term's `cos^p` lobe (exactly `2 pi / (p + 1)` for the original Phong model, the others
/// approximately), 1 for the normalized models and Torrance-Sparrow (whose `F G <= 1`). (The
/// Mitsuba export scales its stand-in for the lobe by it.)
pub fn specular_scale(model: Brdf, p: f32) -> f32 {
    match model {
        Brdf::OriginalPhong => 2.0 * PI / (p + 1.0),
        Brdf::ModifiedPhong { normalized: false } => 2.0 * PI / (p + 2.0),
        Brdf::OriginalBlinnPhong => 8.0 * PI / (p + 4.0),
        Brdf::ModifiedBlinnPhong { normalized: false } => 8.0 * PI / (p + 8.0),
        Brdf::ModifiedPhong { normalized: true }
        | Brdf::ModifiedBlinnPhong { normalized: true }
        | Brdf::TorranceSparrow { .. } => 1.0,
    }
}

/// The share of samples drawn from the diffuse lobe: 1 for a model without a specular part
/// (`d / (d + 0)`, which needs no division), else in proportion to the two reflectances.
#[inline]
pub(super) fn diffuse_share(b: &Bsdf) -> f32 {
    let d = average(b.kd) * diffuse_scale(b.model);
    if b.ks == Vec3::ZERO {
        return if d > 0.0 { 1.0 } else { 0.0 };
    }
    let s = average(b.ks) * specular_scale(b.model, b.exponent);
    if d + s > 0.0 { d / (d + s) } else { 0.0 }
}

/// The mirror direction of `wo` about `n`.
#[inline]
fn mirror(n: Vec3, wo: Vec3) -> Vec3 {
    2.0 * n.dot(wo) * n - wo
}

/// A direction drawn from the mixture (possibly below the surface), whose diffuse share is
/// `share` ([`diffuse_share`]).
#[inline]
pub(super) fn sample(b: &Bsdf, wo: Vec3, u: Vec2, share: f32) -> Vec3 {
    if u.x < share {
        let u = Vec2::new(u.x / share, u.y);
        return Frame::new(b.n).to_world(warp::cosine_hemisphere(u));
    }
    let u = Vec2::new(((u.x - share) / (1.0 - share)).min(1.0 - f32::EPSILON), u.y);
    let local = warp::power_cosine(u, b.exponent);
    match lobe(b.model) {
        Lobe::Mirror => Frame::new(mirror(b.n, wo)).to_world(local),
        Lobe::Half => {
            let h = Frame::new(b.n).to_world(local);
            2.0 * wo.dot(h) * h - wo
        }
    }
}

/// The density of [`sample`] drawing `wi` (above the surface, of a model that is not black,
/// whose diffuse share is `share`).
#[inline]
pub(super) fn pdf(b: &Bsdf, wo: Vec3, wi: Vec3, share: f32) -> f32 {
    let mut pdf = share * warp::pdf_cosine_hemisphere(b.n.dot(wi));
    if share < 1.0 {
        let specular = match lobe(b.model) {
            Lobe::Mirror => warp::pdf_power_cosine(mirror(b.n, wo).dot(wi), b.exponent),
            Lobe::Half => {
                let h = (wi + wo).normalize_or_zero();
                let wo_h = wo.dot(h);
                if wo_h > 0.0 { warp::pdf_power_cosine(b.n.dot(h), b.exponent) / (4.0 * wo_h) } else { 0.0 }
            }
        };
        pdf += (1.0 - share) * specular;
    }
    pdf
}
