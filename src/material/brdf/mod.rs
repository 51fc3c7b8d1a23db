//! Reflection models for light that is not perfectly specular: what a surface sends towards the
//! viewer from light arriving from one direction, and how to sample that direction.
//!
//! A [`Bsdf`] is a material's reflection model at one point, with its inputs resolved (today
//! constants of the material, or textures) and the normal it is expressed around. Its three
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
//! Models ([`Brdf`], the course's five of HW6, `../shared/FORMAT-HW4-6.md` section 3.2): with
//! `theta_i` the angle of `wi` to `n`, `alpha_r` the angle between `wo` and the mirror image of
//! `wi` about `n`, `alpha_h` the angle between `n` and the half vector `h = norm(wi + wo)`, and
//! every model zero for `n . wi <= 0`:
//! - `OriginalBlinnPhong` ([`blinn_phong`]), the HW1-HW3 model and the default:
//!   `f = kd + ks cos^p(alpha_h) / cos(theta_i)`;
//! - `ModifiedBlinnPhong`: `f = kd + ks cos^p(alpha_h)`, normalized
//!   `kd / pi + ks (p + 8) / (8 pi) cos^p(alpha_h)`;
//! - `OriginalPhong` ([`phong`]): `f = kd + ks cos^p(alpha_r) / cos(theta_i)`;
//! - `ModifiedPhong`: `f = kd + ks cos^p(alpha_r)`, normalized
//!   `kd / pi + ks (p + 2) / (2 pi) cos^p(alpha_r)`;
//! - `TorranceSparrow` ([`torrance_sparrow`]): `f = kd / pi + ks D F G / (4 cos(theta_i)
//!   cos(theta_o))` (with `kdfresnel`, the diffuse term is `(1 - F) kd / pi`).
//!
//! Sampling ([`lobes`]) draws from a mixture of a cosine lobe (for `kd`) and a `cos^p` lobe (for
//! `ks`): around the mirror direction of `wo` for the Phong models, of half vectors around `n` for
//! the others, chosen in proportion to an estimate of each part's reflectance. A Phong or
//! Blinn-Phong model without a specular part is Lambertian ([`Bsdf::lambertian`]): its value
//! and density need no call, and [`lanes`] draws its directions for one path or for a packet's
//! eight lanes at once.

pub mod blinn_phong;
pub mod lanes;
pub mod lobes;
pub mod phong;
#[cfg(test)]
mod tests;
pub mod torrance_sparrow;

use glam::{Vec2, Vec3};

/// The closed set of reflection models (the course's five, `BRDFs` in a scene file).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Brdf {
    /// `kd cos + ks (n.h)^p`, as the course's HW1-HW3 define it (not energy conserving: the course
    /// leaves out the 1/pi of a Lambertian surface). A material without `BRDF` uses it.
    #[default]
    OriginalBlinnPhong,
    /// `(kd + ks (n.h)^p) cos`, or with `normalized` `(kd/pi + ks (p+8)/(8 pi) (n.h)^p) cos`.
    ModifiedBlinnPhong { normalized: bool },
    /// `kd cos + ks cos^p(alpha_r)`.
    OriginalPhong,
    /// `(kd + ks cos^p(alpha_r)) cos`, or with `normalized` `(kd/pi + ks (p+2)/(2 pi) cos^p(alpha_r)) cos`.
    ModifiedPhong { normalized: bool },
    /// A microfacet model with a Blinn distribution, the V-cavity shadowing term and `fresnel`;
    /// with `kdfresnel` the diffuse part is scaled by `1 - F`.
    TorranceSparrow { kdfresnel: bool, fresnel: Fresnel },
}

/// The Fresnel reflectance a Torrance-Sparrow surface uses, at `cos = n . wi` (what the course's
/// reference measurably does; see [`torrance_sparrow`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fresnel {
    /// The HW1 conductor formula with the material's `RefractionIndex` and `AbsorptionIndex`:
    /// what the course's reference measurably uses (FORMAT-HW4-6 3.2, not the BRDF document's
    /// Schlick approximation).
    Conductor { n: f32, k: f32 },
    /// A material with a `RefractionIndex` and no `AbsorptionIndex` (FORMAT-HW4-6 Q12: untested
    /// by the course): the dielectric Fresnel reflectance from air into `n`.
    Dielectric { n: f32 },
    /// No index given: every microfacet reflects all (F = 1), and `kdfresnel` changes nothing.
    One,
}

