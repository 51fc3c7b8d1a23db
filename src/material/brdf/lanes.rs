//! Directions drawn by Lambertian models ([`Bsdf::lambertian`]), for one path and for the eight
//! lanes of a packet at once: what [`Bsdf::sample`] draws for each lane alone, bit for bit (the cosine lobe
//! around the lane's normal, [`warp::cosine_hemisphere8`] and [`warp::to_world8`], then its
//! density and value by the same operations in the same order).

#[cfg(any(doc, test))]
use super::Bsdf;
use super::BsdfSample;
use crate::geometry::packet::{F8, LANES, V8, lanes};
use crate::sampling::warp::{self, Frame};
use glam::{Vec2, Vec3};
use std::f32::consts::FRAC_1_PI;

/// [`Bsdf::sample`] of a Lambertian model around the unit normal `n` whose `kd` times its
/// scale is `kd` ([`Bsdf::lambertian`]), drawn with `u`: the one-lane case of
/// [`sample_lambertian_lanes`], with none of the general model's tests.
#[inline(always)]
pub fn sample_lambertian(n: Vec3, kd: Vec3, u: Vec2) -> Option<BsdfSample> {
    let wi = Frame::new(n).to_world(warp::cosine_hemisphere(u));
    let cos = n.dot(wi);
    let pdf = warp::pdf_cosine_hemisphere(cos);
    if !(cos > 0.0 && pdf > 0.0 && wi.is_finite()) {
        return None;
    }
    Some(BsdfSample { wi, f: kd * cos, pdf, delta: false })
}

/// [`Bsdf::sample`] for each lane `i` of `mask`, whose model is Lambertian around the unit
/// normal `n[i]` with `kd` times its scale `kd[i]` ([`Bsdf::lambertian`]), drawn with `u[i]`.
#[inline(always)]
pub fn sample_lambertian_lanes(
    mask: u32,
    n: &[Vec3; LANES],
    kd: &[Vec3; LANES],
    u: &[Vec2; LANES],
) -> [Option<BsdfSample>; LANES] {
    let local = warp::cosine_hemisphere8(F8::from_array(u.map(|u| u.x)), F8::from_array(u.map(|u| u.y)));
    let n = V8::from_lanes(n);
    let wi = warp::to_world8(&n, &local);
    let cos = n.dot(&wi);
    // Bsdf::sample's checks: above the surface, a positive density, a finite direction.
    let pdf = F8::splat(1.0) * (cos * F8::splat(FRAC_1_PI));
    let got = mask & (cos.gt(F8::ZERO) & pdf.gt(F8::ZERO) & wi.finite()).bits();
    let (wi, cos, pdf) = (wi.to_lanes(), cos.to_array(), pdf.to_array());
    let mut out = [None; LANES];
    for i in lanes(got) {
        out[i] = Some(BsdfSample { wi: wi[i], f: kd[i] * cos[i], pdf: pdf[i], delta: false });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::brdf::Brdf;
    use crate::sampling::warp::tests::Lcg;

    /// Every lane draws what [`Bsdf::sample`] draws for it alone, bit for bit, and so does
    /// [`sample_lambertian`]: for each
    /// Lambertian model, normals of every sign (and `-0`), numbers at the ends of [0, 1).
    #[test]
    fn lanes_draw_what_each_model_draws_alone() {
        let models = [
            Brdf::OriginalBlinnPhong,
            Brdf::OriginalPhong,
            Brdf::ModifiedPhong { normalized: true },
            Brdf::ModifiedPhong { normalized: false },
            Brdf::ModifiedBlinnPhong { normalized: true },
            Brdf::ModifiedBlinnPhong { normalized: false },
        ];
        let mut rng = Lcg(9);
        let mut seen = 0;
        for k in 0..6000 {
            let bsdf: [Bsdf; LANES] = std::array::from_fn(|i| {
                let (a, b) = (rng.next_2d(), rng.next_2d());
                let n = match (k + i) % 6 {
                    0 => Vec3::new(0.0, -0.0, 1.0),
                    1 => Vec3::new(1.0, 0.0, -0.0),
                    2 => -Vec3::Z,
                    _ => (Vec3::new(a.x, a.y, b.x) * 2.0 - 1.0).normalize_or(Vec3::Y),
                };
                Bsdf {
                    model: models[(k * 3 + i) % models.len()],
                    kd: Vec3::new(0.8, 0.3 * b.y, 0.1),
                    ks: Vec3::ZERO,
                    exponent: 10.0,
                    n,
                }
            });
            let u: [Vec2; LANES] = std::array::from_fn(|i| match (k + i) % 5 {
                0 => Vec2::ZERO,
                1 => Vec2::splat(1.0 - f32::EPSILON),
                2 => Vec2::splat(0.5),
                _ => rng.next_2d(),
            });
            let wo = Vec3::new(0.3, 0.4, 0.866);
            let mask = if k % 4 == 0 { 0b0111_1011 } else { 0xff };
            let kd = bsdf.map(|b| b.lambertian().expect("a Lambertian model"));
            let got = sample_lambertian_lanes(mask, &bsdf.map(|b| b.n), &kd, &u);
            for i in 0..LANES {
                let alone = (mask >> i & 1 == 1).then(|| bsdf[i].sample(wo, u[i])).flatten();
                let one = (mask >> i & 1 == 1).then(|| sample_lambertian(bsdf[i].n, kd[i], u[i])).flatten();
                let bits = |s: Option<BsdfSample>| {
                    s.map(|s| (s.wi.to_array().map(f32::to_bits), s.f.to_array().map(f32::to_bits), s.pdf.to_bits()))
                };
                assert_eq!(bits(got[i]), bits(alone), "case {k}, lane {i}: {:?}, u {}", bsdf[i], u[i]);
                assert_eq!(bits(one), bits(alone), "case {k}, lane {i} alone: {:?}, u {}", bsdf[i], u[i]);
                seen += alone.is_some() as u32;
            }
        }
        assert!(seen > 30_000, "{seen} samples");
        // A specular part, or nothing reflected, is not Lambertian.
        let b = Bsdf {
            model: Brdf::ModifiedPhong { normalized: true },
            kd: Vec3::ONE,
            ks: Vec3::ZERO,
            exponent: 1.0,
            n: Vec3::Z,
        };
        assert_eq!(b.lambertian(), Some(Vec3::splat(FRAC_1_PI)));
        assert_eq!(Bsdf { ks: Vec3::splat(0.1), ..b }.lambertian(), None);
        assert_eq!(Bsdf { kd: Vec3::ZERO, ..b }.lambertian(), None);
        let ts = Brdf::TorranceSparrow { kdfresnel: false, fresnel: crate::material::brdf::Fresnel::One };
        assert_eq!(Bsdf { model: ts, ..b }.lambertian(), None);
    }
}
