//! Sampling: where in the pixel, on the lens, in the shutter interval and on the lights each
//! camera sample looks, and how samples are reconstructed into pixels.
//!
//! A [`Sampler`] answers `get_2d(pixel, sample, dimension)`: a point of `[0, 1)^2` that depends
//! only on those numbers and the seed. The samples of one pixel are stratified per dimension
//! (for the stratified kinds), and every dimension is decorrelated from the others by its own
//! permutation or scramble, so pixel position, lens, time and light samples never line up.

pub mod acos;
pub mod disk;
pub mod distribution;
pub mod filter;
pub mod hash;
pub mod warp;

use crate::geometry::packet::LANES;
use glam::Vec2;
use hash::{hash, mix32, owen_scramble, owen_scramble_reversed, permute, unit};

/// The sampling patterns glint offers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SamplerKind {
    /// The centres of a regular grid (no randomness within a pixel; strata shuffled per dimension).
    Uniform,
    /// Independent uniform random points.
    Random,
    /// One random point in each cell of a grid (stratified).
    Jittered,
    /// Latin hypercube: one sample in each row and each column of an n x n grid.
    NRooks,
    /// Correlated multi-jittered (Kensler 2013): jittered and n-rooks at once.
    MultiJittered,
    /// Owen-scrambled Sobol (0,2)-sequence, index-shuffled per dimension (Burley 2020); the
    /// default: lowest error at equal sample counts in BENCH.md's comparison.
    #[default]
    Sobol,
}

impl SamplerKind {
    pub const ALL: [SamplerKind; 6] = [
        SamplerKind::Uniform,
        SamplerKind::Random,
        SamplerKind::Jittered,
        SamplerKind::NRooks,
        SamplerKind::MultiJittered,
        SamplerKind::Sobol,
    ];

    pub fn name(self) -> &'static str {
        match self {
            SamplerKind::Uniform => "uniform",
            SamplerKind::Random => "random",
            SamplerKind::Jittered => "jittered",
            SamplerKind::NRooks => "n-rooks",
            SamplerKind::MultiJittered => "multi-jittered",
            SamplerKind::Sobol => "sobol",
        }
    }
}

/// Dimensions a camera sample uses; per-bounce dimensions come from [`Dim::bounce`].
pub struct Dim;

impl Dim {
    pub const PIXEL: u32 = 0;
    pub const LENS: u32 = 1;
    pub const TIME: u32 = 2;
    /// Dimension `k` of the event `event` at bounce `depth` (lights, glossy lobes).
    pub fn bounce(depth: u32, event: u32) -> u32 {
        16 + depth * 64 + event
    }
}

/// A sampler for `spp` samples per pixel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sampler {
    pub kind: SamplerKind,
    pub spp: u32,
    pub seed: u32,
    /// Grid of the stratified kinds: `cols * rows >= spp`.
    cols: u32,
    rows: u32,
    /// The seed, hashed once.
    seed_key: u32,
}

impl Sampler {
    pub fn new(kind: SamplerKind, spp: u32, seed: u32) -> Self {
        let spp = spp.max(1);
        let cols = (spp as f64).sqrt().floor().max(1.0) as u32;
        let rows = spp.div_ceil(cols);
        Sampler { kind, spp, seed, cols, rows, seed_key: mix32(seed ^ 0x2545_f491) }
    }

    /// Sample `s` (of `spp`) of `pixel` in 2D dimension `dim`.
    #[inline]
    pub fn get_2d(&self, pixel: u32, s: u32, dim: u32) -> Vec2 {
        self.get_2d_keyed(self.pixel_key(pixel), s, dim)
    }

    /// The hash of `pixel` and the seed that every sample of the pixel derives from: callers that
    /// draw many samples of one pixel compute it once and use [`Sampler::get_2d_keyed`].
    #[inline]
    pub fn pixel_key(&self, pixel: u32) -> u32 {
        mix32(pixel ^ self.seed_key)
    }

