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

/// The weight `w(t)` and its derivative `w'(t)` for `t` in [-1, 1] (zero beyond; chosen after,
/// not branched on, so that several weights can go through vector instructions at once).
#[inline(always)]
fn weight(t: f32) -> (f32, f32) {
    let a = t.abs();
    let a2 = a * a;
    let a3 = a2 * a;
    let w = -6.0 * a3 * a2 + 15.0 * a3 * a - 10.0 * a3 + 1.0;
    let dw = (-30.0 * a2 * a2 + 60.0 * a3 - 30.0 * a2) * t.signum();
    if a >= 1.0 { (0.0, 0.0) } else { (w, dw) }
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
/// once. The eight corners' terms are worked out side by side, a lane per corner (so that they
/// go through vector instructions), and summed after in corner order: the sums a loop over the
/// corners adding each term in turn gives, bit for bit.
#[inline(always)]
fn lattice<const GRADIENT: bool>(p: Vec3) -> (f32, Vec3) {
    if !p.is_finite() {
        return (0.0, Vec3::ZERO);
    }
    let p = p.clamp(Vec3::splat(-1e9), Vec3::splat(1e9));
    // The cell's corner: the floor of each coordinate (exact as a float again).
    let (i, j, k) = (to_index(p.x), to_index(p.y), to_index(p.z));
    let f = p - Vec3::new(i as f32, j as f32, k as f32);
    // Per axis, the factors of the corner below (0) and above (1) and their derivatives (side
    // by side too: lanes 2m and 2m + 1 for axis m).
    let ts = [f.x, f.x - 1.0, f.y, f.y - 1.0, f.z, f.z - 1.0, 0.0, 0.0];
    let mut ws = [(0.0, 0.0); 8];
    for m in 0..8 {
        ws[m] = weight(ts[m]);
    }
    let (wx, wy, wz) = ([ws[0], ws[1]], [ws[2], ws[3]], [ws[4], ws[5]]);
    // Corner c is (i + a, j + b, k + d) for the bits a, b, d of c.
    let bit = |c: usize, s: usize| (c >> s) & 1;
    let lanes = |v: &dyn Fn(usize) -> f32| -> [f32; 8] { std::array::from_fn(v) };
    let g: [Vec3; 8] =
        std::array::from_fn(|c| gradient(i + bit(c, 0) as i64, j + bit(c, 1) as i64, k + bit(c, 2) as i64));
    let (gx, gy, gz) = (lanes(&|c| g[c].x), lanes(&|c| g[c].y), lanes(&|c| g[c].z));
    let (x, dx) = (lanes(&|c| wx[bit(c, 0)].0), lanes(&|c| wx[bit(c, 0)].1));
    let (y, dy) = (lanes(&|c| wy[bit(c, 1)].0), lanes(&|c| wy[bit(c, 1)].1));
    let (z, dz) = (lanes(&|c| wz[bit(c, 2)].0), lanes(&|c| wz[bit(c, 2)].1));
    let (ex, ey, ez) = (lanes(&|c| bit(c, 0) as f32), lanes(&|c| bit(c, 1) as f32), lanes(&|c| bit(c, 2) as f32));
    let (mut tn, mut tx, mut ty, mut tz) = ([0.0f32; 8], [0.0f32; 8], [0.0f32; 8], [0.0f32; 8]);
    for c in 0..8 {
        // The corner's offset `f - (a, b, d)`, its weight, and its gradient's dot with the offset.
        let (ox, oy, oz) = (f.x - ex[c], f.y - ey[c], f.z - ez[c]);
        let w = x[c] * y[c] * z[c];
        let dot = gx[c] * ox + gy[c] * oy + gz[c] * oz;
        tn[c] = w * dot;
        if GRADIENT {
            tx[c] = dx[c] * y[c] * z[c] * dot + w * gx[c];
            ty[c] = x[c] * dy[c] * z[c] * dot + w * gy[c];
            tz[c] = x[c] * y[c] * dz[c] * dot + w * gz[c];
        }
    }
    let (mut n, mut grad) = (0.0, Vec3::ZERO);
    for c in 0..8 {
        n += tn[c];
        if GRADIENT {
            grad += Vec3::new(tx[c], ty[c], tz[c]);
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
