//! Rendering one camera of a scene into a film, tiles in parallel on the current rayon pool.
//!
//! Every sample depends only on the scene, its pixel, its index and the seed, and tiles are
//! summed in a fixed order, so the image is the same whatever the number of threads or the order
//! tiles finish in. One sample per pixel goes through the pixel centre (the course's HW1 and HW2
//! model); more are placed by the sampler and reconstructed with the pixel filter.
//!
//! Within a tile, samples are queued in pixel then sample order and traced eight at a time
//! ([`Integrator::camera_packet`]): a pixel's samples, or at one sample per pixel eight neighbouring
//! pixels, travel through the scene together. A packet gives each sample exactly what tracing it
//! alone gives, with one exception: where a ray meets two primitives at exactly the same
//! distance (on a shared edge), it keeps the one its traversal reached first, and a packet may
//! reach the other one first (one pixel of cornellbox_boxes_dynamic at 4 spp).

use crate::camera::Camera;
use crate::geometry::packet::{F8, LANES, RayPacket, V8};
use crate::integrator::{Integrator, LaneCtx, Options, PathParams, RayStats};
use crate::sampling::filter::Filter;
use crate::sampling::{Dim, Sampler, SamplerKind};
use crate::scene::Scene;
use crate::texture::RayCone;
use glam::{Vec2, Vec3, Vec4};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

pub use crate::film::{Film, Quantize};
pub use crate::region::Region;

/// Edge of a square tile in pixels.
pub const TILE: u32 = 32;

/// Everything about a render that is not in the scene file.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RenderOptions {
    /// What every integrator's tracing honours (back-face culling).
    pub trace: Options,
    /// The integrator of every camera instead of each camera's own.
    pub integrator: Option<Integrator>,
    /// The path tracer's options for every path-traced camera instead of each camera's own.
    pub path_params: Option<PathParams>,
    pub sampler: SamplerKind,
    /// Samples per pixel instead of the camera's `NumSamples`.
    pub spp: Option<u32>,
    pub seed: u32,
    pub filter: Filter,
}

impl RenderOptions {
    /// What renders camera `cam`: the options' integrator, else the camera's own. A path tracer
    /// takes the options' path parameters, else the camera's own when it is a path-traced camera
    /// (a path tracer asked for a ray-traced camera keeps its recommended parameters).
    pub fn integrator_of(&self, cam: &Camera) -> Integrator {
        match (self.integrator.unwrap_or(cam.integrator), self.path_params, cam.integrator) {
            (Integrator::Path(_), Some(p), _) => Integrator::Path(p),
            (Integrator::Path(_), None, Integrator::Path(own)) => Integrator::Path(own),
            (i, _, _) => i,
        }
    }
}

/// Renders camera `camera` of `scene` with default sampling and the given tracing options.
pub fn render(scene: &Scene, camera: usize, opts: &Options, progress: &(dyn Fn(u64) + Sync)) -> (Film, RayStats) {
    render_with(scene, camera, &RenderOptions { trace: *opts, ..Default::default() }, progress)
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
    render_region(scene, camera, opts, Region::full(cam.width, cam.height), progress)
}

/// Renders the pixels of `region` of camera `camera`: a film of the region's size whose pixels
/// are those of [`render_with`]'s film there, bit for bit. Only the tiles whose samples reach the
/// region (the filter radius beyond it) are rendered, and their buffers are added in the same
/// tile order, so every pixel's sums are made of the same terms in the same order. This is how a
/// frame is split among machines: render its parts anywhere and put them together.
///
/// # Panics
/// If `region` is empty or not inside the camera's image.
pub fn render_region(
    scene: &Scene,
    camera: usize,
    opts: &RenderOptions,
    region: Region,
    progress: &(dyn Fn(u64) + Sync),
) -> (Film, RayStats) {
    let cam = &scene.cameras[camera];
    let (w, h) = (cam.width, cam.height);
    assert!(region.is_within(w, h), "{region:?} is not inside the {w}x{h} image");
    let spp = opts.spp.unwrap_or(cam.samples).max(1);
    let sampler = Sampler::new(opts.sampler, spp, opts.seed);
    let job = TileJob::new(scene, cam, opts, &sampler);
    let reach = |(from, to): ((u32, u32), (u32, u32))| Region::reaching(from, to, job.margin, (w, h));
    let tiles: Vec<u32> = (0..w.div_ceil(TILE) * h.div_ceil(TILE))
        .filter(|&t| reach(tile_corners(t, (w, h))).overlaps(&region))
        .collect();
    let tiles: Vec<(TileBuffer, RayStats)> = tiles
        .into_par_iter()
        .map(|t| {
            let (from, to) = tile_corners(t, (w, h));
            let out = job.render(from, to);
            progress(Region { x0: from.0, y0: from.1, x1: to.0, y1: to.1 }.intersection(&region).pixels());
            out
        })
        .collect();
    let mut stats = RayStats::default();
    tiles.iter().for_each(|(_, s)| stats.merge(s));
    (resolve(tiles.iter().map(|(buf, _)| buf), region), stats)
}