    /// [`Sampler::get_2d`] for the pixel whose [`Sampler::pixel_key`] is `pixel_key`.
    #[inline]
    pub fn get_2d_keyed(&self, pixel_key: u32, s: u32, dim: u32) -> Vec2 {
        let key = dim_key(pixel_key, dim);
        // The default kind is inlined into every draw; the others share one out-of-line call.
        if self.kind == SamplerKind::Sobol { sobol_2d(s, key) } else { self.other_2d(s, key) }
    }

    /// The kinds other than Sobol.
    #[inline(never)]
    fn other_2d(&self, s: u32, key: u32) -> Vec2 {
        let r = |salt: u32| unit(hash(&[key, s, salt]));
        let (cols, rows) = (self.cols, self.rows);
        match self.kind {
            SamplerKind::Random => Vec2::new(r(1), r(2)),
            SamplerKind::Uniform | SamplerKind::Jittered => {
                let cell = permute(s, self.spp, key);
                let (cx, cy) = (cell % cols, cell / cols);
                let (jx, jy) = if self.kind == SamplerKind::Uniform { (0.5, 0.5) } else { (r(1), r(2)) };
                Vec2::new((cx as f32 + jx) / cols as f32, (cy as f32 + jy) / rows as f32)
            }
            SamplerKind::NRooks => {
                let n = self.spp as f32;
                let x = permute(s, self.spp, key ^ 0x68e3_1da4);
                let y = permute(s, self.spp, key ^ 0xb529_7a4d);
                Vec2::new((x as f32 + r(1)) / n, (y as f32 + r(2)) / n)
            }
            SamplerKind::MultiJittered => {
                // Kensler's correlated multi-jittering on a cols x rows grid.
                let s = permute(s, self.spp, key ^ 0x51633e2d);
                let (m, n) = (cols, rows);
                let (i, j) = (s % m, s / m);
                let sx = permute(i, m, key.wrapping_mul(0x68bc_21eb));
                let sy = permute(j, n, key.wrapping_mul(0x02e5_be93));
                let x = (i as f32 + (sy as f32 + r(1)) / n as f32) / m as f32;
                let y = (j as f32 + (sx as f32 + r(2)) / m as f32) / n as f32;
                Vec2::new(x.min(ONE_MINUS_EPS), y.min(ONE_MINUS_EPS))
            }
            SamplerKind::Sobol => sobol_2d(s, key),
        }
    }

    /// [`Sampler::get_2d_keyed`] for eight (pixel key, sample) pairs at once: the same points,
    /// with the integer hashing of the default kind done a lane per SIMD slot.
    #[inline(always)]
    pub fn get_2d_lanes(&self, pixel_keys: &[u32; LANES], s: &[u32; LANES], dim: u32) -> [Vec2; LANES] {
        self.lanes(pixel_keys, false, s, dim)
    }

    /// [`Sampler::get_2d_lanes`] for eight samples of one pixel: the keys of the pixel's
    /// dimension are hashed once instead of once per lane.
    #[inline(always)]
    pub fn get_2d_pixel_lanes(&self, pixel_key: u32, s: &[u32; LANES], dim: u32) -> [Vec2; LANES] {
        self.lanes(&[pixel_key; LANES], true, s, dim)
    }

    /// Lanes of `pixel_keys`, all equal when `one_pixel`.
    #[inline(always)]
    fn lanes(&self, pixel_keys: &[u32; LANES], one_pixel: bool, s: &[u32; LANES], dim: u32) -> [Vec2; LANES] {
        if self.kind != SamplerKind::Sobol {
            return std::array::from_fn(|l| self.get_2d_keyed(pixel_keys[l], s[l], dim));
        }
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::is_x86_feature_detected as has;
            if has!("avx2") {
                // SAFETY: the CPU has AVX2.
                return unsafe { sobol_2d_lanes_avx2(pixel_keys, one_pixel, s, dim) };
            }
            if has!("sse4.1") {
                // SAFETY: the CPU has SSE4.1.
                return unsafe { sobol_2d_lanes_sse41(pixel_keys, one_pixel, s, dim) };
            }
        }
        sobol_2d_lanes(pixel_keys, one_pixel, s, dim)
    }

    /// A 1D sample (the first coordinate of a 2D one).
    #[inline]
    pub fn get_1d(&self, pixel: u32, s: u32, dim: u32) -> f32 {
        self.get_2d(pixel, s, dim).x
    }

    /// [`Sampler::get_1d`] for a pixel given by its [`Sampler::pixel_key`].
    #[inline]
    pub fn get_1d_keyed(&self, pixel_key: u32, s: u32, dim: u32) -> f32 {
        self.get_2d_keyed(pixel_key, s, dim).x
    }
}

