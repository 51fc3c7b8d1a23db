//! The concentric map of the unit square onto the unit disk (Shirley and Chiu), which lens
//! samples and cosine-weighted directions ([`super::warp::cosine_hemisphere`]) start from, for one
//! point and for the eight lanes of a packet at once, bit for bit the same.
//!
//! A point `o = 2u - 1` of the square goes to radius `r` and angle `theta`: along x (`|o.x| >
//! |o.y|`) `r = o.x`, `theta = (pi/4) (o.y / o.x)`; along y `r = o.y`, `theta = pi/2 - (pi/4)
//! (o.x / o.y)`, whose cosine and sine are the sine and cosine of `(pi/4) (o.x / o.y)`. So every
//! angle whose sine and cosine are needed lies in [-pi/4, pi/4], where two short polynomials
//! ([`sin_cos_quarter`]) give them to about 1e-7, with no range reduction and no call into the
//! C library (whose `sincosf` cannot run eight lanes at once, nor match them bit for bit).

use crate::geometry::packet::{F8, M8};
use glam::Vec2;
use std::f32::consts::FRAC_PI_4;

/// Taylor-like coefficients of `sin x = x + x z (S1 + z (S2 + z S3))` and `cos x = 1 - z / 2 +
/// z^2 (C1 + z (C2 + z C3))`, `z = x^2`, fitted on [-pi/4, pi/4] (those of Cephes' `sinf` and
/// `cosf`).
const S1: f32 = -1.666_665_5e-1;
const S2: f32 = 8.332_161e-3;
const S3: f32 = -1.951_529_6e-4;
const C1: f32 = 4.166_664_6e-2;
const C2: f32 = -1.388_731_6e-3;
const C3: f32 = 2.443_315_7e-5;

/// `(sin x, cos x)` for `|x| <= pi/4`.
#[inline(always)]
pub fn sin_cos_quarter(x: f32) -> (f32, f32) {
    let z = x * x;
    let s = x + x * z * (S1 + z * (S2 + z * S3));
    let c = 1.0 - 0.5 * z + z * z * (C1 + z * (C2 + z * C3));
    (s, c)
}

/// [`sin_cos_quarter`] of each lane, by the same operations in the same order.
#[inline(always)]
pub fn sin_cos_quarter8(x: F8) -> (F8, F8) {
    let k = F8::splat;
    let z = x * x;
    let s = x + x * z * (k(S1) + z * (k(S2) + z * k(S3)));
    let c = k(1.0) - k(0.5) * z + z * z * (k(C1) + z * (k(C2) + z * k(C3)));
    (s, c)
}

/// The point of the unit disk that `p` of the unit square maps to.
#[inline]
pub fn concentric_disk(p: Vec2) -> Vec2 {
    let o = p * 2.0 - Vec2::ONE;
    if o == Vec2::ZERO {
        return Vec2::ZERO;
    }
    if o.x.abs() > o.y.abs() {
        let (s, c) = sin_cos_quarter(FRAC_PI_4 * (o.y / o.x));
        Vec2::new(c, s) * o.x
    } else {
        let (s, c) = sin_cos_quarter(FRAC_PI_4 * (o.x / o.y));
        Vec2::new(s, c) * o.y
    }
}

/// [`concentric_disk`] of the eight points `(ux, uy)`: its x and y, each lane bit for bit its own.
#[inline(always)]
pub fn concentric_disk8(ux: F8, uy: F8) -> (F8, F8) {
    let (one, two) = (F8::splat(1.0), F8::splat(2.0));
    let (ox, oy) = (ux * two - one, uy * two - one);
    let along_x = ox.abs().gt(oy.abs());
    let (num, r) = (F8::select(along_x, oy, ox), F8::select(along_x, ox, oy));
    let (s, c) = sin_cos_quarter8(F8::splat(FRAC_PI_4) * (num / r));
    let (x, y) = (F8::select(along_x, c, s) * r, F8::select(along_x, s, c) * r);
    let centre: M8 = !ox.ne(F8::ZERO) & !oy.ne(F8::ZERO);
    (F8::select(centre, F8::ZERO, x), F8::select(centre, F8::ZERO, y))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::warp::tests::Lcg;

    #[test]
    fn sine_and_cosine_of_a_quarter_angle_are_within_2e7() {
        let n = 100_000;
        let mut worst = 0.0f64;
        for i in 0..=n {
            let x = -FRAC_PI_4 + std::f32::consts::FRAC_PI_2 * (i as f32 / n as f32);
            let (s, c) = sin_cos_quarter(x);
            worst = worst.max((s as f64 - (x as f64).sin()).abs()).max((c as f64 - (x as f64).cos()).abs());
        }
        assert!(worst < 2e-7, "worst absolute error {worst}");
        assert_eq!(sin_cos_quarter(0.0), (0.0, 1.0));
    }

    #[test]
    fn the_disk_map_is_the_polar_map_and_its_lanes_are_its_points() {
        let mut rng = Lcg(3);
        for k in 0..20_000 {
            let p: [Vec2; 8] = std::array::from_fn(|i| match (k + i) % 7 {
                // The centre, the square's edges and its diagonals.
                0 => Vec2::splat(0.5),
                1 => Vec2::new(0.0, rng.next_2d().x),
                2 => Vec2::splat(rng.next_2d().x),
                3 => Vec2::new(1.0 - f32::EPSILON, 0.5),
                _ => rng.next_2d(),
            });
            let (x, y) = concentric_disk8(F8::from_array(p.map(|p| p.x)), F8::from_array(p.map(|p| p.y)));
            let (x, y) = (x.to_array(), y.to_array());
            for i in 0..8 {
                let d = concentric_disk(p[i]);
                assert_eq!((d.x.to_bits(), d.y.to_bits()), (x[i].to_bits(), y[i].to_bits()), "{}", p[i]);
                // Against the polar form with the library's sine and cosine.
                let o = p[i].as_dvec2() * 2.0 - 1.0;
                let (r, theta) = if o.x.abs() > o.y.abs() {
                    (o.x, std::f64::consts::FRAC_PI_4 * (o.y / o.x))
                } else if o.y != 0.0 {
                    (o.y, std::f64::consts::FRAC_PI_2 - std::f64::consts::FRAC_PI_4 * (o.x / o.y))
                } else {
                    (0.0, 0.0)
                };
                let want = glam::DVec2::new(theta.cos(), theta.sin()) * r;
                assert!((d.as_dvec2() - want).length() < 4e-7, "{}: {d} against {want}", p[i]);
                assert!(d.length() <= 1.0 + 1e-6);
            }
        }
    }
}
