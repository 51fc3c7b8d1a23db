//! Eight `f32` lanes: a single ray's work on eight things at once (a node's child boxes, two
//! packets of four triangles), or a packet's eight rays' work on one thing (`Ray8::of_packet`),
//! in two builds: [`F8`] (two SSE registers, the baseline of every x86_64 and what other targets
//! get) and `Avx8` (one AVX register, for the AVX2 builds of the single-ray walk and of the
//! scene's packet queries; private to the crate, since its methods are sound only where the CPU
//! has AVX2 and FMA). Both run the same IEEE operations in the same order, so both give the same
//! bits, except [`Lanes::mul_sub`]: fused in `Avx8`, rounded twice in `F8`.

use crate::geometry::packet::{F8, M8, RayPacket};
use glam::{Vec3, Vec4};
use std::ops::BitAnd;

/// Eight `f32` lanes and their comparisons.
pub trait Lanes: Copy {
    /// A per-lane mask (what comparisons give).
    type Mask: Copy + BitAnd<Output = Self::Mask>;
    fn splat(v: f32) -> Self;
    /// One row of a node's boxes.
    fn load(row: &[f32; 8]) -> Self;
    /// Lanes 0-3 from `lo`, 4-7 from `hi`.
    fn join(lo: Vec4, hi: Vec4) -> Self;
    fn add(self, o: Self) -> Self;
    fn sub(self, o: Self) -> Self;
    fn mul(self, o: Self) -> Self;
    fn div(self, o: Self) -> Self;
    /// `self * m - c`: fused (rounded once) where the lanes have a fused multiply-subtract
    /// (`Avx8`), else rounded twice (`F8`: baseline x86_64 has none, and emulating one costs
    /// dozens of instructions a lane). So the two builds may differ in the last bit here: the
    /// one caller, the slab test, needs only that both err on the side of entering a box.
    fn mul_sub(self, m: Self, c: Self) -> Self;
    fn min(self, o: Self) -> Self;
    fn max(self, o: Self) -> Self;
    fn abs(self) -> Self;
    /// The ordered comparisons (false where either lane is NaN), and `ne` (true there).
    fn le(self, o: Self) -> Self::Mask;
    fn lt(self, o: Self) -> Self::Mask;
    fn ge(self, o: Self) -> Self::Mask;
    fn gt(self, o: Self) -> Self::Mask;
    fn ne(self, o: Self) -> Self::Mask;
    /// The larger and the smaller of each pair of lanes read as signed integers (their bits),
    /// and where `self`'s lane is the greater so read: for floats that are not NaN, the same
    /// as the float maximum, minimum and `>` wherever one of the two is `+0` or above, and a
    /// negative value wherever both are below (one cycle each, against four for floats).
    fn max_bits(self, o: Self) -> Self;
    fn min_bits(self, o: Self) -> Self;
    fn gt_bits(self, o: Self) -> Self::Mask;
    /// Lanes 0-3.
    fn low(self) -> Vec4;
    /// Bit `i` set where lane `i` of `m` is.
    fn bits(m: Self::Mask) -> u32;
    fn to_array(self) -> [f32; 8];
    fn from_array(a: [f32; 8]) -> Self;
    /// `a` in the lanes whose bit is set in `bits`, else `b`.
    fn blend(bits: u32, a: Self, b: Self) -> Self;
}

/// `a . b` lane by lane, as glam's scalar `Vec3::dot` (the same operations in the same order).
#[inline(always)]
pub fn dot3<L: Lanes>(a: &[L; 3], b: &[L; 3]) -> L {
    a[0].mul(b[0]).add(a[1].mul(b[1])).add(a[2].mul(b[2]))
}

/// `a x b` lane by lane, as glam's scalar `Vec3::cross`.
#[inline(always)]
pub fn cross3<L: Lanes>(a: &[L; 3], b: &[L; 3]) -> [L; 3] {
    [a[1].mul(b[2]).sub(b[1].mul(a[2])), a[2].mul(b[0]).sub(b[2].mul(a[0])), a[0].mul(b[1]).sub(b[0].mul(a[1]))]
}

/// `v` in every lane.
#[inline(always)]
pub fn splat3<L: Lanes>(v: Vec3) -> [L; 3] {
    [L::splat(v.x), L::splat(v.y), L::splat(v.z)]
}

/// `a - b` lane by lane.
#[inline(always)]
pub fn sub3<L: Lanes>(a: &[L; 3], b: &[L; 3]) -> [L; 3] {
    [a[0].sub(b[0]), a[1].sub(b[1]), a[2].sub(b[2])]
}

