//! The course's Perlin noise (section 1.7, from the slides): 16 gradients, a permutation of
//! 0..15 (the course shuffles it at random; glint uses one fixed shuffle so that renders are
//! repeatable, which is why no Perlin reference can be matched pixel for pixel), the weight
//! `w(t) = -6|t|^5 + 15|t|^4 - 10|t|^3 + 1`, and the sum over the 8 lattice corners of
//! `w(dx) w(dy) w(dz) (g . d)` at `NoiseScale` times the point. `NoiseConversion`: `absval`
//! gives |n|, `linear` (n + 1) / 2. `NumOctaves` K (default 1) sums octaves k = 0..K-1 at
//! weights 2^-k, abs per octave for absval (course question Q6; unverified).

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

#[inline(always)]
fn weight(t: f32) -> f32 {
    let t = t.abs();
    if t >= 1.0 {
        return 0.0;
    }
    let t3 = t * t * t;
    -6.0 * t3 * t * t + 15.0 * t3 * t - 10.0 * t3 + 1.0
}

#[inline(always)]
fn gradient(i: i64, j: i64, k: i64) -> Vec3 {
    let m = |v: i64| v.rem_euclid(16) as usize;
    let idx = PERMUTATION[m(i + PERMUTATION[m(j + PERMUTATION[m(k)] as i64)] as i64)];
    Vec3::from(GRADIENTS[idx])
}

/// The raw noise at `p`, in about [-1, 1].
pub fn noise(p: Vec3) -> f32 {
    if !p.is_finite() {
        return 0.0;
    }
    let p = p.clamp(Vec3::splat(-1e9), Vec3::splat(1e9));
    let base = p.floor();
    let (i, j, k) = (base.x as i64, base.y as i64, base.z as i64);
    let mut n = 0.0;
    for c in 0..8 {
        let (a, b, d) = ((c & 1) as i64, ((c >> 1) & 1) as i64, ((c >> 2) & 1) as i64);
        let corner = Vec3::new((i + a) as f32, (j + b) as f32, (k + d) as f32);
        let delta = p - corner;
        n += weight(delta.x) * weight(delta.y) * weight(delta.z) * gradient(i + a, j + b, k + d).dot(delta);
    }
    n
}

impl Perlin {
    /// The converted noise at the point `p` (before `NoiseScale`).
    #[inline]
    pub fn at(&self, p: Vec3) -> f32 {
        let p = p * self.scale;
        let mut sum = 0.0;
        let mut amp = 1.0;
        let mut freq = 1.0;
        for _ in 0..self.octaves.max(1) {
            let n = noise(p * freq);
            sum += amp * if self.conversion == NoiseConversion::Absval { n.abs() } else { n };
            amp *= 0.5;
            freq *= 2.0;
        }
        match self.conversion {
            NoiseConversion::Absval => sum,
            NoiseConversion::Linear => (sum + 1.0) / 2.0,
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
}
