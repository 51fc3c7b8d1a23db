//! Rendering one camera of a scene into a film, tiles in parallel on the current rayon pool.
//!
//! Every sample depends only on the scene, its pixel, its index and the seed, and tiles are
//! summed in a fixed order, so the image is the same whatever the number of threads or the order
//! tiles finish in. One sample per pixel goes through the pixel centre (the course's HW1 and HW2
//! model); more are placed by the sampler and reconstructed with the pixel filter.
//!
//! Within a tile, samples are queued in pixel then sample order and traced eight at a time
//! ([`whitted::camera_packet`]): a pixel's samples, or at one sample per pixel eight neighbouring
//! pixels, travel through the scene together. A packet gives each sample exactly what tracing it
//! alone gives, so the image does not depend on how samples are grouped either.

use crate::camera::Camera;
use crate::geometry::packet::LANES;
use crate::image::{RgbImage, to_u8};
use crate::integrator::whitted::{Options, SampleCtx};
use crate::integrator::{RayStats, whitted};
use crate::sampling::filter::Filter;
use crate::sampling::{Dim, Sampler, SamplerKind};
use crate::scene::Scene;
use glam::{Vec2, Vec3, Vec4};
use rayon::prelude::*;

/// Edge of a square tile in pixels.
pub const TILE: u32 = 32;

/// Linear radiance per pixel, row-major from the top.
#[derive(Debug, Clone, PartialEq)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<Vec3>,
}

/// How linear values become 8-bit levels (after clamping to [0, 255]; no gamma for HW1-HW3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Quantize {
    /// Drop the fraction. The course's HW1 reference images match this best: measured over all
    /// 18 HW1 references, truncation scores 0.3 to 15 dB higher than rounding on every one.
    #[default]
    Truncate,
    /// Round to the nearest level, as the assignment texts describe.
    Round,
}

impl Quantize {
    #[inline]
    pub fn apply(self, v: f32) -> u8 {
        match self {
            Quantize::Round => to_u8(v),
            // `as` saturates and maps NaN to 0.
            Quantize::Truncate => v.clamp(0.0, 255.0) as u8,
        }
    }
}

impl Film {
    /// 8 bits per channel, clamped to [0, 255].
    pub fn to_rgb8(&self, q: Quantize) -> RgbImage {
        let mut img = RgbImage::new(self.width, self.height);
        for (out, p) in img.data.chunks_exact_mut(3).zip(&self.pixels) {
            out.copy_from_slice(&[q.apply(p.x), q.apply(p.y), q.apply(p.z)]);
        }
        img
    }
}

/// Everything about a render that is not in the scene file.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RenderOptions {
    pub integrator: Options,
    pub sampler: SamplerKind,
    /// Samples per pixel instead of the camera's `NumSamples`.
    pub spp: Option<u32>,
    pub seed: u32,
    pub filter: Filter,
}

/// Renders camera `camera` of `scene` with default sampling and the integrator's options.
pub fn render(scene: &Scene, camera: usize, opts: &Options, progress: &(dyn Fn(u64) + Sync)) -> (Film, RayStats) {
    render_with(scene, camera, &RenderOptions { integrator: *opts, ..Default::default() }, progress)
}

