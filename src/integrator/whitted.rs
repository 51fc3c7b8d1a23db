//! The course's recursive ray tracing model (HW1-HW3).
//!
//! At a hit: `L = ka*Ia + sum over visible lights of eval(wo, wi) * weight`, where `eval` is the
//! material's reflection model ([`crate::material::Bsdf`]; the course's Blinn-Phong gives
//! `kd*max(0, n.l) + ks*max(0, n.h)^p`) and `weight` is what [`crate::light::Light::sample_li`]
//! gives (`I/d^2` for point lights, `L_e * A * |n_l . l| / d^2` for one sampled point of each
//! area light, the radiance of a directional light, `s * I/d^2` inside a spot light's cone,
//! evaluated at the hit point itself: see [`crate::light::Light::sample_li_surface`]), plus, below `MaxRecursionDepth` bounces, the radiance along every specular
//! direction of the material times its weight ([`crate::material::Material::for_each_delta_lobe`]:
//! mirrors, conductors, dielectrics, glossy with `Roughness`). Light travelling a distance `x`
//! inside a dielectric is attenuated by `exp(-c*x)` (Beer's law). Emissive objects add their
//! radiance where a ray meets their front, and light the scene as lights (one sample each).
//! Rays that hit nothing see the
//! environment lights at any depth; without one, camera rays see the background colour and
//! secondary rays bring back black ([`Scene::escaped`]). Secondary rays start `ShadowRayEpsilon`
//! off the surface. An environment light is one light sample per shading point, drawn as its
//! `Sampler` says (over the hemisphere of the light normal, or by the map's luminance), with a
//! shadow ray to infinity; its sample is random even at one sample per pixel, where the other
//! lights take the centre of their square.
//!
//! Camera rays come in packets ([`camera_packet`]): their closest hits and their shadow rays
//! towards each light are traced for all lanes at once; shading and the rays a surface sends on
//! go lane by lane through the same functions that [`camera_ray`] runs for one ray, so a lane
//! gets what its ray alone gets, bit for bit.

use super::surface::Surface;
use super::{LaneCtx, Options, RayStats, SampleCtx};
use crate::geometry::Ray;
use crate::geometry::packet::{LANES, RayPacket, lanes};
use crate::light::{LanePoint, Light, LightSample};
use crate::scene::Scene;
use crate::texture::RayCone;
use glam::{Vec2, Vec3};

/// Events of one bounce, for [`crate::sampling::Dim::bounce`]: glossy reflection, glossy
/// refraction (see [`crate::material::specular`]), then lights.
const FIRST_LIGHT: u32 = 2;

/// Radiance arriving along a camera ray.
pub fn camera_ray(scene: &Scene, ray: &Ray, opts: &Options, ctx: &SampleCtx, stats: &mut RayStats) -> Vec3 {
    if opts.cone_spread > 0.0 {
        trace::<true>(scene, ray, opts.camera_cone(), 0, None, opts, ctx, stats)
    } else {
        trace::<false>(scene, ray, RayCone::default(), 0, None, opts, ctx, stats)
    }
}

/// `medium` is the absorption coefficient of the dielectric the ray travels through, if any;
/// `cone` the ray's cone where it starts (for trilinear textures), followed only where `CONES`
/// (a render with no cone spread, or a scene without trilinear maps, carries none: its rays pay
/// nothing for them).
#[allow(clippy::too_many_arguments)]
fn trace<const CONES: bool>(
    scene: &Scene,
    ray: &Ray,
    cone: RayCone,
    depth: u32,
    medium: Option<Vec3>,
    opts: &Options,
    ctx: &SampleCtx,
    stats: &mut RayStats,
) -> Vec3 {
    stats.rays += 1;
    let cull = opts.cull_backfaces && depth == 0 && medium.is_none();
    let Some(hit) = scene.intersect(ray, f32::INFINITY, cull) else {
        return scene.escaped(ray, depth);
    };
    let s = Surface::new(scene, ray, &hit, if CONES { cone } else { RayCone::default() });
    let mut l = s.ambient(medium) + s.emitted();
    l += direct(scene, ray, &s, depth, ctx, stats);
    bounces::<CONES>(scene, ray, &s, cone, &mut l, depth, medium, opts, ctx, stats);
    if let Some(c) = medium {
        l *= (-c * hit.t).exp();
    }
    l
}

/// Adds to `l` what the surface reflects and refracts from further rays, below
/// `MaxRecursionDepth` bounces; `cone` is `ray`'s cone where it starts.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn bounces<const CONES: bool>(
    scene: &Scene,
    ray: &Ray,
    s: &Surface,
    cone: RayCone,
    l: &mut Vec3,
    depth: u32,
    medium: Option<Vec3>,
    opts: &Options,
    ctx: &SampleCtx,
    stats: &mut RayStats,
) {
    if depth >= scene.settings.max_recursion_depth || !s.m.has_delta() {
        return;
    }
    // The cone where the ray meets the surface (worked out here, for surfaces that send rays
    // on, from the hit point: `ray.d` is unit length).
    let cone = if CONES { cone.at((s.it.p - ray.o).dot(ray.d)) } else { RayCone::default() };
    s.m.for_each_delta_lobe(
        s.wo,
        s.ns,
        s.front,
        |event| ctx.get(depth, event),
        |lobe| {
            // Entering a dielectric puts the ray in its medium; leaving puts it in air.
            let next = if !lobe.transmitted {
                medium
            } else if s.front {
                s.m.medium()
            } else {
                None
            };
            let ray = s.spawn(ray, lobe.wi, lobe.transmitted);
            *l += lobe.weight * trace::<CONES>(scene, &ray, cone, depth + 1, next, opts, ctx, stats);
        },
    );
}

