//! Which camera sample a ray belongs to: the source of the 2D samples its bounces draw (lights,
//! glossy lobes, hemisphere directions), for one ray ([`SampleCtx`]) or the eight lanes of a
//! packet ([`LaneCtx`]). Both draw the same numbers for the same sample.

use crate::geometry::packet::LANES;
use crate::sampling::{Dim, Sampler};
use glam::Vec2;

/// Which camera sample a ray belongs to.
#[derive(Debug, Clone, Copy)]
pub struct SampleCtx<'a> {
    pub sampler: &'a Sampler,
    /// The pixel's [`Sampler::pixel_key`].
    pub pixel_key: u32,
    pub index: u32,
}

impl SampleCtx<'_> {
    /// The 2D sample of `event` at bounce `depth`; the centre of the square for a lone sample,
    /// so that one sample per pixel renders exactly what a pinhole tracer without sampling does.
    #[inline]
    pub fn get(&self, depth: u32, event: u32) -> Vec2 {
        if self.sampler.spp == 1 {
            Vec2::splat(0.5)
        } else {
            self.sampler.get_2d_keyed(self.pixel_key, self.index, Dim::bounce(depth, event))
        }
    }

    /// The 2D sample of `event` at bounce `depth`, drawn from the sampler even for a lone sample
    /// (for integrators that must not aim every pixel's bounce the same way).
    #[inline]
    pub fn get_random(&self, depth: u32, event: u32) -> Vec2 {
        self.sampler.get_2d_keyed(self.pixel_key, self.index, Dim::bounce(depth, event))
    }

    /// [`SampleCtx::get_random`] when `random`, else [`SampleCtx::get`].
    #[inline]
    pub fn get_or_random(&self, depth: u32, event: u32, random: bool) -> Vec2 {
        if self.sampler.spp == 1 && !random {
            Vec2::splat(0.5)
        } else {
            self.sampler.get_2d_keyed(self.pixel_key, self.index, Dim::bounce(depth, event))
        }
    }
}

/// Which camera samples the eight lanes of a packet are: a [`SampleCtx`] per lane, as arrays.
#[derive(Debug, Clone, Copy)]
pub struct LaneCtx<'a> {
    pub sampler: &'a Sampler,
    pub pixel_key: [u32; LANES],
    pub index: [u32; LANES],
    /// Whether every lane belongs to one pixel (has the same `pixel_key`).
    pub one_pixel: bool,
}

impl<'a> LaneCtx<'a> {
    /// Eight lanes of `pixel_key`, samples `first..first + 8`.
    pub fn pixel(sampler: &'a Sampler, pixel_key: u32, first: u32) -> Self {
        let index = std::array::from_fn(|i| first + i as u32);
        LaneCtx { sampler, pixel_key: [pixel_key; LANES], index, one_pixel: true }
    }

    /// Lane `i` on its own.
    #[inline(always)]
    pub fn lane(&self, i: usize) -> SampleCtx<'a> {
        SampleCtx { sampler: self.sampler, pixel_key: self.pixel_key[i], index: self.index[i] }
    }

    /// The 2D samples of dimension `dim` of the eight lanes: [`Sampler::get_2d_keyed`] of each,
    /// drawn together.
    #[inline(always)]
    pub fn draw(&self, dim: u32) -> [Vec2; LANES] {
        if self.one_pixel {
            self.sampler.get_2d_pixel_lanes(self.pixel_key[0], &self.index, dim)
        } else {
            self.sampler.get_2d_lanes(&self.pixel_key, &self.index, dim)
        }
    }

    /// [`SampleCtx::get`] for the eight lanes at once.
    #[inline]
    pub fn get(&self, depth: u32, event: u32) -> [Vec2; LANES] {
        self.get_or_random(depth, event, false)
    }

    /// [`SampleCtx::get_or_random`] for the eight lanes at once.
    #[inline]
    pub fn get_or_random(&self, depth: u32, event: u32, random: bool) -> [Vec2; LANES] {
        if self.sampler.spp == 1 && !random {
            return [Vec2::splat(0.5); LANES];
        }
        self.draw(Dim::bounce(depth, event))
    }
}
