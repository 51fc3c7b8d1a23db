//! `acos` of four values at once, for the square lights' solid-angle sampling
//! ([`crate::light::area`]), which needs four of them per sample: one SIMD polynomial instead of
//! four calls to the C library's scalar `acosf`.
//!
//! Cephes' single-precision arcsine polynomial (Moshier's `asinf`: relative error about 2.5e-7
//! on [-1, 1]): `asin(x) = x + x z P(z)` with `z = x^2` for `|x| <= 0.5`; beyond it the
//! half-angle form `acos(|x|) = 2 asin(sqrt((1 - |x|) / 2))`, which keeps small results (x near
//! 1) to full relative precision.

use crate::geometry::packet::F8;
use glam::{BVec4A, Vec4};
use std::f32::consts::{FRAC_PI_2, PI};

/// `acos` of each lane of `x` (clamped to [-1, 1] first).
#[inline]
pub fn acos4(x: Vec4) -> Vec4 {
    let x = x.clamp(Vec4::splat(-1.0), Vec4::ONE);
    let a = x.abs();
    let big = a.cmpgt(Vec4::splat(0.5));
    let half = (Vec4::ONE - a) * 0.5;
    let z = Vec4::select(big, half, x * x);
    let s = Vec4::select(big, half.sqrt(), a);
    let p = (((Vec4::splat(4.216_32e-2) * z + 2.418_131e-2) * z + 4.547_002_6e-2) * z + 7.495_300_3e-2) * z
        + 1.666_675_2e-1;
    // asin(s), s = |x| or sqrt((1 - |x|) / 2).
    let r = s + s * z * p;
    let positive: BVec4A = x.cmpge(Vec4::ZERO);
    let near_zero = Vec4::splat(FRAC_PI_2) - Vec4::select(positive, r, -r);
    let near_one = Vec4::select(positive, r * 2.0, Vec4::splat(PI) - r * 2.0);
    Vec4::select(big, near_one, near_zero)
}

/// [`acos4`] of each of eight lanes (each half as [`acos4`] computes it: the same bits).
#[inline(always)]
pub fn acos8(x: F8) -> F8 {
    F8(acos4(x.0), acos4(x.1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn acos4_agrees_with_the_library_acos() {
        // Over [-1, 1] in fine steps: within 2 ulp-ish of acos, relative, and exact at the ends.
        let n = 200_001;
        let mut worst = 0.0f64;
        for i in (0..n).step_by(4) {
            let xs: [f32; 4] = std::array::from_fn(|k| -1.0 + 2.0 * ((i + k).min(n - 1) as f32) / (n - 1) as f32);
            let got = acos4(Vec4::from_array(xs)).to_array();
            for (x, g) in xs.iter().zip(got) {
                let want = (*x as f64).acos();
                if want > 0.0 {
                    worst = worst.max((g as f64 - want).abs() / want);
                }
            }
        }
        assert!(worst < 1e-6, "worst relative error {worst}");
        assert_eq!(acos4(Vec4::new(1.0, -1.0, 0.0, 2.0)).to_array(), [0.0, PI, FRAC_PI_2, 0.0]);
    }
}
