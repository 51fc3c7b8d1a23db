//! Warps from the unit square to directions, and the frame they are expressed in.
//!
//! Every warp takes a point of `[0, 1)^2` (from a [`super::Sampler`]) and returns a direction in a
//! local frame whose z axis is the surface normal; `pdf_*` gives its density per unit solid angle.
//! [`Frame`] carries directions between that local frame and the world.

use crate::geometry::packet::{F8, V8};
use glam::{Vec2, Vec3};
use std::f32::consts::{FRAC_1_PI, PI, TAU};

/// An orthonormal frame around a unit normal `n` (its z axis).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    pub s: Vec3,
    pub t: Vec3,
    pub n: Vec3,
}

impl Frame {
    /// A frame around the unit vector `n` (tangents chosen without branches on its direction).
    #[inline]
    pub fn new(n: Vec3) -> Frame {
        let (s, t) = n.any_orthonormal_pair();
        Frame { s, t, n }
    }

    /// World direction of the local direction `v`.
    #[inline]
    pub fn to_world(&self, v: Vec3) -> Vec3 {
        self.s * v.x + self.t * v.y + self.n * v.z
    }

    /// Local direction of the world direction `v`.
    #[inline]
    pub fn to_local(&self, v: Vec3) -> Vec3 {
        Vec3::new(v.dot(self.s), v.dot(self.t), v.dot(self.n))
    }
}

/// A cosine-weighted direction of the upper hemisphere (Malley's method on the concentric disk).
#[inline]
pub fn cosine_hemisphere(u: Vec2) -> Vec3 {
    let d = super::disk::concentric_disk(u);
    let z = (1.0 - d.length_squared()).max(0.0).sqrt();
    Vec3::new(d.x, d.y, z)
}

/// [`cosine_hemisphere`] of the eight points `(ux, uy)`, each lane bit for bit its own.
#[inline(always)]
pub fn cosine_hemisphere8(ux: F8, uy: F8) -> V8 {
    let (x, y) = super::disk::concentric_disk8(ux, uy);
    let z = (F8::splat(1.0) - (x * x + y * y)).max(F8::ZERO).sqrt();
    V8([x, y, z])
}

/// `Frame::new(n).to_world(v)` for each lane's unit normal `n` and local direction `v`, by the
/// same operations in the same order (glam's `any_orthonormal_pair`, then [`Frame::to_world`]).
#[inline(always)]
pub fn to_world8(n: &V8, v: &V8) -> V8 {
    let ([nx, ny, nz], [vx, vy, vz]) = (n.0, v.0);
    let sign = nz.signum();
    let a = F8::splat(-1.0) / (sign + nz);
    let b = nx * ny * a;
    let s = [F8::splat(1.0) + sign * nx * nx * a, sign * b, -sign * nx];
    let t = [b, sign + ny * ny * a, -ny];
    V8(std::array::from_fn(|k| s[k] * vx + t[k] * vy + n.0[k] * vz))
}

/// Density of [`cosine_hemisphere`] at a local direction with `cos_theta = z`.
#[inline]
pub fn pdf_cosine_hemisphere(cos_theta: f32) -> f32 {
    if cos_theta > 0.0 { cos_theta * FRAC_1_PI } else { 0.0 }
}