/// Traces the camera rays through the pixel centres of camera `camera` (the rays a one-sample
/// render traces), eight neighbours of a row at a time, rows in parallel, and gives each packet
/// to `f`: the per-pixel values it returns, in row-major order. For outputs other than the
/// image (the auxiliary outputs of [`crate::aov`]), which need one first hit per pixel.
pub fn centre_rays<T: Send + Copy + Default>(
    scene: &Scene,
    camera: usize,
    f: &(dyn Fn(&RayPacket) -> [T; LANES] + Sync),
) -> Vec<T> {
    let cam = &scene.cameras[camera];
    let (w, h) = (cam.width, cam.height);
    let rows: Vec<Vec<T>> = (0..h)
        .into_par_iter()
        .map(|y| {
            let mut row = Vec::with_capacity(w as usize);
            for x0 in (0..w).step_by(LANES) {
                let n = (w - x0).min(LANES as u32) as usize;
                let film = std::array::from_fn(|i| Vec2::new((x0 + i as u32) as f32 + 0.5, y as f32 + 0.5));
                let packet = cam.ray_packet(&film, &[Vec2::splat(0.5); LANES], &[0.0; LANES], (1 << n) - 1);
                row.extend_from_slice(&f(&packet)[..n]);
            }
            row
        })
        .collect();
    rows.concat()
}

/// The corners of tile `t` of a `w` x `h` image (tiles in rows of `TILE` x `TILE` pixels).
fn tile_corners(t: u32, (w, h): (u32, u32)) -> ((u32, u32), (u32, u32)) {
    let tx = w.div_ceil(TILE);
    let (x0, y0) = ((t % tx) * TILE, (t / tx) * TILE);
    ((x0, y0), ((x0 + TILE).min(w), (y0 + TILE).min(h)))
}

/// The film of `region` from the buffers of the tiles that reach it, added in tile order.
fn resolve<'a>(buffers: impl Iterator<Item = &'a TileBuffer>, region: Region) -> Film {
    let (w, h) = (region.width(), region.height());
    let mut sum = vec![Vec4::ZERO; (w * h) as usize];
    for buf in buffers {
        buf.add_into(&mut sum, region);
    }
    let pixels = sum.iter().map(|v| if v.w > 0.0 { v.truncate() / v.w } else { Vec3::ZERO }).collect();
    Film { width: w, height: h, pixels }
}

/// When a render may stop before all its samples: at a deadline, or when [`request_stop`] is
/// called (the binary's Ctrl-C handler). It then stops between passes, so every pixel has the
/// same number of samples.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Budget {
    /// Seconds the render may take.
    pub seconds: Option<f64>,
    /// Whether [`request_stop`] ends the render.
    pub interruptible: bool,
}

impl Budget {
    /// Whether the render of `integrator` goes in passes: with a time limit, or when
    /// interruptible and path traced (the renders long enough to want stopping; others stop with
    /// the process).
    fn progressive(&self, integrator: Integrator) -> bool {
        self.seconds.is_some() || (self.interruptible && matches!(integrator, Integrator::Path(_)))
    }
}

/// What [`render_budgeted`] rendered.
#[derive(Debug, Clone, PartialEq)]
pub struct Progressive {
    pub film: Film,
    pub stats: RayStats,
    /// Samples per pixel rendered, of those asked.
    pub samples: u32,
    pub asked: u32,
    /// Why it stopped early, if it did.
    pub stopped: Option<Stopped>,
}

