//! The course's Perlin noise (section 1.7, from the slides): 16 gradients, a permutation of
//! 0..15 (the course shuffles it at random; glint uses one fixed shuffle so that renders are
//! repeatable, which is why no Perlin reference can be matched pixel for pixel), the weight
//! `w(t) = -6|t|^5 + 15|t|^4 - 10|t|^3 + 1`, and the sum over the 8 lattice corners of
//! `w(dx) w(dy) w(dz) (g . d)` at `NoiseScale` times the point. `NoiseConversion`: `absval`
//! gives |n|, `linear` (n + 1) / 2. `NumOctaves` K (default 1) sums octaves k = 0..K-1 at
//! weights 2^-k, abs per octave for absval (course question Q6; unverified).

use super::image::to_index;
use glam::Vec3;

/// The 16 gradients of the slides.
const GRADIENTS: [[f32; 3]; 16] = [
    [1.0, 1.0, 0.0],
    [-1.0, 1.0, 0.0],
    [1.0, -1.0, 0.0],
    [-1.0, -1.0, 0.0],
    [1.0, 0.0, 1.0],
    [-1.0, 0.0, 1.0],
    [1.0, 0.0, -1.0],
    [-1.0, 0.0, -1.0],
    [0.0, 1.0, 1.0],
    [0.0, -1.0, 1.0],
    [0.0, 1.0, -1.0],
    [0.0, -1.0, -1.0],
    [1.0, 1.0, 0.0],
    [-1.0, 1.0, 0.0],
    [0.0, -1.0, 1.0],
    [0.0, -1.0, -1.0],
];