/// One key per (pixel, dimension, seed): every permutation and scramble of the dimension's
/// samples in the pixel derives from it.
#[inline(always)]
fn dim_key(pixel_key: u32, dim: u32) -> u32 {
    mix32(pixel_key ^ dim.wrapping_mul(0x9e37_79b9))
}

/// Salts of the two coordinates' scrambles in [`sobol_2d`].
const SCRAMBLE_X: u32 = 0x68bc_21eb;
const SCRAMBLE_Y: u32 = 0x02e5_be93;

/// Point `s` of the index-shuffled, Owen-scrambled 2D Sobol sequence for `key`.
#[inline(always)]
fn sobol_2d(s: u32, key: u32) -> Vec2 {
    // Shuffle the index (Owen-scrambling it), then scramble both coordinates; the coordinates
    // are built and scrambled bit-reversed, which saves reversals: dimension 0 reversed is the
    // index itself.
    let i = owen_scramble(s, key);
    let x = owen_scramble_reversed(i, mix32(key ^ SCRAMBLE_X));
    let y = owen_scramble_reversed(sobol_dim1_reversed(i), mix32(key ^ SCRAMBLE_Y));
    // Both coordinates back to normal bit order in one 64-bit reversal (x86 has no bit-reverse
    // instruction: each reversal is some fifteen operations).
    let both = (((y as u64) << 32) | x as u64).reverse_bits();
    Vec2::new(to_unit((both >> 32) as u32), to_unit(both as u32))
}

/// [`sobol_2d_lanes`] compiled for AVX2, which multiplies all eight 32-bit lanes in one
/// instruction (and is inlined into the AVX2 build of the tile loop).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn sobol_2d_lanes_avx2(keys: &[u32; LANES], one_pixel: bool, s: &[u32; LANES], dim: u32) -> [Vec2; LANES] {
    sobol_2d_lanes(keys, one_pixel, s, dim)
}

/// [`sobol_2d_lanes`] compiled for SSE4.1, which multiplies four 32-bit lanes in one instruction.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "sse4.1")]
#[inline]
unsafe fn sobol_2d_lanes_sse41(keys: &[u32; LANES], one_pixel: bool, s: &[u32; LANES], dim: u32) -> [Vec2; LANES] {
    sobol_2d_lanes(keys, one_pixel, s, dim)
}

/// [`Sampler::get_2d_keyed`]'s Sobol points lane by lane, written as loops over the lanes so
/// that they vectorise; `one_pixel` says that every lane has the same pixel key.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn sobol_2d_lanes(pixel_keys: &[u32; LANES], one_pixel: bool, s: &[u32; LANES], dim: u32) -> [Vec2; LANES] {
    // The keys of a pixel's dimension and of its two coordinates' scrambles, hashed once for
    // lanes of one pixel.
    let keys = |k: u32| {
        let key = dim_key(k, dim);
        (key, mix32(key ^ SCRAMBLE_X), mix32(key ^ SCRAMBLE_Y))
    };
    let (mut key, mut kx, mut ky) = ([0u32; LANES], [0u32; LANES], [0u32; LANES]);
    if one_pixel {
        let (a, b, c) = keys(pixel_keys[0]);
        (key, kx, ky) = ([a; LANES], [b; LANES], [c; LANES]);
    } else {
        for l in 0..LANES {
            (key[l], kx[l], ky[l]) = keys(pixel_keys[l]);
        }
    }
    let (mut i, mut x, mut y) = ([0u32; LANES], [0u32; LANES], [0u32; LANES]);
    for l in 0..LANES {
        i[l] = owen_scramble(s[l], key[l]);
    }
    for l in 0..LANES {
        y[l] = sobol_dim1_reversed(i[l]);
    }
    for l in 0..LANES {
        x[l] = owen_scramble_reversed(i[l], kx[l]).reverse_bits();
        y[l] = owen_scramble_reversed(y[l], ky[l]).reverse_bits();
    }
    std::array::from_fn(|l| Vec2::new(to_unit(x[l]), to_unit(y[l])))
}