/// Why a render stopped before all its samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stopped {
    TimeLimit,
    Interrupted,
}

static STOP: AtomicBool = AtomicBool::new(false);
static PROGRESSIVE: AtomicUsize = AtomicUsize::new(0);

/// Asks interruptible renders to stop after their current pass (safe from a signal handler).
pub fn request_stop() {
    STOP.store(true, Ordering::Relaxed);
}

/// How many renders are going in passes now (which a stop request would end).
pub fn progressive_renders() -> usize {
    PROGRESSIVE.load(Ordering::Relaxed)
}

/// Whether [`request_stop`] has been called.
pub fn stop_requested() -> bool {
    STOP.load(Ordering::Relaxed)
}

/// Renders camera `camera` within `budget`: without limits exactly [`render_with`]; with them in
/// passes of 1, 1, 2, 4, ... samples per pixel (each pass adds the next samples of every pixel
/// into the same sums, so a render that completes is [`render_with`]'s image), stopping before a
/// pass that the time left cannot fit (judged from the last pass) or after the pass during which
/// a stop was requested. At least one pass is always rendered. `progress` counts pixels times
/// the share of the samples each pass adds.
pub fn render_budgeted(
    scene: &Scene,
    camera: usize,
    opts: &RenderOptions,
    budget: &Budget,
    progress: &(dyn Fn(u64) + Sync),
) -> Progressive {
    let cam = &scene.cameras[camera];
    let asked = opts.spp.unwrap_or(cam.samples).max(1);
    if !budget.progressive(opts.integrator_of(cam)) {
        let (film, stats) = render_with(scene, camera, opts, progress);
        return Progressive { film, stats, samples: asked, asked, stopped: None };
    }
    PROGRESSIVE.fetch_add(1, Ordering::Relaxed);
    let start = std::time::Instant::now();
    let (w, h) = (cam.width, cam.height);
    let sampler = Sampler::new(opts.sampler, asked, opts.seed);
    let job = TileJob::new(scene, cam, opts, &sampler);
    let (tx, ty) = (w.div_ceil(TILE), h.div_ceil(TILE));
    let corners = |t: u32| tile_corners(t, (w, h));
    let mut buffers: Vec<TileBuffer> = (0..tx * ty).map(|t| job.buffer(corners(t).0, corners(t).1)).collect();
    let mut stats = RayStats::default();
    let (mut done, mut stopped) = (0u32, None);
    let (mut last_pass_s, mut last_size) = (0.0f64, 1u32);
    while done < asked {
        let size = done.max(1).min(asked - done);
        if done > 0 {
            if budget.interruptible && stop_requested() {
                stopped = Some(Stopped::Interrupted);
                break;
            }
            if let Some(limit) = budget.seconds {
                // The next pass takes about the last one's time per sample times its samples.
                let expected = last_pass_s * f64::from(size) / f64::from(last_size);
                if start.elapsed().as_secs_f64() + expected > limit {
                    stopped = Some(Stopped::TimeLimit);
                    break;
                }
            }
        }
        let pass = std::time::Instant::now();
        let range = done..done + size;
        let pass_stats: Vec<RayStats> = buffers
            .par_iter_mut()
            .enumerate()
            .map(|(t, buf)| {
                let (from, to) = corners(t as u32);
                let s = job.render_into(from, to, range.clone(), buf);
                let pixels = u64::from((to.0 - from.0) * (to.1 - from.1));
                progress(pixels * u64::from(size) / u64::from(asked));
                s
            })
            .collect();
        pass_stats.iter().for_each(|s| stats.merge(s));
        (last_pass_s, last_size) = (pass.elapsed().as_secs_f64(), size);
        done += size;
    }
    PROGRESSIVE.fetch_sub(1, Ordering::Relaxed);
    Progressive { film: resolve(buffers.iter(), Region::full(w, h)), stats, samples: done, asked, stopped }
}