/// Renders camera `camera` of `scene`. `progress(pixels)` is called as tiles finish, from any thread.
///
/// Each tile accumulates `sum(w * L)` and `sum(w)` over the samples of its pixels into a buffer
/// that reaches the filter radius beyond the tile; buffers are added into the film in tile order,
/// so the sums, and the image, do not depend on which thread rendered what.
pub fn render_with(
    scene: &Scene,
    camera: usize,
    opts: &RenderOptions,
    progress: &(dyn Fn(u64) + Sync),
) -> (Film, RayStats) {
    let cam = &scene.cameras[camera];
    let (w, h) = (cam.width, cam.height);
    let spp = opts.spp.unwrap_or(cam.samples).max(1);
    let sampler = Sampler::new(opts.sampler, spp, opts.seed);
    let filter = opts.filter;
    // How far beyond its own pixel a sample can reach.
    let margin = (filter.radius() - 0.5).max(0.0).ceil() as i64;
    // The default box filter adds each sample, with weight 1, to its own pixel only.
    let own_pixel_box = matches!(filter, Filter::Box { radius } if radius == 0.5);
    let thin_lens = cam.aperture_size > 0.0;
    let moving = scene.objects.iter().any(|o| o.motion != Vec3::ZERO);
    let (tx, ty) = (w.div_ceil(TILE), h.div_ceil(TILE));
    let tiles: Vec<(TileBuffer, RayStats)> = (0..tx * ty)
        .into_par_iter()
        .map(|t| {
            let (x0, y0) = ((t % tx) * TILE, (t / tx) * TILE);
            let (x1, y1) = ((x0 + TILE).min(w), (y0 + TILE).min(h));
            let mut buf = TileBuffer::new(
                x0 as i64 - margin,
                y0 as i64 - margin,
                x1 - x0 + 2 * margin as u32,
                y1 - y0 + 2 * margin as u32,
            );
            let mut stats = RayStats::default();
            // Camera samples go in packets of eight, in pixel then sample order: a pixel's
            // samples (or, at one sample per pixel, neighbouring pixels) travel together.
            let mut batch = Batch::new(&sampler, thin_lens, moving);
            let mut add = |xy, pos, c| add_sample(&mut buf, xy, pos, c, own_pixel_box, &filter, margin);
            for y in y0..y1 {
                for x in x0..x1 {
                    let pixel_key = sampler.pixel_key(y * w + x);
                    for s in 0..spp {
                        batch.push(SampleCtx { sampler: &sampler, pixel_key, index: s }, (x, y));
                        if batch.len == LANES {
                            batch.flush(scene, cam, &opts.integrator, &mut stats, &mut add);
                        }
                    }
                }
            }
            batch.flush(scene, cam, &opts.integrator, &mut stats, &mut add);
            progress(((x1 - x0) * (y1 - y0)) as u64);
            (buf, stats)
        })
        .collect();
    let mut sum = vec![Vec4::ZERO; (w * h) as usize];
    let mut stats = RayStats::default();
    for (buf, s) in &tiles {
        buf.add_into(&mut sum, w, h);
        stats.merge(s);
    }
    let pixels = sum.iter().map(|v| if v.w > 0.0 { v.truncate() / v.w } else { Vec3::ZERO }).collect();
    (Film { width: w, height: h, pixels }, stats)
}

/// Camera samples waiting to be traced as one packet.
struct Batch<'a> {
    sampler: &'a Sampler,
    /// Whether the camera has a lens and the scene moves: only then are lens and time drawn.
    thin_lens: bool,
    moving: bool,
    len: usize,
    ctx: [SampleCtx<'a>; LANES],
    pixel: [(u32, u32); LANES],
}

impl<'a> Batch<'a> {
    fn new(sampler: &'a Sampler, thin_lens: bool, moving: bool) -> Self {
        let ctx = SampleCtx { sampler, pixel_key: 0, index: 0 };
        Batch { sampler, thin_lens, moving, len: 0, ctx: [ctx; LANES], pixel: [(0, 0); LANES] }
    }

    fn push(&mut self, ctx: SampleCtx<'a>, pixel: (u32, u32)) {
        (self.ctx[self.len], self.pixel[self.len]) = (ctx, pixel);
        self.len += 1;
    }

    /// Where on the film, the lens and in the shutter interval each waiting sample looks. One
    /// sample per pixel goes through the pixel centre; more are placed by the sampler, drawing
    /// only the dimensions the scene uses.
    fn positions(&self) -> ([Vec2; LANES], [Vec2; LANES], [f32; LANES]) {
        let pixel = self.pixel.map(|(x, y)| Vec2::new(x as f32, y as f32));
        let centre = Vec2::splat(0.5);
        if self.sampler.spp == 1 {
            return (pixel.map(|p| p + centre), [centre; LANES], [0.0; LANES]);
        }
        let draw = |dim| whitted::draw_lanes(&self.ctx, dim);
        let p = draw(Dim::PIXEL);
        let film = std::array::from_fn(|i| pixel[i] + p[i]);
        let lens = if self.thin_lens { draw(Dim::LENS) } else { [centre; LANES] };
        let time = if self.moving { draw(Dim::TIME).map(|t| t.x) } else { [0.0; LANES] };
        (film, lens, time)
    }

