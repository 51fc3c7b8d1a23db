//! The course's recursive ray tracing model (HW1-HW3).
//!
//! At a hit: `L = ka*Ia + sum over visible lights of (kd*max(0, n.l) + ks*max(0, n.h)^p) * E`,
//! with `E = I/d^2` for point lights and `E = L_e * A * |n_l . l| / d^2` for one sampled point of
//! each area light, plus, below `MaxRecursionDepth` bounces, `km * L(reflected)` for mirrors,
//! `Fr * km * L(reflected)` for conductors, and `Fr * L(reflected) + (1 - Fr) * L(refracted)` for
//! dielectrics (total internal reflection keeps only the reflected part). Light travelling a
//! distance `x` inside a dielectric is attenuated by `exp(-c*x)` (Beer's law). `Roughness` r
//! perturbs each reflected or refracted direction d by `r * ((a - 0.5) u + (b - 0.5) v)`, with
//! u, v spanning the plane perpendicular to d. Camera rays that hit nothing see the background
//! colour; secondary rays that hit nothing bring back black. Secondary rays start
//! `ShadowRayEpsilon` off the surface.
//!
//! Camera rays come in packets ([`camera_packet`]): their closest hits and their shadow rays
//! towards each light are traced for all lanes at once, each lane with the single-ray
//! arithmetic; shading and the rays a surface sends on go lane by lane through the same
//! recursion that [`camera_ray`] runs for one ray.

use super::RayStats;
use crate::geometry::Ray;
use crate::geometry::packet::{F8, LANES, RayPacket, V8, lanes};
use crate::light::Light;
use crate::material::{Material, MaterialKind, fresnel};
use crate::sampling::{Dim, Sampler};
use crate::scene::{Hit, Interaction, Scene};
use glam::{Vec2, Vec3};

/// Options of the integrator.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Options {
    /// Ignore back faces for camera rays (never for shadow rays or rays inside dielectrics).
    pub cull_backfaces: bool,
}

/// Which camera sample a ray belongs to: the source of its light and glossy samples.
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
    fn get(&self, depth: u32, event: u32) -> Vec2 {
        if self.sampler.spp == 1 {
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
    fn get(&self, depth: u32, event: u32) -> [Vec2; LANES] {
        if self.sampler.spp == 1 {
            return [Vec2::splat(0.5); LANES];
        }
        self.draw(Dim::bounce(depth, event))
    }
}

/// Events of one bounce, for [`Dim::bounce`]: glossy reflection, glossy refraction, then lights.
const GLOSSY_REFLECTION: u32 = 0;
const GLOSSY_REFRACTION: u32 = 1;
const FIRST_LIGHT: u32 = 2;

/// Radiance arriving along a camera ray.
pub fn camera_ray(scene: &Scene, ray: &Ray, opts: &Options, ctx: &SampleCtx, stats: &mut RayStats) -> Vec3 {
    trace(scene, ray, 0, None, opts, ctx, stats)
}

#[inline]
fn reflect(d: Vec3, n: Vec3) -> Vec3 {
    d - 2.0 * d.dot(n) * n
}

/// Tilts unit direction `d` by `roughness` times a sample of the square around it.
#[inline]
fn perturb(d: Vec3, roughness: f32, s: Vec2) -> Vec3 {
    if roughness == 0.0 {
        return d;
    }
    let (u, v) = d.any_orthonormal_pair();
    (d + (u * (s.x - 0.5) + v * (s.y - 0.5)) * roughness).normalize_or(d)
}

/// What shading needs of a hit: the surface, its material, and which side the ray is on.
struct Surface<'a> {
    it: Interaction,
    m: &'a Material,
    /// Towards the viewer.
    wo: Vec3,
    front: bool,
    /// Normals on the viewer's side.
    ng: Vec3,
    ns: Vec3,
    dielectric: bool,
}

impl<'a> Surface<'a> {
    #[inline(always)]
    fn new(scene: &'a Scene, ray: &Ray, hit: &Hit) -> Self {
        let it = scene.interaction(ray, hit);
        let m = &scene.materials[it.material as usize];
        let wo = -ray.d;
        let front = it.ng.dot(wo) >= 0.0;
        let (ng, ns) = if front { (it.ng, it.ns) } else { (-it.ng, -it.ns) };
        let dielectric = matches!(m.kind, MaterialKind::Dielectric { .. });
        Surface { it, m, wo, front, ng, ns, dielectric }
    }

    /// The ambient term. The inner side of a dielectric gets none (the HW1 glass references
    /// match this by 20 dB over adding it); other surfaces a ray meets inside a medium do.
    #[inline]
    fn ambient(&self, scene: &Scene, medium: Option<Vec3>) -> Vec3 {
        if medium.is_some() && self.dielectric { Vec3::ZERO } else { self.m.ambient * scene.ambient }
    }

    /// The normal direct lighting uses: the surface's own shading normal, not one turned
    /// towards the viewer, so that a surface seen from behind is lit by the lights on its other
    /// side, as in the course's renderers (the HW1 references agree by up to 4 dB more this
    /// way). Dielectrics, whose two sides are distinct media, use the normal on the viewer's side.
    #[inline]
    fn light_normal(&self) -> Vec3 {
        if self.dielectric { self.ns } else { self.it.ns }
    }