/// What every tile of one render shares.
struct TileJob<'a> {
    scene: &'a Scene,
    cam: &'a Camera,
    sampler: &'a Sampler,
    integrator: Integrator,
    /// The filter samples are splatted with; `None` for the default box filter, which adds
    /// each sample with weight 1 to its own pixel only.
    splat: Option<Filter>,
    /// How far beyond its own pixel a sample can reach.
    margin: i64,
    /// Whether the camera has a lens and the scene moves: only then are lens and time drawn.
    thin_lens: bool,
    moving: bool,
    /// The options' tracing options with this camera's cone (at the render's samples a pixel).
    trace: Options,
}

impl<'a> TileJob<'a> {
    fn new(scene: &'a Scene, cam: &'a Camera, opts: &'a RenderOptions, sampler: &'a Sampler) -> Self {
        let filter = opts.filter;
        TileJob {
            scene,
            cam,
            sampler,
            integrator: opts.integrator_of(cam),
            splat: (!matches!(filter, Filter::Box { radius } if radius == 0.5)).then_some(filter),
            margin: (filter.radius() - 0.5).max(0.0).ceil() as i64,
            thin_lens: cam.aperture_size > 0.0,
            moving: scene.objects.iter().any(|o| o.motion != Vec3::ZERO),
            // Cones only where a trilinear map reads them.
            trace: Options {
                cone_spread: if scene.texture_sets.iter().any(|s| s.footprint) {
                    RayCone::camera_spread(cam.pixel_spread(), sampler.spp)
                } else {
                    0.0
                },
                ..opts.trace
            },
        }
    }

    /// Renders the pixels from `(x0, y0)` up to, not including, `(x1, y1)`: with the tile loop
    /// compiled for AVX2 where the CPU has it (see [`TileJob::render_avx2`]), else for the
    /// target's baseline.
    fn render(&self, (x0, y0): (u32, u32), (x1, y1): (u32, u32)) -> (TileBuffer, RayStats) {
        let mut buf = self.buffer((x0, y0), (x1, y1));
        let stats = self.render_into((x0, y0), (x1, y1), 0..self.sampler.spp, &mut buf);
        (buf, stats)
    }

    /// An empty buffer for the tile from `(x0, y0)` to `(x1, y1)`.
    fn buffer(&self, (x0, y0): (u32, u32), (x1, y1): (u32, u32)) -> TileBuffer {
        let margin = self.margin;
        TileBuffer::new(
            (x0 as i64 - margin, y0 as i64 - margin),
            (x1 - x0 + 2 * margin as u32, y1 - y0 + 2 * margin as u32),
            self.splat,
            margin,
        )
    }

    /// Adds samples `samples` of the tile's pixels to `buf`, in pixel then sample order (so
    /// rendering `0..a` then `a..b` into one buffer sums what `0..b` does, in the same order).
    fn render_into(
        &self,
        from: (u32, u32),
        to: (u32, u32),
        samples: std::ops::Range<u32>,
        buf: &mut TileBuffer,
    ) -> RayStats {
        #[cfg(target_arch = "x86_64")]
        if has_avx2() {
            // SAFETY: the CPU has every feature `render_avx2` is compiled for.
            return unsafe { self.render_avx2(from, to, samples, buf) };
        }
        self.render_tile(from, to, samples, buf)
    }

    /// The tile loop, and everything a camera sample runs that can be inlined into it (packet
    /// traversal, triangle tests, camera rays, sampling, direct light), compiled for AVX2:
    /// three-operand instructions and wider integer SIMD cut the instructions per sample by
    /// about 15% on the course's HW3 scenes. Floating-point results are those of the baseline
    /// build bit for bit: Rust never fuses a multiply and an add on its own, and the same IEEE
    /// operations run in the same order. (The single-ray BVH walk that secondary rays take is
    /// chosen apart from this, and its AVX2 build fuses its slab test: see `Bvh::walk_avx2`. So
    /// on a CPU without AVX2 and FMA, a pixel whose ray meets two primitives at exactly the same
    /// distance may take the other one; nothing else depends on the CPU.)
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,bmi1,bmi2,lzcnt,popcnt")]
    unsafe fn render_avx2(
        &self,
        from: (u32, u32),
        to: (u32, u32),
        samples: std::ops::Range<u32>,
        buf: &mut TileBuffer,
    ) -> RayStats {
        self.render_tile(from, to, samples, buf)
    }

