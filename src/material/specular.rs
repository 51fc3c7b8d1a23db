//! The perfectly specular part of the course's materials: mirrors, conductors and dielectrics
//! reflect (and dielectrics refract) one direction each, made glossy by `Roughness`.
//!
//! The course's model adds these to the material's [`super::Bsdf`] (which still reflects light
//! from the lights): a mirror sends `km * L(reflected)`, a conductor `Fr * km * L(reflected)`, a
//! dielectric `Fr * L(reflected) + (1 - Fr) * L(refracted)` (total internal reflection keeps only
//! the reflected part). `Roughness` r tilts each direction d by `r * ((a - 0.5) u + (b - 0.5) v)`,
//! with u, v spanning the plane perpendicular to d and (a, b) a 2D sample of the event.
//!
//! A Whitted-style integrator follows every lobe ([`Material::delta_lobes`]); a path tracer picks
//! one ([`Material::sample_delta`]).

use super::brdf::BsdfSample;
use super::{Material, MaterialKind, fresnel};
use glam::{Vec2, Vec3};

/// The 2D sample of a glossy reflection, then of a glossy refraction, for [`Material::delta_lobes`].
pub const GLOSSY_REFLECTION: u32 = 0;
pub const GLOSSY_REFRACTION: u32 = 1;

/// One specular direction leaving the surface, and what it carries back.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeltaLobe {
    /// Unit direction of the ray to follow.
    pub wi: Vec3,
    /// The factor of the radiance arriving along `wi`.
    pub weight: Vec3,
    /// Whether `wi` goes through the surface (to the side away from the viewer).
    pub transmitted: bool,
}

/// Mirror direction of `d` about the unit normal `n`.
#[inline]
pub fn reflect(d: Vec3, n: Vec3) -> Vec3 {
    d - 2.0 * d.dot(n) * n
}

/// Tilts unit direction `d` by `roughness` times a sample of the square around it.
#[inline]
pub fn perturb(d: Vec3, roughness: f32, s: Vec2) -> Vec3 {
    if roughness == 0.0 {
        return d;
    }
    let (u, v) = d.any_orthonormal_pair();
    (d + (u * (s.x - 0.5) + v * (s.y - 0.5)) * roughness).normalize_or(d)
}

impl Material {
    /// Whether the material has a specular part at all.
    #[inline]
    pub fn has_delta(&self) -> bool {
        self.kind != MaterialKind::Plain
    }

    /// The absorption coefficient of the medium behind the surface (dielectrics), if any.
    #[inline]
    pub fn medium(&self) -> Option<Vec3> {
        match self.kind {
            MaterialKind::Dielectric { absorption, .. } => Some(absorption),
            _ => None,
        }
    }

    /// The specular directions light reaches the viewer along `wo` from: `ns` is the shading
    /// normal on the viewer's side, `front` whether that is the surface's front (outside).
    /// `sample(event)` gives the 2D sample of a glossy event ([`GLOSSY_REFLECTION`],
    /// [`GLOSSY_REFRACTION`]); it is called only for the events that happen. The reflected
    /// lobe comes first.
    #[inline(always)]
    pub fn delta_lobes(&self, wo: Vec3, ns: Vec3, front: bool, sample: impl Fn(u32) -> Vec2) -> [Option<DeltaLobe>; 2] {
        let mut lobes = [None, None];
        let mut n = 0;
        self.for_each_delta_lobe(wo, ns, front, sample, |lobe| {
            lobes[n] = Some(lobe);
            n += 1;
        });
        lobes
    }

    /// Calls `f` with each of [`Material::delta_lobes`], in order: for an integrator that
    /// follows every lobe, without the array and its iteration (the lobe's kind is known at
    /// each call, so `f` folds what depends on it).
    #[inline(always)]
    pub fn for_each_delta_lobe(
        &self,
        wo: Vec3,
        ns: Vec3,
        front: bool,
        sample: impl Fn(u32) -> Vec2,
        mut f: impl FnMut(DeltaLobe),
    ) {
        let d = -wo;
        let reflected = |weight: Vec3| {
            let wi = perturb(reflect(d, ns).normalize(), self.roughness, sample(GLOSSY_REFLECTION));
            DeltaLobe { wi, weight, transmitted: false }
        };
        match self.kind {
            MaterialKind::Plain => {}
            MaterialKind::Mirror => f(reflected(self.mirror)),
            MaterialKind::Conductor { eta, k } => {
                let fr = fresnel::conductor(ns.dot(wo), eta, k);
                f(reflected(self.mirror * fr));
            }
            MaterialKind::Dielectric { eta, .. } => {
                let (n1, n2) = if front { (1.0, eta) } else { (eta, 1.0) };
                let cos_i = ns.dot(wo).max(0.0);
                match fresnel::dielectric(cos_i, n1, n2) {
                    Some((fr, cos_t)) => {
                        let ratio = n1 / n2;
                        let t_dir = (d * ratio + ns * (ratio * cos_i - cos_t)).normalize();
                        let wi = perturb(t_dir, self.roughness, sample(GLOSSY_REFRACTION));
                        let refracted = DeltaLobe { wi, weight: Vec3::splat(1.0 - fr), transmitted: true };
                        f(reflected(Vec3::splat(fr)));
                        f(refracted);
                    }
                    None => f(reflected(Vec3::ONE)),
                }
            }
        }
    }

