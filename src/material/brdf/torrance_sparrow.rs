//! The Torrance-Sparrow microfacet model as the course defines it (`../shared/FORMAT-HW4-6.md`
//! 3.2): `f = kd / pi + ks D F G / (4 cos(theta_i) cos(theta_o))`, with
//! - `D = (p + 2) / (2 pi) cos^p(alpha_h)` (a Blinn distribution of microfacet normals `h`),
//! - `G = min(1, 2 (n.h)(n.wo) / (wo.h), 2 (n.h)(n.wi) / (wo.h))` (V-cavities),
//! - `F` the Fresnel reflectance ([`super::Fresnel`]: the conductor formula with the material's
//!   `RefractionIndex` and `AbsorptionIndex`, which the reference measurably uses) at
//!   `cos(theta_i) = n . wi`. FORMAT-HW4-6 3.2 says at `wo . h`, but the reference disagrees
//!   where the two differ: on brdf_torrancesparrow.png's rim lit at grazing incidence by the
//!   second light (3429 pixels of its specular tail, 40-250 levels), `F(wo . h)` leaves an RMS
//!   error of 3.2 levels (all too dark, mean -1.9), `F(n . wi)` 0.41 (mean 0.01); whole image
//!   60.2 dB against 82.4 dB;
//! - with `kdfresnel` the diffuse term is `(1 - F) kd / pi`.
//!
//! The specular term is zero when the viewer is below the surface (`n . wo <= 0`), where its
//! denominator would vanish or change sign.
//!
//! Scene format: `BRDFs.TorranceSparrow` (`_kdfresnel`, default false; `Exponent`), and the
//! material's `RefractionIndex` and `AbsorptionIndex`, read by `scene::load::brdfs`.

use super::{Bsdf, Fresnel, phong_lobe};
use glam::Vec3;
use std::f32::consts::{FRAC_1_PI, PI};

/// `f cos(theta_i)`.
pub(super) fn eval(b: &Bsdf, wo: Vec3, wi: Vec3, kdfresnel: bool, fresnel: Fresnel) -> Vec3 {
    let cos_i = b.n.dot(wi);
    if cos_i <= 0.0 {
        return Vec3::ZERO;
    }
    let cos_o = b.n.dot(wo);
    let h = (wi + wo).normalize_or_zero();
    let (nh, oh) = (b.n.dot(h).max(0.0), wo.dot(h));
    let f = fresnel.reflectance(cos_i);
    // F = 1 for want of an index would leave no diffuse part at all: kdfresnel needs an index.
    let diffuse = if kdfresnel && fresnel != Fresnel::One { (1.0 - f) * FRAC_1_PI } else { FRAC_1_PI };
    let mut out = b.kd * (diffuse * cos_i);
    if b.ks != Vec3::ZERO && cos_o > 0.0 && oh > 0.0 {
        let d = (b.exponent + 2.0) / (2.0 * PI) * phong_lobe(nh, b.exponent);
        let g = (2.0 * nh * cos_o.min(cos_i) / oh).min(1.0);
        // f cos(theta_i): the cos(theta_i) of the denominator cancels.
        out += b.ks * (d * f * g / (4.0 * cos_o));
    }
    out
}