    #[inline(always)]
    fn render_tile(
        &self,
        (x0, y0): (u32, u32),
        (x1, y1): (u32, u32),
        samples: std::ops::Range<u32>,
        buf: &mut TileBuffer,
    ) -> RayStats {
        let sampler = self.sampler;
        let mut stats = RayStats::default();
        // Camera samples go in packets of eight, in pixel then sample order: a pixel's samples
        // (or, at one sample per pixel, neighbouring pixels) travel together.
        let mut batch = Batch::new(sampler, self.thin_lens, self.moving);
        let (scene, cam, opts) = (self.scene, self.cam, &self.trace);
        let integrator = self.integrator;
        let w = cam.width;
        for y in y0..y1 {
            for x in x0..x1 {
                let pixel_key = sampler.pixel_key(y * w + x);
                for s in samples.clone() {
                    batch.push(pixel_key, s, (x, y));
                    if batch.len == LANES {
                        batch.flush(scene, cam, integrator, opts, &mut stats, buf);
                    }
                }
            }
        }
        batch.flush(scene, cam, integrator, opts, &mut stats, buf);
        stats
    }
}

/// Whether the CPU runs [`TileJob::render_avx2`].
#[cfg(target_arch = "x86_64")]
#[inline]
pub(crate) fn has_avx2() -> bool {
    use std::arch::is_x86_feature_detected as has;
    has!("avx2") && has!("bmi1") && has!("bmi2") && has!("lzcnt") && has!("popcnt")
}

/// Camera samples waiting to be traced as one packet.
struct Batch<'a> {
    sampler: &'a Sampler,
    /// Whether the camera has a lens and the scene moves: only then are lens and time drawn.
    thin_lens: bool,
    moving: bool,
    len: usize,
    ctx: LaneCtx<'a>,
    pixel: [(u32, u32); LANES],
}

impl<'a> Batch<'a> {
    fn new(sampler: &'a Sampler, thin_lens: bool, moving: bool) -> Self {
        Batch { sampler, thin_lens, moving, len: 0, ctx: LaneCtx::pixel(sampler, 0, 0), pixel: [(0, 0); LANES] }
    }

    /// Queues sample `index` of the pixel `pixel` (whose [`Sampler::pixel_key`] is `pixel_key`).
    #[inline(always)]
    fn push(&mut self, pixel_key: u32, index: u32, pixel: (u32, u32)) {
        let (n, ctx) = (self.len, &mut self.ctx);
        ctx.one_pixel = n == 0 || (ctx.one_pixel && pixel_key == ctx.pixel_key[0]);
        (ctx.pixel_key[n], ctx.index[n], self.pixel[n]) = (pixel_key, index, pixel);
        self.len += 1;
    }

    /// Where on the film, the lens and in the shutter interval each waiting sample looks. One
    /// sample per pixel goes through the pixel centre; more are placed by the sampler, drawing
    /// only the dimensions the scene uses.
    #[inline(always)]
    fn positions(&self) -> ([Vec2; LANES], [Vec2; LANES], [f32; LANES]) {
        let pixel = self.pixel.map(|(x, y)| Vec2::new(x as f32, y as f32));
        let centre = Vec2::splat(0.5);
        if self.sampler.spp == 1 {
            return (pixel.map(|p| p + centre), [centre; LANES], [0.0; LANES]);
        }
        let draw = |dim| self.ctx.draw(dim);
        let p = draw(Dim::PIXEL);
        let film = std::array::from_fn(|i| pixel[i] + p[i]);
        let lens = if self.thin_lens { draw(Dim::LENS) } else { [centre; LANES] };
        let time = if self.moving { draw(Dim::TIME).map(|t| t.x) } else { [0.0; LANES] };
        (film, lens, time)
    }