    /// One of [`Material::delta_lobes`], chosen with probability proportional to its weight's
    /// mean by `choice` in [0, 1): its `f` is the lobe's weight and `pdf` the probability of the
    /// choice, so `f / pdf` is an unbiased estimate of their sum.
    pub fn sample_delta(
        &self,
        wo: Vec3,
        ns: Vec3,
        front: bool,
        choice: f32,
        sample: impl Fn(u32) -> Vec2,
    ) -> Option<(BsdfSample, DeltaLobe)> {
        let lobes = self.delta_lobes(wo, ns, front, sample);
        let mean = |l: &Option<DeltaLobe>| l.map_or(0.0, |l| (l.weight.x + l.weight.y + l.weight.z) / 3.0);
        let (w0, w1) = (mean(&lobes[0]), mean(&lobes[1]));
        if w0 + w1 <= 0.0 {
            return None;
        }
        let p0 = w0 / (w0 + w1);
        let (lobe, pdf) = if choice < p0 { (lobes[0]?, p0) } else { (lobes[1]?, 1.0 - p0) };
        Some((BsdfSample { wi: lobe.wi, f: lobe.weight, pdf, delta: true }, lobe))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dielectric(eta: f32) -> Material {
        Material { kind: MaterialKind::Dielectric { eta, absorption: Vec3::ZERO }, ..Default::default() }
    }

    #[test]
    fn a_mirror_reflects_about_the_normal() {
        let m = Material { kind: MaterialKind::Mirror, mirror: Vec3::splat(0.8), ..Default::default() };
        let wo = Vec3::new(0.6, 0.0, 0.8);
        let [a, b] = m.delta_lobes(wo, Vec3::Z, true, |_| Vec2::splat(0.5));
        let a = a.unwrap();
        assert!((a.wi - Vec3::new(-0.6, 0.0, 0.8)).length() < 1e-6);
        assert_eq!((a.weight, a.transmitted, b), (Vec3::splat(0.8), false, None));
    }

    #[test]
    fn a_dielectric_splits_energy_and_obeys_snell() {
        let m = dielectric(1.5);
        let wo = Vec3::new(0.5, 0.0, 0.75f32.sqrt());
        let [r, t] = m.delta_lobes(wo, Vec3::Z, true, |_| Vec2::splat(0.5));
        let (r, t) = (r.unwrap(), t.unwrap());
        assert!((r.weight + t.weight - Vec3::ONE).length() < 1e-6, "reflected + refracted = 1");
        assert!(t.transmitted && t.wi.z < 0.0);
        // Snell: sin_t = sin_i / 1.5, on the far side of the normal.
        let sin_t = (1.0 - t.wi.z * t.wi.z).sqrt();
        assert!((sin_t - 0.5 / 1.5).abs() < 1e-5);
        assert!(t.wi.x < 0.0);
        // From inside at a grazing angle: total internal reflection, everything reflected.
        let grazing = Vec3::new(0.9, 0.0, 0.19f32.sqrt());
        let [r, t] = m.delta_lobes(grazing, Vec3::Z, false, |_| Vec2::splat(0.5));
        assert_eq!((r.unwrap().weight, t), (Vec3::ONE, None));
    }

    #[test]
    fn choosing_a_lobe_is_unbiased() {
        // The mean of f / pdf over choices equals the sum of the lobes' weights.
        let m = dielectric(1.33);
        let wo = Vec3::new(0.3, 0.1, 0.9).normalize();
        let [r, t] = m.delta_lobes(wo, Vec3::Z, true, |_| Vec2::splat(0.5));
        let total = r.unwrap().weight + t.unwrap().weight;
        let n = 10_000;
        let mut sum = Vec3::ZERO;
        for i in 0..n {
            let (s, _) = m.sample_delta(wo, Vec3::Z, true, (i as f32 + 0.5) / n as f32, |_| Vec2::splat(0.5)).unwrap();
            assert!(s.delta);
            sum += s.f / s.pdf;
        }
        assert!((sum / n as f32 - total).length() < 1e-4);
        assert!(Material::default().sample_delta(wo, Vec3::Z, true, 0.5, |_| Vec2::ZERO).is_none());
    }

    #[test]
    fn roughness_tilts_within_its_square() {
        let d = Vec3::Z;
        assert_eq!(perturb(d, 0.0, Vec2::new(0.9, 0.1)), d);
        let tilted = perturb(d, 0.2, Vec2::new(1.0, 0.5));
        assert!((tilted.length() - 1.0).abs() < 1e-6);
        assert!((tilted.z - 1.0 / (1.0f32 + 0.01).sqrt()).abs() < 1e-5);
    }
}