const ONE_MINUS_EPS: f32 = 1.0 - f32::EPSILON / 2.0;

/// A 32-bit fixed-point fraction as a float in [0, 1).
#[inline]
fn to_unit(x: u32) -> f32 {
    ((x >> 8) as f32 * (1.0 / (1u32 << 24) as f32)).min(ONE_MINUS_EPS)
}

/// The second dimension of the Sobol sequence (direction numbers of the polynomial x + 1), bit
/// by bit: the reference the tables below are checked against.
#[cfg(test)]
fn sobol_dim1(mut i: u32) -> u32 {
    let mut v = 1u32 << 31;
    let mut x = 0;
    while i != 0 {
        if i & 1 == 1 {
            x ^= v;
        }
        i >>= 1;
        v ^= v >> 1;
    }
    x
}

/// `sobol_dim1(i).reverse_bits()` in five shift-and-XOR steps, with no tables, so that it
/// vectorises. Dimension 1's direction numbers are the rows of Pascal's triangle mod 2:
/// bit-reversed, direction number k has bit j set exactly when the bits of j are a subset of
/// those of k (Lucas' theorem). So bit j of the result is the XOR of the index bits k that are
/// supersets of j, a superset-sum transform: one step per bit b of the bit position, folding
/// each position with bit b set into the one without it.
#[inline(always)]
fn sobol_dim1_reversed(i: u32) -> u32 {
    let mut y = i;
    y ^= (y >> 1) & 0x5555_5555;
    y ^= (y >> 2) & 0x3333_3333;
    y ^= (y >> 4) & 0x0f0f_0f0f;
    y ^= (y >> 8) & 0x00ff_00ff;
    y ^= y >> 16;
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    fn points(kind: SamplerKind, spp: u32, pixel: u32, dim: u32) -> Vec<Vec2> {
        let s = Sampler::new(kind, spp, 7);
        (0..spp).map(|i| s.get_2d(pixel, i, dim)).collect()
    }

    /// Each cell of a k x k grid holds exactly one point.
    fn one_per_cell(p: &[Vec2], k: u32) -> bool {
        let mut seen = vec![0; (k * k) as usize];
        for v in p {
            let (x, y) = ((v.x * k as f32) as u32, (v.y * k as f32) as u32);
            seen[(y * k + x) as usize] += 1;
        }
        seen.iter().all(|&c| c == 1)
    }

    /// Each of n columns and each of n rows holds exactly one point.
    fn n_rooks(p: &[Vec2]) -> bool {
        let n = p.len();
        let (mut cols, mut rows) = (vec![0; n], vec![0; n]);
        for v in p {
            cols[(v.x * n as f32) as usize] += 1;
            rows[(v.y * n as f32) as usize] += 1;
        }
        cols.iter().chain(&rows).all(|&c| c == 1)
    }

    #[test]
    fn all_points_are_in_the_unit_square() {
        for kind in SamplerKind::ALL {
            for spp in [1, 2, 5, 16, 100] {
                for v in points(kind, spp, 3, 4) {
                    assert!((0.0..1.0).contains(&v.x) && (0.0..1.0).contains(&v.y), "{kind:?} {v}");
                }
            }
        }
    }

    #[test]
    fn stratified_kinds_put_one_sample_in_each_stratum() {
        for pixel in [0, 1, 999] {
            for dim in [Dim::PIXEL, Dim::LENS, Dim::bounce(2, 1)] {
                for kind in [SamplerKind::Uniform, SamplerKind::Jittered, SamplerKind::MultiJittered] {
                    assert!(one_per_cell(&points(kind, 16, pixel, dim), 4), "{kind:?}");
                    assert!(one_per_cell(&points(kind, 100, pixel, dim), 10), "{kind:?}");
                }
                assert!(n_rooks(&points(SamplerKind::NRooks, 64, pixel, dim)));
                assert!(n_rooks(&points(SamplerKind::MultiJittered, 64, pixel, dim)));
                // The (0,2)-sequence: every 4x4 cell and every 16x1 / 1x16 elementary interval.
                let p = points(SamplerKind::Sobol, 16, pixel, dim);
                assert!(one_per_cell(&p, 4) && n_rooks(&p));
            }
        }
    }

    /// Star discrepancy estimated over a grid of anchored boxes.
    fn discrepancy(p: &[Vec2]) -> f32 {
        let mut worst = 0.0f32;
        for a in 1..=20 {
            for b in 1..=20 {
                let (x, y) = (a as f32 / 20.0, b as f32 / 20.0);
                let inside = p.iter().filter(|v| v.x < x && v.y < y).count() as f32 / p.len() as f32;
                worst = worst.max((inside - x * y).abs());
            }
        }
        worst
    }

    #[test]
    fn stratified_kinds_have_lower_discrepancy_than_random() {
        let avg = |kind| (0..20).map(|px| discrepancy(&points(kind, 64, px, 0))).sum::<f32>() / 20.0;
        let random = avg(SamplerKind::Random);
        for kind in [SamplerKind::Jittered, SamplerKind::MultiJittered, SamplerKind::Sobol] {
            assert!(avg(kind) < 0.6 * random, "{kind:?}: {} vs random {random}", avg(kind));
        }
    }

    #[test]
    fn dimensions_and_pixels_are_decorrelated() {
        // The same sample index must not land in the same stratum in every dimension.
        for kind in SamplerKind::ALL {
            let a = points(kind, 16, 5, Dim::PIXEL);
            let b = points(kind, 16, 5, Dim::LENS);
            let c = points(kind, 16, 6, Dim::PIXEL);
            let same = |p: &[Vec2], q: &[Vec2]| p.iter().zip(q).filter(|(u, v)| (**u - **v).length() < 1e-6).count();
            if kind != SamplerKind::Uniform {
                assert!(same(&a, &b) < 4 && same(&a, &c) < 4, "{kind:?}");
            }
        }
    }

    #[test]
    fn sobol_dimension_one_matches_the_direction_numbers() {
        let mut x = 0x1234_5678u32;
        let fixed = [0u32, 1, 2, 3, 255, 256, 1000, 0xdead_beef, u32::MAX];
        let random = (0..10_000).map(|_| {
            x = mix32(x.wrapping_add(0x9e37_79b9));
            x
        });
        for i in fixed.into_iter().chain(0..4096).chain(random) {
            assert_eq!(sobol_dim1_reversed(i), sobol_dim1(i).reverse_bits(), "{i}");
        }
    }

    #[test]
    fn lanes_give_the_single_draws() {
        for kind in SamplerKind::ALL {
            let s = Sampler::new(kind, 64, 3);
            let keys: [u32; LANES] = std::array::from_fn(|l| s.pixel_key(l as u32 * 977));
            let idx: [u32; LANES] = std::array::from_fn(|l| (l as u32 * 13) % 64);
            let got = s.get_2d_lanes(&keys, &idx, Dim::LENS);
            let one = s.get_2d_pixel_lanes(keys[5], &idx, Dim::LENS);
            for l in 0..LANES {
                assert_eq!(got[l], s.get_2d_keyed(keys[l], idx[l], Dim::LENS), "{kind:?} lane {l}");
                assert_eq!(one[l], s.get_2d_keyed(keys[5], idx[l], Dim::LENS), "{kind:?} lane {l} of one pixel");
            }
        }
    }

    #[test]
    fn samples_are_deterministic() {
        for kind in SamplerKind::ALL {
            assert_eq!(points(kind, 9, 42, 3), points(kind, 9, 42, 3));
        }
    }
}