    /// Traces the waiting samples and adds each, in the order they came, to `buf`; non-finite
    /// radiance is counted and zeroed.
    #[inline(always)]
    fn flush(
        &mut self,
        scene: &Scene,
        cam: &Camera,
        integrator: Integrator,
        opts: &Options,
        stats: &mut RayStats,
        buf: &mut TileBuffer,
    ) {
        let n = std::mem::take(&mut self.len);
        if n == 0 {
            return;
        }
        let (film, lens, time) = self.positions();
        let packet = cam.ray_packet(&film, &lens, &time, (1 << n) - 1);
        let colours = integrator.camera_packet(scene, &packet, opts, &self.ctx, stats);
        // The colours in SoA form, and which are finite, for all lanes at once: taking each
        // `Vec3` as it came made the compiler reload its parts across the stores that wrote
        // them, a store-forwarding stall per sample.
        let colours = V8::from_lanes(&colours);
        let finite = colours.finite().bits();
        let [r, g, b] = colours.0.map(F8::to_array);
        for i in 0..n {
            let c = if finite & (1 << i) != 0 {
                Vec3::new(r[i], g[i], b[i])
            } else {
                stats.bad_samples += 1;
                Vec3::ZERO
            };
            buf.add_sample(self.pixel[i], film[i], c);
        }
    }
}

/// Filter-weighted sums over a window of pixels: `xyz` = sum of `w * L`, `w` = sum of `w`.
struct TileBuffer {
    x0: i64,
    y0: i64,
    width: u32,
    height: u32,
    sums: Vec<Vec4>,
    /// The filter samples are splatted with; `None` for the default box filter, which adds each
    /// sample with weight 1 to its own pixel only.
    filter: Option<Filter>,
    /// How far beyond its own pixel the filter reaches.
    margin: i64,
}

impl TileBuffer {
    fn new((x0, y0): (i64, i64), (width, height): (u32, u32), filter: Option<Filter>, margin: i64) -> Self {
        TileBuffer { x0, y0, width, height, sums: vec![Vec4::ZERO; (width * height) as usize], filter, margin }
    }

    /// Adds a sample of pixel `(x, y)` at image position `film_pos`: to its own pixel with
    /// weight 1 for the default box filter, else splatted with the filter's weights.
    #[inline(always)]
    fn add_sample(&mut self, (x, y): (u32, u32), film_pos: Vec2, c: Vec3) {
        match self.filter {
            None => self.add(x, y, c),
            Some(f) => self.splat(film_pos, c, &f),
        }
    }

    /// Adds a sample of weight 1 to image pixel `(x, y)`, which must lie in the window.
    #[inline]
    fn add(&mut self, x: u32, y: u32, c: Vec3) {
        let (bx, by) = ((x as i64 - self.x0) as u32, (y as i64 - self.y0) as u32);
        self.sums[(by * self.width + bx) as usize] += c.extend(1.0);
    }