/// A uniformly distributed direction of the upper hemisphere.
#[inline]
pub fn uniform_hemisphere(u: Vec2) -> Vec3 {
    let z = u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = TAU * u.y;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// Density of [`uniform_hemisphere`] on the upper hemisphere.
#[inline]
pub fn pdf_uniform_hemisphere(cos_theta: f32) -> f32 {
    if cos_theta > 0.0 { 0.5 * FRAC_1_PI } else { 0.0 }
}

/// A uniformly distributed direction of the whole sphere.
#[inline]
pub fn uniform_sphere(u: Vec2) -> Vec3 {
    let z = 1.0 - 2.0 * u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = TAU * u.y;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// Density of [`uniform_sphere`].
pub const PDF_UNIFORM_SPHERE: f32 = 0.25 * FRAC_1_PI;

/// A uniformly distributed direction of the cone around the z axis whose half angle has cosine
/// `cos_max` (in `[-1, 1)`).
#[inline]
pub fn uniform_cone(u: Vec2, cos_max: f32) -> Vec3 {
    let z = 1.0 - u.x * (1.0 - cos_max);
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = TAU * u.y;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// Density of [`uniform_cone`] inside its cone.
#[inline]
pub fn pdf_uniform_cone(cos_max: f32) -> f32 {
    1.0 / (TAU * (1.0 - cos_max))
}

/// A direction around the z axis with density proportional to `cos(theta)^exponent`
/// (the Phong and Blinn lobes): `(exponent + 1) / (2 pi) * cos^exponent`.
#[inline]
pub fn power_cosine(u: Vec2, exponent: f32) -> Vec3 {
    let z = u.x.powf(1.0 / (exponent + 1.0));
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = TAU * u.y;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// Density of [`power_cosine`] at a direction with `cos_theta`.
#[inline]
pub fn pdf_power_cosine(cos_theta: f32, exponent: f32) -> f32 {
    if cos_theta > 0.0 { (exponent + 1.0) / (2.0 * PI) * cos_power(cos_theta, exponent) } else { 0.0 }
}

/// `c^p`. The course's exponents are whole numbers, for which repeated squaring is several
/// times cheaper than `powf` (and as accurate to a few ulps); other exponents take `powf`.
#[inline]
pub fn cos_power(c: f32, p: f32) -> f32 {
    if p == p.trunc() && (0.0..=65536.0).contains(&p) { powi(c, p as u32) } else { c.powf(p) }
}

/// `x^n` by repeated squaring, inlined: the multiplications of `f32::powi`, in the same order
/// (bit for bit its result), which compiles to a call into the compiler's runtime
/// (`__powisf2`) for an exponent not known at compile time.
#[inline(always)]
fn powi(mut x: f32, mut n: u32) -> f32 {
    let mut r = 1.0;
    loop {
        if n & 1 == 1 {
            r *= x;
        }
        n >>= 1;
        if n == 0 {
            return r;
        }
        x *= x;
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A small deterministic generator for the tests' sample points.
    pub(crate) struct Lcg(pub u64);

    impl Lcg {
        pub(crate) fn next(&mut self) -> f32 {
            self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((self.0 >> 40) as f32) / (1u64 << 24) as f32
        }
        pub(crate) fn next_2d(&mut self) -> Vec2 {
            Vec2::new(self.next(), self.next())
        }
    }

    /// The integral of `pdf` over the sphere, estimated with `n` stratified uniform directions.
    pub(crate) fn integrate_over_sphere(n: u32, pdf: impl Fn(Vec3) -> f64) -> f64 {
        let mut sum = 0.0;
        for i in 0..n {
            for j in 0..n {
                let u = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                sum += pdf(uniform_sphere(u));
            }
        }
        sum / (n * n) as f64 / PDF_UNIFORM_SPHERE as f64
    }

    /// Pearson's chi-square statistic of `samples` directions against `pdf`, over a
    /// `(theta, phi)` grid of the sphere, with bins expected to hold fewer than 5 samples pooled.
    /// Returns the statistic and the degrees of freedom.
    pub(crate) fn chi_square(samples: &[Vec3], pdf: impl Fn(Vec3) -> f64) -> (f64, usize) {
        const NT: usize = 16;
        const NP: usize = 32;
        let bin = |d: Vec3| {
            let theta = d.z.clamp(-1.0, 1.0).acos();
            let phi = d.y.atan2(d.x).rem_euclid(TAU);
            let (i, j) = ((theta / PI * NT as f32) as usize, (phi / TAU * NP as f32) as usize);
            i.min(NT - 1) * NP + j.min(NP - 1)
        };
        let mut observed = vec![0.0f64; NT * NP];
        for d in samples {
            observed[bin(*d)] += 1.0;
        }
        // Expected counts: the pdf integrated over each bin by a fine midpoint rule.
        let mut expected = vec![0.0f64; NT * NP];
        let sub = 8;
        for i in 0..NT {
            for j in 0..NP {
                let mut e = 0.0;
                for a in 0..sub {
                    for b in 0..sub {
                        let (t0, t1) = (
                            i as f64 * std::f64::consts::PI / NT as f64,
                            (i + 1) as f64 * std::f64::consts::PI / NT as f64,
                        );
                        let theta = t0 + (t1 - t0) * (a as f64 + 0.5) / sub as f64;
                        let phi = (j as f64 + (b as f64 + 0.5) / sub as f64) * std::f64::consts::TAU / NP as f64;
                        let d = Vec3::new(
                            (theta.sin() * phi.cos()) as f32,
                            (theta.sin() * phi.sin()) as f32,
                            theta.cos() as f32,
                        );
                        let area =
                            theta.sin() * (t1 - t0) / sub as f64 * std::f64::consts::TAU / NP as f64 / sub as f64;
                        e += pdf(d) * area;
                    }
                }
                expected[i * NP + j] = e * samples.len() as f64;
            }
        }
        let (mut stat, mut dof) = (0.0, 0usize);
        let (mut pooled_o, mut pooled_e) = (0.0, 0.0);
        for (o, e) in observed.iter().zip(&expected) {
            if *e < 5.0 {
                pooled_o += o;
                pooled_e += e;
            } else {
                stat += (o - e) * (o - e) / e;
                dof += 1;
            }
        }
        if pooled_e >= 5.0 {
            stat += (pooled_o - pooled_e) * (pooled_o - pooled_e) / pooled_e;
            dof += 1;
        } else {
            // Samples where the pdf says almost none should be: each is a failure.
            stat += pooled_o * 100.0;
        }
        (stat, dof.saturating_sub(1))
    }

    /// Whether a chi-square statistic is acceptable for `dof` degrees of freedom at about the
    /// 1e-4 level (Wilson-Hilferty normal approximation, z = 3.72).
    pub(crate) fn chi_square_passes(stat: f64, dof: usize) -> bool {
        let k = dof as f64;
        let z = 3.72;
        let bound = k * (1.0 - 2.0 / (9.0 * k) + z * (2.0 / (9.0 * k)).sqrt()).powi(3);
        stat <= bound
    }

    fn check_warp(name: &str, warp: impl Fn(Vec2) -> Vec3, pdf: impl Fn(Vec3) -> f64) {
        let mut rng = Lcg(7);
        let samples: Vec<Vec3> = (0..200_000).map(|_| warp(rng.next_2d())).collect();
        for d in &samples {
            assert!((d.length() - 1.0).abs() < 1e-4, "{name}: not unit: {d}");
        }
        let (stat, dof) = chi_square(&samples, &pdf);
        assert!(chi_square_passes(stat, dof), "{name}: chi-square {stat:.1} for {dof} degrees of freedom");
        let total = integrate_over_sphere(1000, pdf);
        assert!((total - 1.0).abs() < 2e-3, "{name}: pdf integrates to {total}");
    }

    #[test]
    fn phong_powers_are_powi_bit_for_bit() {
        // The inlined squaring must give exactly what f32::powi gives (images stay byte-identical).
        let mut rng = Lcg(11);
        for n in (0..=300).chain([1000, 4095, 65535, 65536]) {
            for _ in 0..200 {
                let x = rng.next_2d().x;
                assert_eq!(powi(x, n).to_bits(), x.powi(n as i32).to_bits(), "{x}^{n}");
            }
            assert_eq!(powi(1.0, n), 1.0);
            assert_eq!(powi(0.0, n).to_bits(), 0f32.powi(n as i32).to_bits());
        }
    }

    #[test]
    fn warps_match_their_densities() {
        check_warp("cosine", cosine_hemisphere, |d| pdf_cosine_hemisphere(d.z) as f64);
        check_warp("uniform hemisphere", uniform_hemisphere, |d| pdf_uniform_hemisphere(d.z) as f64);
        check_warp("uniform sphere", uniform_sphere, |_| PDF_UNIFORM_SPHERE as f64);
        for e in [1.0, 10.0, 50.0] {
            check_warp(&format!("power cosine {e}"), |u| power_cosine(u, e), |d| pdf_power_cosine(d.z, e) as f64);
        }
        // Half angles of 22.5, 67.5 and 112.5 degrees: on edges of the test's theta bins, whose
        // midpoint rule cannot integrate a step inside a bin closely enough for the test.
        for cos_max in [22.5f32, 67.5, 112.5].map(|deg| deg.to_radians().cos()) {
            let inside = move |d: Vec3| if d.z >= cos_max { pdf_uniform_cone(cos_max) as f64 } else { 0.0 };
            check_warp(&format!("cone {cos_max}"), |u| uniform_cone(u, cos_max), inside);
        }
    }

    #[test]
    fn a_wrong_density_fails_the_chi_square_test() {
        // Cosine-distributed samples tested against the uniform density must fail.
        let mut rng = Lcg(3);
        let samples: Vec<Vec3> = (0..200_000).map(|_| cosine_hemisphere(rng.next_2d())).collect();
        let (stat, dof) = chi_square(&samples, |d| pdf_uniform_hemisphere(d.z) as f64);
        assert!(!chi_square_passes(stat, dof));
    }

    #[test]
    fn frames_are_orthonormal_and_invert() {
        let mut rng = Lcg(11);
        for _ in 0..100 {
            let n = uniform_sphere(rng.next_2d());
            let f = Frame::new(n);
            assert!(f.s.dot(f.t).abs() < 1e-5 && f.s.dot(n).abs() < 1e-5 && f.t.dot(n).abs() < 1e-5);
            let v = uniform_sphere(rng.next_2d());
            assert!((f.to_world(f.to_local(v)) - v).length() < 1e-5);
            assert!((f.to_world(Vec3::Z) - n).length() < 1e-6);
        }
    }
}
