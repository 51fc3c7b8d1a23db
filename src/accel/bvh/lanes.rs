//! The arithmetic of a single ray's node test, eight children at a time, in two builds: [`F8`]
//! (two SSE registers, the baseline of every x86_64 and what other targets get) and [`Avx8`]
//! (one AVX register, for the AVX2 build of the traversal). Both run the same IEEE operations
//! in the same order, so both enter exactly the same boxes.

use super::WIDTH;
use crate::geometry::packet::F8;
use glam::Vec4;

/// Eight `f32` lanes as the node test needs them.
pub(super) trait Lanes: Copy {
    fn splat(v: f32) -> Self;
    /// One row of a node's boxes.
    fn load(row: &[f32; WIDTH]) -> Self;
    fn sub(self, o: Self) -> Self;
    fn mul(self, o: Self) -> Self;
    fn min(self, o: Self) -> Self;
    fn max(self, o: Self) -> Self;
    /// Bit `i` set where lane `i` of `self` is at most that of `o` (false for NaN).
    fn le_bits(self, o: Self) -> u32;
    fn to_array(self) -> [f32; WIDTH];
}

impl Lanes for F8 {
    #[inline(always)]
    fn splat(v: f32) -> Self {
        F8::splat(v)
    }
    #[inline(always)]
    fn load(a: &[f32; WIDTH]) -> Self {
        F8(Vec4::new(a[0], a[1], a[2], a[3]), Vec4::new(a[4], a[5], a[6], a[7]))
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
    fn min(self, o: Self) -> Self {
        F8::min(self, o)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        F8::max(self, o)
    }
    #[inline(always)]
    fn le_bits(self, o: Self) -> u32 {
        self.le(o).bits()
    }
    #[inline(always)]
    fn to_array(self) -> [f32; WIDTH] {
        F8::to_array(self)
    }
}

/// Eight lanes in one AVX register. Only [`super::Bvh`]'s AVX2 traversal makes these (inside a
/// function compiled for AVX2 and called only where the CPU has it): every method below is
/// inlined there, which is what makes its intrinsics sound to call.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
pub(super) struct Avx8(std::arch::x86_64::__m256);

#[cfg(target_arch = "x86_64")]
impl Lanes for Avx8 {
    // SAFETY (every method): an `Avx8` exists only inside the AVX2 traversal (see the type), so
    // the CPU has AVX.
    #[inline(always)]
    fn splat(v: f32) -> Self {
        Avx8(unsafe { std::arch::x86_64::_mm256_set1_ps(v) })
    }
    #[inline(always)]
    fn load(a: &[f32; WIDTH]) -> Self {
        // SAFETY: as above; `a` holds the eight floats read.
        Avx8(unsafe { std::arch::x86_64::_mm256_loadu_ps(a.as_ptr()) })
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Avx8(unsafe { std::arch::x86_64::_mm256_sub_ps(self.0, o.0) })
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        Avx8(unsafe { std::arch::x86_64::_mm256_mul_ps(self.0, o.0) })
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        // `minps`/`maxps` return their second operand when either is NaN, as SSE's (and so
        // glam's) do.
        Avx8(unsafe { std::arch::x86_64::_mm256_min_ps(self.0, o.0) })
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        Avx8(unsafe { std::arch::x86_64::_mm256_max_ps(self.0, o.0) })
    }
    #[inline(always)]
    fn le_bits(self, o: Self) -> u32 {
        use std::arch::x86_64::{_CMP_LE_OQ, _mm256_cmp_ps, _mm256_movemask_ps};
        unsafe { _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(self.0, o.0)) as u32 }
    }
    #[inline(always)]
    fn to_array(self) -> [f32; WIDTH] {
        let mut a = [0.0; WIDTH];
        // SAFETY: as above; `a` has room for the eight floats written.
        unsafe { std::arch::x86_64::_mm256_storeu_ps(a.as_mut_ptr(), self.0) };
        a
    }
}