    /// Adds a sample at image position `p` to every pixel whose centre is within the filter.
    #[inline]
    fn splat(&mut self, p: Vec2, c: Vec3, filter: &Filter) {
        let (px, py, margin) = (p.x.floor() as i64, p.y.floor() as i64, self.margin);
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

    /// Adds the part of this window inside `region` into the region's sums (`region.width()`
    /// per row).
    fn add_into(&self, sums: &mut [Vec4], region: Region) {
        let (rx0, ry0, rx1, ry1) = (region.x0 as i64, region.y0 as i64, region.x1 as i64, region.y1 as i64);
        let rw = region.width() as i64;
        for by in 0..self.height {
            let y = self.y0 + by as i64;
            if y < ry0 || y >= ry1 {
                continue;
            }
            for bx in 0..self.width {
                let x = self.x0 + bx as i64;
                if x < rx0 || x >= rx1 {
                    continue;
                }
                sums[((y - ry0) * rw + (x - rx0)) as usize] += self.sums[(by * self.width + bx) as usize];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The AVX2 build of the tile loop must write the baseline build's bits: a fused multiply-add
    /// or a reordered sum in either would show here.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_avx2_tile_loop_gives_the_baseline_bits() {
        use crate::light::{AreaLight, Light};
        use crate::scene::{GeometryCache, build, load};
        if !has_avx2() {
            eprintln!("skipped: this CPU has no AVX2, so only the baseline tile loop runs");
            return;
        }
        let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/showcase.json");
        let (mut scene, _) = build(&load::load_file(&file).unwrap(), &GeometryCache::new()).unwrap();
        let cam = &mut scene.cameras[0];
        (cam.width, cam.height, cam.aperture_size, cam.focus_distance) = (40, 24, 0.25, 7.0);
        let light = AreaLight::new(Vec3::new(0.0, 5.0, 2.0), -Vec3::Y, 2.0, Vec3::splat(3000.0)).unwrap();
        scene.lights.push(Light::Area(light));
        for (spp, filter, cull) in [(1, "box", false), (5, "box", true), (9, "gaussian", false)] {
            let filter = Filter::by_name(filter).unwrap();
            let opts = RenderOptions {
                trace: Options { cull_backfaces: cull, ..Default::default() },
                spp: Some(spp),
                filter,
                ..Default::default()
            };
            let sampler = Sampler::new(opts.sampler, spp, opts.seed);
            let job = TileJob::new(&scene, &scene.cameras[0], &opts, &sampler);
            assert!(job.thin_lens);
            let (mut base, mut avx2) = (job.buffer((0, 0), (40, 24)), job.buffer((0, 0), (40, 24)));
            let base_stats = job.render_tile((0, 0), (40, 24), 0..spp, &mut base);
            // SAFETY: the CPU has AVX2 (checked above).
            let avx2_stats = unsafe { job.render_avx2((0, 0), (40, 24), 0..spp, &mut avx2) };
            assert!(base.sums.iter().any(|v| v.w > 0.0 && v.x > 0.0), "the tile is not black");
            assert_eq!(base.sums, avx2.sums, "spp {spp}, {filter:?}, culling {cull}");
            assert_eq!(base_stats, avx2_stats);
        }
    }

    /// A region's film is the full render's pixels there, bit for bit, with a filter that
    /// reaches beyond each pixel (samples of neighbouring tiles add into border pixels), for the
    /// parts of a split and for a region that cuts through tiles.
    #[test]
    fn regions_are_the_full_render_bit_for_bit() {
        use crate::scene::{GeometryCache, build, load};
        let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/showcase.json");
        let (mut scene, _) = build(&load::load_file(&file).unwrap(), &GeometryCache::new()).unwrap();
        (scene.cameras[0].width, scene.cameras[0].height) = (70, 45);
        for filter in ["box", "gaussian"] {
            let opts = RenderOptions { spp: Some(4), filter: Filter::by_name(filter).unwrap(), ..Default::default() };
            let (full, _) = render_with(&scene, 0, &opts, &|_| {});
            let mut regions = Region::split(70, 45, 6);
            regions.push(Region { x0: 5, y0: 3, x1: 41, y1: 37 });
            for r in regions {
                let (part, _) = render_region(&scene, 0, &opts, r, &|_| {});
                assert_eq!((part.width, part.height), (r.width(), r.height()));
                for y in r.y0..r.y1 {
                    for x in r.x0..r.x1 {
                        let (a, b) = (part.get(x - r.x0, y - r.y0), full.get(x, y));
                        assert_eq!(
                            a.to_array().map(f32::to_bits),
                            b.to_array().map(f32::to_bits),
                            "{filter} {r:?} ({x}, {y})"
                        );
                    }
                }
            }
        }
    }

    /// A budgeted render that completes is the plain render, bit for bit (box filter); one
    /// stopped early has every pixel at the same smaller sample count.
    #[test]
    fn passes_add_up_to_the_plain_render() {
        use crate::scene::{GeometryCache, build, load};
        let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/showcase.json");
        let (mut scene, _) = build(&load::load_file(&file).unwrap(), &GeometryCache::new()).unwrap();
        (scene.cameras[0].width, scene.cameras[0].height) = (48, 32);
        let opts = RenderOptions { spp: Some(11), ..Default::default() };
        let (plain, plain_stats) = render_with(&scene, 0, &opts, &|_| {});
        let budget = Budget { seconds: Some(1e9), interruptible: false };
        let full = render_budgeted(&scene, 0, &opts, &budget, &|_| {});
        assert_eq!((full.samples, full.asked, full.stopped), (11, 11, None));
        assert_eq!(full.film, plain);
        assert_eq!(full.stats, plain_stats);
        // No time at all: one pass of one sample, which is the 1-sample render.
        let short = render_budgeted(&scene, 0, &opts, &Budget { seconds: Some(0.0), interruptible: false }, &|_| {});
        assert_eq!((short.samples, short.stopped), (1, Some(Stopped::TimeLimit)));
        assert_ne!(short.film, plain);
    }
}