    /// Where shadow rays leave: `ShadowRayEpsilon` off the surface along the light normal.
    #[inline]
    fn light_origin(&self, scene: &Scene) -> Vec3 {
        self.it.p + self.light_normal() * scene.settings.shadow_epsilon
    }

    /// Whether direct light can reach the viewer from here at all: mirrors and glass usually
    /// reflect none (zero diffuse and specular), and their shadow rays would only ever be
    /// multiplied by zero.
    #[inline]
    fn lit(&self) -> bool {
        self.m.diffuse != Vec3::ZERO || self.m.specular != Vec3::ZERO
    }
}

/// `medium` is the absorption coefficient of the dielectric the ray travels through, if any.
fn trace(
    scene: &Scene,
    ray: &Ray,
    depth: u32,
    medium: Option<Vec3>,
    opts: &Options,
    ctx: &SampleCtx,
    stats: &mut RayStats,
) -> Vec3 {
    stats.rays += 1;
    let cull = opts.cull_backfaces && depth == 0 && medium.is_none();
    let Some(hit) = scene.intersect(ray, f32::INFINITY, cull) else {
        return if depth == 0 { scene.settings.background } else { Vec3::ZERO };
    };
    let s = Surface::new(scene, ray, &hit);
    let mut l = s.ambient(scene, medium);
    l += direct(scene, ray, &s, depth, ctx, stats);
    bounces(scene, ray, &s, &mut l, depth, medium, opts, ctx, stats);
    if let Some(c) = medium {
        l *= (-c * hit.t).exp();
    }
    l
}

/// Adds to `l` what the surface reflects and refracts from further rays, below
/// `MaxRecursionDepth` bounces.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn bounces(
    scene: &Scene,
    ray: &Ray,
    s: &Surface,
    l: &mut Vec3,
    depth: u32,
    medium: Option<Vec3>,
    opts: &Options,
    ctx: &SampleCtx,
    stats: &mut RayStats,
) {
    let (m, ns, ng, wo) = (s.m, s.ns, s.ng, s.wo);
    if depth >= scene.settings.max_recursion_depth || m.kind == MaterialKind::Plain {
        return;
    }
    let eps = scene.settings.shadow_epsilon;
    let above = s.it.p + ng * eps;
    let reflected = || {
        let d = perturb(reflect(ray.d, ns).normalize(), m.roughness, ctx.get(depth, GLOSSY_REFLECTION));
        ray.spawn(above, d)
    };
    match m.kind {
        MaterialKind::Plain => {}
        MaterialKind::Mirror => {
            *l += m.mirror * trace(scene, &reflected(), depth + 1, medium, opts, ctx, stats);
        }
        MaterialKind::Conductor { eta, k } => {
            let fr = fresnel::conductor(ns.dot(wo), eta, k);
            *l += m.mirror * fr * trace(scene, &reflected(), depth + 1, medium, opts, ctx, stats);
        }
        MaterialKind::Dielectric { eta, absorption } => {
            let (n1, n2) = if s.front { (1.0, eta) } else { (eta, 1.0) };
            let cos_i = ns.dot(wo).max(0.0);
            match fresnel::dielectric(cos_i, n1, n2) {
                Some((fr, cos_t)) => {
                    let ratio = n1 / n2;
                    let t_dir = (ray.d * ratio + ns * (ratio * cos_i - cos_t)).normalize();
                    let t_dir = perturb(t_dir, m.roughness, ctx.get(depth, GLOSSY_REFRACTION));
                    let refracted = ray.spawn(s.it.p - ng * eps, t_dir);
                    // Entering the object puts the ray in its medium; leaving puts it in air.
                    let inner = if s.front { Some(absorption) } else { None };
                    *l += fr * trace(scene, &reflected(), depth + 1, medium, opts, ctx, stats);
                    *l += (1.0 - fr) * trace(scene, &refracted, depth + 1, inner, opts, ctx, stats);
                }
                None => *l += trace(scene, &reflected(), depth + 1, medium, opts, ctx, stats),
            }
        }
    }
}