/// glint's fixed permutation of 0..15 (a shuffle, in place of the course's random one).
const PERMUTATION: [usize; 16] = [11, 3, 14, 6, 0, 9, 13, 2, 8, 15, 5, 1, 12, 7, 4, 10];

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NoiseConversion {
    /// |n|: veins.
    Absval,
    /// (n + 1) / 2: patches (the default when absent).
    #[default]
    Linear,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Perlin {
    pub scale: f32,
    pub conversion: NoiseConversion,
    pub octaves: u32,
}

/// The weight `w(t)` and its derivative `w'(t)` for `t` in [-1, 1] (zero beyond).
#[inline(always)]
fn weight(t: f32) -> (f32, f32) {
    let a = t.abs();
    if a >= 1.0 {
        return (0.0, 0.0);
    }
    let a2 = a * a;
    let a3 = a2 * a;
    let w = -6.0 * a3 * a2 + 15.0 * a3 * a - 10.0 * a3 + 1.0;
    let dw = (-30.0 * a2 * a2 + 60.0 * a3 - 30.0 * a2) * t.signum();
    (w, dw)
}

/// The gradient of lattice corner (i, j, k): the permutation indexed by each coordinate modulo 16
/// (`& 15` is the Euclidean remainder for negative coordinates too).
#[inline(always)]
fn gradient(i: i64, j: i64, k: i64) -> Vec3 {
    let m = |v: i64| (v & 15) as usize;
    let idx = PERMUTATION[m(i + PERMUTATION[m(j + PERMUTATION[m(k)] as i64)] as i64)];
    Vec3::from(GRADIENTS[idx])
}

/// The raw noise at `p`, in about [-1, 1].
pub fn noise(p: Vec3) -> f32 {
    lattice::<false>(p).0
}

/// The raw noise at `p` and its gradient (by `p`), in one pass over the eight corners.
pub fn noise_and_gradient(p: Vec3) -> (f32, Vec3) {
    lattice::<true>(p)
}

/// The noise at `p`, and with `GRADIENT` its gradient (else zero, at no cost): the weights are
/// products of one factor per axis, so each axis's two factors and their derivatives are found
/// once.
#[inline(always)]
fn lattice<const GRADIENT: bool>(p: Vec3) -> (f32, Vec3) {
    if !p.is_finite() {
        return (0.0, Vec3::ZERO);
    }
    let p = p.clamp(Vec3::splat(-1e9), Vec3::splat(1e9));
    // The cell's corner: the floor of each coordinate (exact as a float again).
    let (i, j, k) = (to_index(p.x), to_index(p.y), to_index(p.z));
    let f = p - Vec3::new(i as f32, j as f32, k as f32);
    // Per axis, the factors of the corner below (0) and above (1) and their derivatives.
    let axis = |t: f32| [weight(t), weight(t - 1.0)];
    let (wx, wy, wz) = (axis(f.x), axis(f.y), axis(f.z));
    let (mut n, mut grad) = (0.0, Vec3::ZERO);
    for c in 0..8 {
        let (a, b, d) = (c & 1, (c >> 1) & 1, (c >> 2) & 1);
        let delta = f - Vec3::new(a as f32, b as f32, d as f32);
        let g = gradient(i + a as i64, j + b as i64, k + d as i64);
        let ((x, dx), (y, dy), (z, dz)) = (wx[a], wy[b], wz[d]);
        let w = x * y * z;
        let dot = g.dot(delta);
        n += w * dot;
        if GRADIENT {
            grad += Vec3::new(dx * y * z, x * dy * z, x * y * dz) * dot + w * g;
        }
    }
    (n, grad)
}

impl Perlin {
    /// The converted noise at the point `p` (before `NoiseScale`).
    #[inline]
    pub fn at(&self, p: Vec3) -> f32 {
        self.octaves::<false>(p).0
    }

    /// [`Perlin::at`] and its gradient by `p` (for bump mapping). Where `absval` folds the noise
    /// at zero the gradient is that of the side `p` is on.
    #[inline(always)]
    pub fn at_with_gradient(&self, p: Vec3) -> (f32, Vec3) {
        self.octaves::<true>(p)
    }

    /// The octaves' sum, converted, and with `GRADIENT` its gradient (else zero).
    #[inline(always)]
    fn octaves<const GRADIENT: bool>(&self, p: Vec3) -> (f32, Vec3) {
        let p = p * self.scale;
        let (mut sum, mut grad) = (0.0, Vec3::ZERO);
        let mut amp = 1.0;
        let mut freq = 1.0;
        for _ in 0..self.octaves.max(1) {
            let (n, g) = lattice::<GRADIENT>(p * freq);
            let (n, g) = if self.conversion == NoiseConversion::Absval && n < 0.0 { (-n, -g) } else { (n, g) };
            sum += amp * n;
            grad += g * (amp * freq);
            amp *= 0.5;
            freq *= 2.0;
        }
        grad *= self.scale;
        match self.conversion {
            NoiseConversion::Absval => (sum, grad),
            NoiseConversion::Linear => ((sum + 1.0) / 2.0, grad / 2.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_is_zero_on_the_lattice_and_smooth_between() {
        for p in [Vec3::ZERO, Vec3::new(3.0, -2.0, 7.0)] {
            assert!(noise(p).abs() < 1e-6);
        }
        let p = Vec3::new(0.3, 1.7, -2.2);
        let h = 1e-3;
        assert!((noise(p + Vec3::X * h) - noise(p)).abs() < 1e-2);
        let mut seen = (f32::MAX, f32::MIN);
        for i in 0..2000 {
            let q = Vec3::new(i as f32 * 0.137, i as f32 * 0.071, i as f32 * 0.053);
            let n = noise(q);
            seen = (seen.0.min(n), seen.1.max(n));
        }
        assert!(seen.0 > -1.5 && seen.1 < 1.5 && seen.1 - seen.0 > 0.5, "{seen:?}");
        let mut sorted = PERMUTATION;
        sorted.sort_unstable();
        assert_eq!(sorted, std::array::from_fn(|i| i));
    }

    #[test]
    fn conversions() {
        let lin = Perlin { scale: 1.0, conversion: NoiseConversion::Linear, octaves: 1 };
        let abs = Perlin { conversion: NoiseConversion::Absval, ..lin };
        let p = Vec3::new(0.4, 0.2, 0.9);
        assert!((lin.at(p) - (noise(p) + 1.0) / 2.0).abs() < 1e-6);
        assert!((abs.at(p) - noise(p).abs()).abs() < 1e-6);
    }

    #[test]
    fn the_gradient_is_the_derivative_of_the_noise() {
        for conversion in [NoiseConversion::Linear, NoiseConversion::Absval] {
            let t = Perlin { scale: 1.7, conversion, octaves: 3 };
            for i in 0..200 {
                let p = Vec3::new(i as f32 * 0.173 - 9.0, i as f32 * 0.091 + 0.3, -(i as f32) * 0.057);
                let (v, g) = t.at_with_gradient(p);
                assert_eq!(v, t.at(p));
                let h = 1e-3;
                let central = |e: Vec3| (t.at(p + e * h) - t.at(p - e * h)) / (2.0 * h);
                let numeric = Vec3::new(central(Vec3::X), central(Vec3::Y), central(Vec3::Z));
                // Away from absval's folds (where the noise changes sign within the step).
                let folds = (0..3).any(|o| {
                    let q = p * t.scale * (1 << o) as f32;
                    noise(q - Vec3::splat(0.02)).signum() != noise(q + Vec3::splat(0.02)).signum()
                });
                if conversion == NoiseConversion::Absval && folds {
                    continue;
                }
                assert!(
                    (g - numeric).length() < 2e-2 * (1.0 + g.length()),
                    "{conversion:?} at {p}: {g} against {numeric}"
                );
            }
        }
    }
}