impl Fresnel {
    /// The reflectance at an angle of incidence with cosine `cos` (in [0, 1]).
    #[inline]
    pub fn reflectance(self, cos: f32) -> f32 {
        match self {
            Fresnel::Conductor { n, k } => super::fresnel::conductor(cos, n, k),
            // Total internal reflection (an index below 1) reflects everything.
            Fresnel::Dielectric { n } => super::fresnel::dielectric(cos, 1.0, n).map_or(1.0, |(f, _)| f),
            Fresnel::One => 1.0,
        }
    }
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
        // The HW1-HW5 default stays inline on the Whitted hot path; the others are a call away.
        if let Brdf::OriginalBlinnPhong = self.model {
            return blinn_phong::original(self, wo, wi);
        }
        // A Phong or Blinn-Phong surface without a specular part (most of the course's HW6
        // walls) is Lambertian: its model's own arithmetic, with no call.
        if self.ks == Vec3::ZERO
            && let Some(scale) = lambertian_scale(self.model)
        {
            let cos = self.n.dot(wi);
            return if cos <= 0.0 { Vec3::ZERO } else { self.kd * scale * cos };
        }
        self.eval_other(wo, wi)
    }

    /// [`Bsdf::eval`] of the models other than the default (out of the Whitted loop's way:
    /// `cold` keeps its register saves off the default path).
    #[cold]
    #[inline(never)]
    fn eval_other(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        match self.model {
            Brdf::OriginalBlinnPhong => blinn_phong::original(self, wo, wi),
            Brdf::ModifiedBlinnPhong { normalized } => blinn_phong::modified(self, wo, wi, normalized),
            Brdf::OriginalPhong => phong::original(self, wo, wi),
            Brdf::ModifiedPhong { normalized } => phong::modified(self, wo, wi, normalized),
            Brdf::TorranceSparrow { kdfresnel, fresnel } => torrance_sparrow::eval(self, wo, wi, kdfresnel, fresnel),
        }
    }

    /// `kd` times the model's [`lambertian_scale`] where the model is a Lambertian surface that
    /// [`Bsdf::sample`] draws from the cosine lobe alone (a Phong or Blinn-Phong model without a
    /// specular part, reflecting something): its value is then that times `n . wi`, its density
    /// `n . wi / pi` ([`lanes::sample_lambertian_lanes`] draws for eight such at once).
    #[inline(always)]
    pub fn lambertian(&self) -> Option<Vec3> {
        if self.ks != Vec3::ZERO || lobes::diffuse_share(self) != 1.0 {
            return None;
        }
        lambertian_scale(self.model).map(|scale| self.kd * scale)
    }

    /// A direction towards which light is reflected into `wo`, and its weight and density; `None`
    /// when the model reflects nothing or the drawn direction is below the surface.
    pub fn sample(&self, wo: Vec3, u: Vec2) -> Option<BsdfSample> {
        if self.is_black() {
            return None;
        }
        // The share of the diffuse lobe, worked out once for the direction and its density.
        let share = lobes::diffuse_share(self);
        let wi = lobes::sample(self, wo, u, share);
        if self.n.dot(wi) <= 0.0 {
            return None;
        }
        let pdf = self.pdf_with(wo, wi, share);
        if pdf <= 0.0 || !wi.is_finite() {
            return None;
        }
        Some(BsdfSample { wi, f: self.eval(wo, wi), pdf, delta: false })
    }

    /// The density of [`Bsdf::sample`] drawing `wi` when seen from `wo`.
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if self.n.dot(wi) <= 0.0 || self.is_black() {
            return 0.0;
        }
        self.pdf_with(wo, wi, lobes::diffuse_share(self))
    }

    /// [`lobes::pdf`] with the diffuse share `share`; a model without a specular part draws
    /// from the cosine lobe alone, whose density (what lobes::pdf works out then) needs no call.
    #[inline(always)]
    fn pdf_with(&self, wo: Vec3, wi: Vec3, share: f32) -> f32 {
        if share == 1.0 && self.ks == Vec3::ZERO {
            return share * crate::sampling::warp::pdf_cosine_hemisphere(self.n.dot(wi));
        }
        lobes::pdf(self, wo, wi, share)
    }
}

/// What a model without a specular part multiplies `kd cos(theta_i)` by: `1 / pi` for the
/// normalized models, 1 for the others (each model's `eval` computes `(kd * scale) * cos`, or
/// `kd * cos`, which is the same to the bit); `None` for Torrance-Sparrow, whose diffuse part
/// may depend on the Fresnel term.
#[inline(always)]
fn lambertian_scale(model: Brdf) -> Option<f32> {
    match model {
        Brdf::OriginalBlinnPhong
        | Brdf::OriginalPhong
        | Brdf::ModifiedBlinnPhong { normalized: false }
        | Brdf::ModifiedPhong { normalized: false } => Some(1.0),
        Brdf::ModifiedBlinnPhong { normalized: true } | Brdf::ModifiedPhong { normalized: true } => {
            Some(std::f32::consts::FRAC_1_PI)
        }
        Brdf::TorranceSparrow { .. } => None,
    }
}

pub(crate) fn average(v: Vec3) -> f32 {
    (v.x + v.y + v.z) / 3.0
}

/// `nh^p` ([`crate::sampling::warp::cos_power`], which the sampling densities of the
/// `cos^p` lobes share).
pub(crate) use crate::sampling::warp::cos_power as phong_lobe;