/// Radiance arriving along each active camera ray of a packet (what [`camera_ray`] gives each,
/// bit for bit): the packet is intersected at once, and so are its shadow rays towards each
/// light; reflection and refraction continue lane by lane.
#[inline(always)]
pub fn camera_packet(
    scene: &Scene,
    p: &RayPacket,
    opts: &Options,
    ctx: &LaneCtx,
    stats: &mut RayStats,
) -> [Vec3; LANES] {
    stats.rays += p.active.count_ones() as u64;
    let hits = scene.intersect_packet(p, opts.cull_backfaces);
    let mut out = [Vec3::ZERO; LANES];
    let mut surfaces: [Option<Surface>; LANES] = [const { None }; LANES];
    let mut lit = 0u32;
    for i in lanes(p.active) {
        match &hits[i] {
            None => out[i] = scene.settings.background,
            Some(h) => {
                let s = Surface::new(scene, &p.rays[i], h);
                out[i] = s.ambient(scene, None);
                lit |= (s.lit() as u32) << i;
                surfaces[i] = Some(s);
            }
        }
    }
    // Direct light, a light at a time for every lane: the shadow rays' directions and lengths
    // are computed for all lanes at once (the single-ray arithmetic, lane by lane).
    let mut direct = [Vec3::ZERO; LANES];
    for (li, light) in scene.lights.iter().enumerate() {
        let (mut origin, mut normal, mut target) = ([Vec3::ZERO; LANES], [Vec3::ZERO; LANES], [Vec3::ZERO; LANES]);
        let mut time = [0.0; LANES];
        let mut mask = 0u32;
        let points = match light {
            Light::Area(_) => ctx.get(0, FIRST_LIGHT + li as u32),
            Light::Point { .. } => [Vec2::ZERO; LANES],
        };
        for i in lanes(lit) {
            let Some(s) = &surfaces[i] else { continue };
            (normal[i], origin[i]) = (s.light_normal(), s.light_origin(scene));
            target[i] = light_target(light, || points[i]);
            time[i] = p.rays[i].time;
            mask |= 1 << i;
        }
        if mask == 0 {
            continue;
        }
        let o = V8::from_lanes(&origin);
        let to = V8::from_lanes(&target).sub(&o);
        let d2 = to.dot(&to);
        let dist = d2.sqrt();
        let wi = to.div(dist);
        let mask = (!V8::from_lanes(&normal).dot(&wi).le(F8::ZERO) & wi.finite()).bits() & mask;
        if mask == 0 {
            continue;
        }
        stats.shadow_rays += mask.count_ones() as u64;
        let shadow = RayPacket::from_soa(o, wi, &time, mask);
        let blocked = scene.occluded_packet(&shadow, &dist.to_array());
        let d2 = d2.to_array();
        for i in lanes(mask & !blocked) {
            if let Some(s) = &surfaces[i] {
                let wi = shadow.rays[i].d;
                direct[i] += s.m.blinn_phong(normal[i], s.wo, wi, light_e(light, wi, d2[i]));
            }
        }
    }
    for i in lanes(p.active) {
        if let Some(s) = &surfaces[i] {
            out[i] += direct[i];
            bounces(scene, &p.rays[i], s, &mut out[i], 0, None, opts, &ctx.lane(i), stats);
        }
    }
    out
}

/// Blinn-Phong lighting from every light that the surface sees (its shadow rays leave
/// `ShadowRayEpsilon` off it along [`Surface::light_normal`]).
fn direct(scene: &Scene, ray: &Ray, s: &Surface, depth: u32, ctx: &SampleCtx, stats: &mut RayStats) -> Vec3 {
    let mut l = Vec3::ZERO;
    if !s.lit() {
        return l;
    }
    let (n, origin) = (s.light_normal(), s.light_origin(scene));
    for (i, light) in scene.lights.iter().enumerate() {
        let Some(ls) = light_sample(light, i, ray, origin, n, depth, ctx) else { continue };
        stats.shadow_rays += 1;
        if !scene.occluded(&ls.ray, ls.dist) {
            l += s.m.blinn_phong(n, s.wo, ls.ray.d, ls.e);
        }
    }
    l
}

/// The point of `light` a shadow ray aims at: the light itself, or the point of an area light
/// at the 2D sample `sample` gives (drawn only for area lights).
#[inline]
fn light_target(light: &Light, sample: impl FnOnce() -> Vec2) -> Vec3 {
    match light {
        Light::Point { position, .. } => *position,
        Light::Area(a) => a.point(sample()),
    }
}

/// What a light gives a point at squared distance `d2` that sees it along the unit `wi`:
/// `I / d^2` for point lights, `L * A * |n_l . w_i| / d^2` for area lights.
#[inline]
fn light_e(light: &Light, wi: Vec3, d2: f32) -> Vec3 {
    match light {
        Light::Point { intensity, .. } => *intensity / d2,
        Light::Area(a) => a.contribution(wi, d2),
    }
}

/// A shadow ray towards one light (its direction is the unit `w_i`), and the light's
/// irradiance-like factor `E` at the surface if nothing blocks it.
struct LightSample {
    ray: Ray,
    dist: f32,
    e: Vec3,
}

/// The sample of light `light` (number `index` of the scene) seen from `origin` on a surface
/// with normal `n`; `None` when the light is behind the surface.
#[allow(clippy::too_many_arguments)]
#[inline]
fn light_sample(
    light: &Light,
    index: usize,
    ray: &Ray,
    origin: Vec3,
    n: Vec3,
    depth: u32,
    ctx: &SampleCtx,
) -> Option<LightSample> {
    let to = light_target(light, || ctx.get(depth, FIRST_LIGHT + index as u32)) - origin;
    let d2 = to.length_squared();
    let dist = d2.sqrt();
    let wi = to / dist;
    if n.dot(wi) <= 0.0 || !wi.is_finite() {
        return None;
    }
    let e = light_e(light, wi, d2);
    Some(LightSample { ray: ray.spawn(origin, wi), dist, e })
}