/// Origins and directions in eight lanes: a ray broadcast to all of them, what a single ray's
/// walk computes with, handed to the leaves it visits (so that they need no broadcasts of their
/// own); or a packet's eight rays, one per lane, what a packet's walk computes with.
#[derive(Clone, Copy)]
pub struct Ray8<L> {
    pub o: [L; 3],
    pub d: [L; 3],
}

impl<L: Lanes> Ray8<L> {
    #[inline(always)]
    pub fn new(o: Vec3, d: Vec3) -> Self {
        Ray8 { o: splat3(o), d: splat3(d) }
    }

    /// The rays of packet `p`, lane by lane.
    #[inline(always)]
    pub fn of_packet(p: &RayPacket) -> Self {
        // (No closures: in the AVX2 build they would be functions compiled without AVX.)
        let [ox, oy, oz] = p.o.0;
        let [dx, dy, dz] = p.d.0;
        Ray8 {
            o: [L::join(ox.0, ox.1), L::join(oy.0, oy.1), L::join(oz.0, oz.1)],
            d: [L::join(dx.0, dx.1), L::join(dy.0, dy.1), L::join(dz.0, dz.1)],
        }
    }
}

impl Lanes for F8 {
    type Mask = M8;
    #[inline(always)]
    fn splat(v: f32) -> Self {
        F8::splat(v)
    }
    #[inline(always)]
    fn load(a: &[f32; 8]) -> Self {
        F8(Vec4::new(a[0], a[1], a[2], a[3]), Vec4::new(a[4], a[5], a[6], a[7]))
    }
    #[inline(always)]
    fn join(lo: Vec4, hi: Vec4) -> Self {
        F8(lo, hi)
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        self + o
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        self - o
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        self * o
    }
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        self / o
    }
    #[inline(always)]
    fn mul_sub(self, m: Self, c: Self) -> Self {
        self * m - c
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        F8::min(self, o)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        F8::max(self, o)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        F8::abs(self)
    }
    #[inline(always)]
    fn le(self, o: Self) -> M8 {
        F8::le(self, o)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> M8 {
        F8::lt(self, o)
    }
    #[inline(always)]
    fn ge(self, o: Self) -> M8 {
        F8::ge(self, o)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> M8 {
        F8::gt(self, o)
    }
    #[inline(always)]
    fn ne(self, o: Self) -> M8 {
        F8::ne(self, o)
    }
    #[inline(always)]
    fn max_bits(self, o: Self) -> Self {
        let gt = self.gt_bits(o);
        F8::select(gt, self, o)
    }
    #[inline(always)]
    fn min_bits(self, o: Self) -> Self {
        let gt = self.gt_bits(o);
        F8::select(gt, o, self)
    }
    #[inline(always)]
    fn gt_bits(self, o: Self) -> M8 {
        // Lane by lane: this build runs only where the CPU lacks AVX2.
        let (a, b) = (self.to_array(), o.to_array());
        let greater = |i: usize| (a[i].to_bits() as i32 > b[i].to_bits() as i32) as u32;
        M8::from_bits((0..8).map(|i| greater(i) << i).sum())
    }
    #[inline(always)]
    fn low(self) -> Vec4 {
        self.0
    }
    #[inline(always)]
    fn bits(m: M8) -> u32 {
        m.bits()
    }
    #[inline(always)]
    fn to_array(self) -> [f32; 8] {
        F8::to_array(self)
    }
    #[inline(always)]
    fn from_array(a: [f32; 8]) -> Self {
        F8::from_array(a)
    }
    #[inline(always)]
    fn blend(bits: u32, a: Self, b: Self) -> Self {
        F8::select(M8::from_bits(bits), a, b)
    }
}

#[cfg(target_arch = "x86_64")]
pub(crate) use avx::Avx8;

#[cfg(target_arch = "x86_64")]
mod avx {
    use super::Lanes;
    use glam::Vec4;
    use std::arch::x86_64::*;
    use std::ops::BitAnd;

    /// Eight lanes in one AVX register. Only the AVX2 traversal of [`crate::accel::bvh::Bvh`]
    /// and the AVX2 packet queries of [`crate::scene::Scene`] (and bench-rays' packets) make
    /// these (inside a function compiled for AVX2 and FMA and called only where the CPU
    /// has both),
    /// and the type is not visible outside the crate: every method below is inlined there,
    /// which is what makes its intrinsics sound to call.
    #[derive(Clone, Copy)]
    pub struct Avx8(__m256);

    /// A mask of [`Avx8`] lanes (all ones or all zeros per lane).
    #[derive(Clone, Copy)]
    pub struct Avx8Mask(__m256);

    impl BitAnd for Avx8Mask {
        type Output = Avx8Mask;
        #[inline(always)]
        fn bitand(self, o: Avx8Mask) -> Avx8Mask {
            // SAFETY (here and below): an `Avx8` or `Avx8Mask` exists only inside the AVX2 builds
            // (see the type), so the CPU has AVX2 and FMA.
            Avx8Mask(unsafe { _mm256_and_ps(self.0, o.0) })
        }
    }

    macro_rules! binary {
        ($($f:ident => $op:ident),*) => {$(
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                Avx8(unsafe { $op(self.0, o.0) })
            }
        )*};
    }
    macro_rules! compare {
        ($($f:ident => $pred:ident),*) => {$(
            #[inline(always)]
            fn $f(self, o: Self) -> Avx8Mask {
                Avx8Mask(unsafe { _mm256_cmp_ps::<$pred>(self.0, o.0) })
            }
        )*};
    }

    impl Lanes for Avx8 {
        type Mask = Avx8Mask;
        #[inline(always)]
        fn splat(v: f32) -> Self {
            Avx8(unsafe { _mm256_set1_ps(v) })
        }
        #[inline(always)]
        fn load(a: &[f32; 8]) -> Self {
            // SAFETY: as above; `a` holds the eight floats read.
            Avx8(unsafe { _mm256_loadu_ps(a.as_ptr()) })
        }
        #[inline(always)]
        fn join(lo: Vec4, hi: Vec4) -> Self {
            Avx8(unsafe { _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(lo.into()), hi.into()) })
        }
        // `minps`/`maxps` return their second operand when either is NaN, as SSE's (and so
        // glam's) do; the comparisons are the same predicates as SSE's `cmpps`.
        binary!(add => _mm256_add_ps, sub => _mm256_sub_ps, mul => _mm256_mul_ps, div => _mm256_div_ps,
                min => _mm256_min_ps, max => _mm256_max_ps);
        compare!(le => _CMP_LE_OS, lt => _CMP_LT_OS, ge => _CMP_GE_OS, gt => _CMP_GT_OS, ne => _CMP_NEQ_UQ);
        #[inline(always)]
        fn mul_sub(self, m: Self, c: Self) -> Self {
            // Fused: the one method whose bits differ from `F8`'s.
            Avx8(unsafe { _mm256_fmsub_ps(self.0, m.0, c.0) })
        }
        #[inline(always)]
        fn abs(self) -> Self {
            Avx8(unsafe { _mm256_andnot_ps(_mm256_set1_ps(-0.0), self.0) })
        }
        #[inline(always)]
        fn max_bits(self, o: Self) -> Self {
            Avx8(unsafe {
                _mm256_castsi256_ps(_mm256_max_epi32(_mm256_castps_si256(self.0), _mm256_castps_si256(o.0)))
            })
        }
        #[inline(always)]
        fn min_bits(self, o: Self) -> Self {
            Avx8(unsafe {
                _mm256_castsi256_ps(_mm256_min_epi32(_mm256_castps_si256(self.0), _mm256_castps_si256(o.0)))
            })
        }
        #[inline(always)]
        fn gt_bits(self, o: Self) -> Avx8Mask {
            Avx8Mask(unsafe {
                _mm256_castsi256_ps(_mm256_cmpgt_epi32(_mm256_castps_si256(self.0), _mm256_castps_si256(o.0)))
            })
        }
        #[inline(always)]
        fn low(self) -> Vec4 {
            Vec4::from(unsafe { _mm256_castps256_ps128(self.0) })
        }
        #[inline(always)]
        fn bits(m: Avx8Mask) -> u32 {
            unsafe { _mm256_movemask_ps(m.0) as u32 }
        }
        #[inline(always)]
        fn to_array(self) -> [f32; 8] {
            let mut a = [0.0; 8];
            // SAFETY: as above; `a` has room for the eight floats written.
            unsafe { _mm256_storeu_ps(a.as_mut_ptr(), self.0) };
            a
        }
        #[inline(always)]
        fn from_array(a: [f32; 8]) -> Self {
            // SAFETY: as above; `a` holds the eight floats read.
            Avx8(unsafe { _mm256_loadu_ps(a.as_ptr()) })
        }
        #[inline(always)]
        fn blend(bits: u32, a: Self, b: Self) -> Self {
            Avx8(unsafe {
                // Lane `i` all ones where bit `i` is set: the bits against each lane's own one.
                let lane_bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
                let set = _mm256_and_si256(_mm256_set1_epi32(bits as i32), lane_bit);
                let mask = _mm256_castsi256_ps(_mm256_cmpeq_epi32(set, lane_bit));
                _mm256_blendv_ps(b.0, a.0, mask)
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Floats of every kind the slab test meets: signed zeros, infinities, tiny and huge.
    fn samples() -> Vec<f32> {
        let mut v = vec![0.0, -0.0, 1.0, -1.0, 0.5, -2.5, 1e-30, -1e-30, 3e38, -3e38, f32::INFINITY, -f32::INFINITY];
        let mut x = 0x9e37_79b9u32;
        for _ in 0..52 {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            v.push((x as f32 / u32::MAX as f32 - 0.5) * 200.0);
        }
        v
    }

    #[test]
    fn integer_min_max_agree_with_floats_where_the_slab_test_relies_on_them() {
        let s = samples();
        for &a in &s {
            for &b in &s {
                let (fa, fb) = (F8::splat(a), F8::splat(b));
                let max = fa.max_bits(fb).to_array()[0];
                let min = fa.min_bits(fb).to_array()[0];
                let gt = F8::bits(fa.gt_bits(fb)) != 0;
                if a >= 0.0 && b >= 0.0 && !(a == 0.0 && b == 0.0) {
                    assert_eq!((max, min, gt), (a.max(b), a.min(b), a > b), "{a} {b}");
                }
                if a.is_sign_positive() || b.is_sign_positive() {
                    assert!(max >= 0.0 && max == a.max(b), "max {a} {b}: {max}");
                } else {
                    assert!(max < 0.0 || max == 0.0 && max.is_sign_negative(), "max {a} {b}: {max}");
                }
                if a < 0.0 || b < 0.0 || a.is_sign_negative() || b.is_sign_negative() {
                    assert!(min.is_sign_negative(), "min {a} {b}: {min}");
                }
            }
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_avx_lanes_give_the_baseline_bits_but_fuse_mul_sub() {
        use std::arch::is_x86_feature_detected as has;
        if !has!("avx2") || !has!("fma") {
            eprintln!("skipped: this CPU has no AVX2 and FMA");
            return;
        }
        #[target_feature(enable = "avx2,fma")]
        fn check(s: &[f32]) {
            for w in s.windows(24) {
                let lanes = |k: usize| <[f32; 8]>::try_from(&w[8 * k..8 * k + 8]).unwrap();
                let (a, b, c) = (lanes(0), lanes(1), lanes(2));
                let (fa, fb) = (F8::load(&a), F8::load(&b));
                let (va, vb) = (Avx8::load(&a), Avx8::load(&b));
                // (NaNs as one: which NaN a library's fused multiply-add returns is its own.)
                let bits = |x: [f32; 8]| x.map(|v| if v.is_nan() { u32::MAX } else { v.to_bits() });
                // The fused multiply-subtract is the exact one of every lane, and F8's the
                // product rounded, then the difference.
                let fused: [f32; 8] = std::array::from_fn(|i| a[i].mul_add(b[i], -c[i]));
                let twice: [f32; 8] = std::array::from_fn(|i| a[i] * b[i] - c[i]);
                assert_eq!(bits(va.mul_sub(vb, Avx8::load(&c)).to_array()), bits(fused));
                assert_eq!(bits(fa.mul_sub(fb, F8::load(&c)).to_array()), bits(twice));
                assert_eq!(bits(fa.max_bits(fb).to_array()), bits(va.max_bits(vb).to_array()));
                assert_eq!(bits(fa.min_bits(fb).to_array()), bits(va.min_bits(vb).to_array()));
                assert_eq!(F8::bits(fa.gt_bits(fb)), Avx8::bits(va.gt_bits(vb)));
                assert_eq!(fa.low().to_array().map(f32::to_bits), va.low().to_array().map(f32::to_bits));
                assert_eq!(bits(Avx8::from_array(a).to_array()), bits(a));
                for m in [0u32, 0b1010_0110, 0b0101_1001, 0xff] {
                    let blend: [f32; 8] = std::array::from_fn(|i| if m >> i & 1 == 1 { a[i] } else { b[i] });
                    assert_eq!(bits(F8::blend(m, fa, fb).to_array()), bits(blend));
                    assert_eq!(bits(Avx8::blend(m, va, vb).to_array()), bits(blend));
                }
            }
        }
        // SAFETY: the CPU has AVX2 and FMA.
        unsafe { check(&samples()) };
    }
}