    /// Traces the waiting samples and hands each, in the order they came, to `add(pixel,
    /// film position, radiance)`; non-finite radiance is counted and zeroed.
    fn flush(
        &mut self,
        scene: &Scene,
        cam: &Camera,
        opts: &Options,
        stats: &mut RayStats,
        add: &mut impl FnMut((u32, u32), Vec2, Vec3),
    ) {
        let n = std::mem::take(&mut self.len);
        if n == 0 {
            return;
        }
        let (film, lens, time) = self.positions();
        let packet = cam.ray_packet(&film, &lens, &time, (1 << n) - 1);
        let colours = whitted::camera_packet(scene, &packet, opts, &self.ctx, stats);
        for (i, mut c) in colours.into_iter().enumerate().take(n) {
            if !c.is_finite() {
                stats.bad_samples += 1;
                c = Vec3::ZERO;
            }
            add(self.pixel[i], film[i], c);
        }
    }
}

/// Adds one sample to the tile: to its own pixel with weight 1 for the default box filter,
/// else splatted with the filter's weights.
#[inline]
fn add_sample(
    buf: &mut TileBuffer,
    (x, y): (u32, u32),
    film_pos: Vec2,
    c: Vec3,
    own_pixel_box: bool,
    filter: &Filter,
    margin: i64,
) {
    if own_pixel_box { buf.add(x, y, c) } else { buf.splat(film_pos, c, filter, margin) }
}

/// Filter-weighted sums over a window of pixels: `xyz` = sum of `w * L`, `w` = sum of `w`.
struct TileBuffer {
    x0: i64,
    y0: i64,
    width: u32,
    height: u32,
    sums: Vec<Vec4>,
}

impl TileBuffer {
    fn new(x0: i64, y0: i64, width: u32, height: u32) -> Self {
        TileBuffer { x0, y0, width, height, sums: vec![Vec4::ZERO; (width * height) as usize] }
    }

    /// Adds a sample of weight 1 to image pixel `(x, y)`, which must lie in the window.
    #[inline]
    fn add(&mut self, x: u32, y: u32, c: Vec3) {
        let (bx, by) = ((x as i64 - self.x0) as u32, (y as i64 - self.y0) as u32);
        self.sums[(by * self.width + bx) as usize] += c.extend(1.0);
    }

    /// Adds a sample at image position `p` to every pixel whose centre is within the filter.
    #[inline]
    fn splat(&mut self, p: Vec2, c: Vec3, filter: &Filter, margin: i64) {
        let (px, py) = (p.x.floor() as i64, p.y.floor() as i64);
        for y in py - margin..=py + margin {
            for x in px - margin..=px + margin {
                let wgt = filter.eval(p.x - (x as f32 + 0.5), p.y - (y as f32 + 0.5));
                if wgt == 0.0 {
                    continue;
                }
                let (bx, by) = (x - self.x0, y - self.y0);
                if bx >= 0 && by >= 0 && (bx as u32) < self.width && (by as u32) < self.height {
                    self.sums[(by as u32 * self.width + bx as u32) as usize] += (c * wgt).extend(wgt);
                }
            }
        }
    }

    /// Adds this window into the film's sums (parts outside the image are dropped).
    fn add_into(&self, sums: &mut [Vec4], w: u32, h: u32) {
        for by in 0..self.height {
            let y = self.y0 + by as i64;
            if y < 0 || y >= h as i64 {
                continue;
            }
            for bx in 0..self.width {
                let x = self.x0 + bx as i64;
                if x < 0 || x >= w as i64 {
                    continue;
                }
                sums[(y as u32 * w + x as u32) as usize] += self.sums[(by * self.width + bx) as usize];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantization_clamps_and_truncates_or_rounds() {
        let t = Quantize::Truncate;
        assert_eq!(
            [t.apply(-1.0), t.apply(0.99), t.apply(254.9), t.apply(1e9), t.apply(f32::NAN)],
            [0, 0, 254, 255, 0]
        );
        let r = Quantize::Round;
        assert_eq!([r.apply(-1.0), r.apply(0.5), r.apply(254.4), r.apply(254.6), r.apply(1e9)], [0, 1, 254, 255, 255]);
    }
}