/// The sample of `light` for the surface point `p` whose shadow rays leave from `origin` and
/// whose light normal is `n`, drawn with `u` (called only by lights with extent); `None` when the
/// light is behind the surface.
#[inline(always)]
fn light_sample(light: &Light, p: Vec3, origin: Vec3, n: Vec3, u: impl FnOnce() -> Vec2) -> Option<LightSample> {
    let u = if light.needs_sample() { u() } else { Vec2::ZERO };
    let ls = light.sample_li_surface(p, origin, n, u)?;
    (n.dot(ls.wi) > 0.0).then_some(ls)
}

/// Whether the light's sample is random even at one sample per pixel (an environment: one
/// direction for every pixel would paint the whole image with one sample of the sky).
#[inline(always)]
fn random_sample(light: &Light) -> bool {
    matches!(light, Light::Environment(_))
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
    if opts.cone_spread > 0.0 {
        packet::<true>(scene, p, opts, ctx, stats)
    } else {
        packet::<false>(scene, p, opts, ctx, stats)
    }
}

/// [`camera_packet`], following the rays' cones where `CONES` (see [`trace`]).
#[inline(always)]
fn packet<const CONES: bool>(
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
            None => out[i] = scene.escaped(&p.rays[i], 0),
            Some(h) => {
                let cone = if CONES { opts.camera_cone() } else { RayCone::default() };
                let s = surfaces[i].insert(Surface::new(scene, &p.rays[i], h, cone));
                out[i] = s.ambient(None) + s.emitted();
                lit |= (s.lit() as u32) << i;
            }
        }
    }
    // Direct light, a light at a time for every lane, the shadow rays traced as one packet
    // (what `direct` does for each lane alone: the same light samples, bit for bit, and the
    // same test of the light normal).
    let mut direct = [Vec3::ZERO; LANES];
    let time = std::array::from_fn(|i| p.rays[i].time);
    let at = |i: usize| match &surfaces[i] {
        Some(s) => LanePoint { p: s.it.p, origin: s.light_origin(), n: s.light_normal() },
        None => LanePoint { p: Vec3::ZERO, origin: Vec3::ZERO, n: Vec3::ZERO },
    };
    for (li, light) in scene.lights.iter().enumerate() {
        if lit == 0 {
            break;
        }
        let points = if light.needs_sample() {
            ctx.get_or_random(0, FIRST_LIGHT + li as u32, random_sample(light))
        } else {
            [Vec2::ZERO; LANES]
        };
        let ls = light.sample_li_lanes(lit, at, &points);
        let mask = ls.mask;
        if mask == 0 {
            continue;
        }
        stats.shadow_rays += mask.count_ones() as u64;
        let shadow = RayPacket::from_soa(ls.origin, ls.wi, &time, mask);
        let blocked = scene.occluded_packet(&shadow, &ls.dist);
        for i in lanes(mask & !blocked) {
            if let Some(s) = &surfaces[i] {
                direct[i] += s.bsdf.eval(s.wo, shadow.rays[i].d) * ls.weight[i];
            }
        }
    }
    for i in lanes(p.active) {
        if let Some(s) = &surfaces[i] {
            out[i] += direct[i];
            let cone = if CONES { opts.camera_cone() } else { RayCone::default() };
            bounces::<CONES>(scene, &p.rays[i], s, cone, &mut out[i], 0, None, opts, &ctx.lane(i), stats);
        }
    }
    out
}

/// Lighting from every light that the surface sees (its shadow rays leave `ShadowRayEpsilon`
/// off it along [`Surface::light_normal`]). (Inlined into both kinds of [`trace`], as it was
/// into the one trace there was before there were two.)
#[inline(always)]
fn direct(scene: &Scene, ray: &Ray, s: &Surface, depth: u32, ctx: &SampleCtx, stats: &mut RayStats) -> Vec3 {
    let mut l = Vec3::ZERO;
    if !s.lit() {
        return l;
    }
    let origin = s.light_origin();
    for (i, light) in scene.lights.iter().enumerate() {
        let u = || ctx.get_or_random(depth, FIRST_LIGHT + i as u32, random_sample(light));
        let Some(ls) = light_sample(light, s.it.p, origin, s.light_normal(), u) else { continue };
        stats.shadow_rays += 1;
        if !scene.occluded(&ray.spawn(origin, ls.wi), ls.dist) {
            l += s.bsdf.eval(s.wo, ls.wi) * ls.weight;
        }
    }
    l
}
