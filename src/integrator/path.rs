//! The path tracer of HW6 (`Renderer` `PathTracing`): one path per camera sample, estimating the
//! radiance that arrives along it from emitters and lights.
//!
//! At each hit the path adds what the surface emits towards it (emissive objects), estimates the
//! light arriving from the lights directly (next-event estimation, `NextEventEstimation`: one
//! sample of every light, shadow ray and all) and continues in one direction: a perfectly
//! specular one (mirrors, conductors, dielectrics, chosen by [`Material::sample_delta`]) or one
//! drawn for the reflection model, uniformly over the hemisphere (the course's default) or by the
//! model's own sampling (`ImportanceSampling`: the cosine lobe for diffuse surfaces, the specular
//! lobes too). A surface that has both picks one of the two with probability proportional to
//! their reflectance and divides by it; except where a path meets a dielectric from inside, where
//! it goes on by reflection and refraction alone. A dielectric's model (the glass spheres' Phong
//! lobe of the course's Cornell boxes) adds to the full reflectance of its specular part, so a
//! path trapped inside by total internal reflection after a lobe bounce would gain weight at every
//! hit (1.3 times for the course's glass), without bound under Russian roulette, which never stops
//! a path of weight above 1 (pixels of 1e22 in glass_importance_russian). Seen from outside the
//! lobe stays: the references show it (continuing dielectrics by their specular part alone moves
//! glass_next_importance from 0.991 of the reference's mean luminance to 0.983).
//!
//! With MIS a small emitting mesh (a light box) is sampled over its faces turned to the point
//! only, which wastes no light samples on faces turned away ([`crate::light::mesh`]), and a
//! square light uniformly over the solid angle it subtends, whose samples do not grow as
//! `1 / d^2` near it ([`crate::light::area`]); without, both by area, as the course describes
//! and its references were made (their noise then matches glint's, which the block PSNR of
//! pixels clamped to [0, 1] depends on).
//!
//! Emission that a direction drawn for the reflection model reaches is what next-event
//! estimation has already counted: with NEE it adds nothing (the course's rule), or, with
//! multiple importance sampling, its share by the balance (`MIS_BALANCE`) or power (`MIS`,
//! glint's own) heuristic, the light samples taking the complementary share. Camera rays and
//! specular bounces always see emission in full. Point, spot, directional and the course's square
//! area lights are not geometry: only next-event estimation finds them (without NEE a path tracer
//! ignores them, as the course's references do). With MIS a square's light samples take only
//! their share, and the rest comes from the directions drawn for the reflection model that cross
//! the square before the surface they reach ([`squares_crossed`]): the square stops no ray, and
//! camera rays and specular bounces do not see it, as without MIS. Environment lights are both:
//! sampled by NEE (as their `Sampler` asks) and seen by rays that escape, weighed like emission.
//!
//! Paths send at most `MaxRecursionDepth` rays on from their surfaces (the last surface still
//! samples the lights, as the references show; with MIS, in a scene lit by a mesh light, it also
//! draws its model's direction, whose ray counts only the MIS share of the emission it reaches,
//! so that its light samples are weighed as every other vertex's are: [`weighs_last`]); with
//! `RussianRoulette` there is no limit (the
//! course's references do not), but from bounce `MinRecursionDepth` on continue with probability
//! `q = min(1, max channel of the throughput)` and divide by it. `SplittingFactor` N traces N
//! directions from a camera ray's first hit, each weighted 1/N. Light travelling inside a
//! dielectric is attenuated by Beer's law, as in [`super::whitted`].
//!
//! With `SampleOneLight` (glint's own word) next-event estimation samples one light per vertex,
//! chosen uniformly, and divides by the chance of choosing it, as Mitsuba 3's path tracer does:
//! one shadow ray a vertex instead of one per light, for more noise per sample in scenes of
//! several lights (the MIS weights count the choice in the light's density). It renders
//! Mitsuba's estimator, for comparisons; on the course scenes measured (BENCH.md) sampling every
//! light has the lower error at equal time.
//!
//! Format (per camera): `"Renderer": "PathTracing"`, `"RendererParams": "NextEventEstimation
//! ImportanceSampling RussianRoulette MIS_BALANCE"` (any order and subset; `MIS` for the power
//! heuristic, `SampleOneLight`), `"SplittingFactor": "N"` (default 1), `"MinRecursionDepth": "k"` (default 0; also
//! at scene level).
//!
//! Every random decision draws from the camera sample's own dimensions ([`SampleCtx`]), so a
//! render is deterministic and a pixel's value does not depend on tiling or threads. The
//! renderer's packets of eight camera samples go on in lockstep ([`camera_packet`], `packet.rs`):
//! their hits and shadow rays are traced as packets, each lane gathering what its path alone
//! would, bit for bit.

use super::surface::Surface;
use super::{Options, RayStats, SampleCtx};
use crate::accel::aabb::slab;
use crate::geometry::Ray;
use crate::light::{Light, LightSample};
use crate::material::brdf::lanes;
use crate::material::{Bsdf, Emitter, Material};
use crate::sampling::warp::{self, Frame};
use crate::scene::{Hit, Scene};
use crate::texture::RayCone;
use glam::{Vec2, Vec3};

mod packet;
mod params;
pub use packet::camera_packet;
pub use params::{MAX_SPLITTING, Mis, PARAM_WORDS, PathParams};

/// A safety stop for paths under Russian roulette, which has no depth limit of its own.
const MAX_BOUNCES: u32 = 1024;

/// Events of one bounce ([`crate::sampling::Dim::bounce`]): glossy reflection and refraction
/// (as [`super::whitted`]), then the choice between specular and model (x) with Russian roulette
/// (y), the model's direction, and one per light.
const CHOICE: u32 = 2;
const DIRECTION: u32 = 3;
const FIRST_LIGHT: u32 = 4;

/// Where a path is: the ray it follows and what it carries.
#[derive(Debug, Clone, Copy)]
struct PathState {
    ray: Ray,
    /// The product of the weights of the bounces so far.
    beta: Vec3,
    /// Bounces so far (0 for a camera ray).
    depth: u32,
    /// Whether emission reached by this ray counts in full: a camera ray, a specular bounce, or
    /// a path without next-event estimation.
    full_emission: bool,
    /// For MIS: the point lights were sampled from at the vertex the ray left (next_event's
    /// origin, off the surface: the densities of its light samples, and which faces of a light
    /// mesh it sees, are those of this point), the normal they were sampled around, and the
    /// density of the direction the ray was drawn with.
    from: Vec3,
    normal: Vec3,
    pdf: f32,
    /// The absorption coefficient of the dielectric the ray travels in.
    medium: Option<Vec3>,
    /// The ray's cone where it starts (for trilinear textures).
    cone: RayCone,
}

/// Radiance arriving along a camera ray.
pub fn camera_ray(
    scene: &Scene,
    ray: &Ray,
    params: &PathParams,
    opts: &Options,
    ctx: &SampleCtx,
    stats: &mut RayStats,
) -> Vec3 {
    let state = start(ray, opts);
    walk(scene, state, Vec3::ZERO, params, opts, ctx, stats)
}

/// The most bounces a path may have (its rays sent on from surfaces).
#[inline]
fn max_depth(scene: &Scene, params: &PathParams) -> u32 {
    if params.russian_roulette { MAX_BOUNCES } else { scene.settings.max_recursion_depth }
}

/// The state of a path whose camera ray is `ray`.
#[inline(always)]
fn start(ray: &Ray, opts: &Options) -> PathState {
    PathState {
        ray: *ray,
        beta: Vec3::ONE,
        depth: 0,
        full_emission: true,
        from: ray.o,
        normal: ray.d,
        pdf: 0.0,
        medium: None,
        cone: opts.camera_cone(),
    }
}

/// Follows a path from `state` to its end, adding what it gathers to `l` (what the path has
/// gathered so far) in the order it meets it; splits at the first hit.
#[allow(clippy::too_many_arguments)]
fn walk(
    scene: &Scene,
    mut st: PathState,
    mut l: Vec3,
    params: &PathParams,
    opts: &Options,
    ctx: &SampleCtx,
    stats: &mut RayStats,
) -> Vec3 {
    let max_depth = max_depth(scene, params);
    loop {
        if st.depth > max_depth && !may_bring_emission(scene, &st.ray) {
            return l;
        }
        stats.rays += 1;
        let cull = opts.cull_backfaces && st.depth == 0 && st.medium.is_none();
        let Some(hit) = scene.intersect(&st.ray, f32::INFINITY, cull) else {
            l += st.beta * escaped(scene, &st, params);
            return l;
        };
        if st.depth > max_depth {
            past_last(scene, &mut st, &hit, params, &mut l);
            return l;
        }
        let s = Surface::new(scene, &st.ray, &hit, st.cone);
        let Some(v) = arrive(scene, &mut st, &s, hit.t, max_depth, params, &mut l) else { return l };
        if v.nee {
            l += st.beta * next_event(scene, &s, &v, &st, params, ctx, stats);
        }
        if v.at_end {
            return l;
        }
        // The choice's two numbers, drawn only where they decide something (a plain surface
        // without roulette, the most common hit, needs neither).
        let roulette = roulette_at(st.depth, params);
        let u = if v.p_delta > 0.0 || roulette { ctx.get_random(st.depth, CHOICE) } else { Vec2::ONE };
        if roulette && !survives(&mut st, u) {
            return l;
        }
        let splits = if st.depth == 0 { params.splitting.max(1) } else { 1 };
        if splits > 1 {
            // N directions from the first hit, each with its own stream of samples.
            for j in 0..splits {
                let branch = SampleCtx { index: ctx.index * splits + j, ..*ctx };
                let u = branch.get_random(0, CHOICE);
                let direction = || branch.get_random(0, DIRECTION);
                if let Some(next) = scatter(&s, &v, &st, params, u.x, &branch, direction) {
                    let next = PathState { beta: next.beta / splits as f32, ..next };
                    l += walk(scene, next, Vec3::ZERO, params, opts, &branch, stats);
                }
            }
            return l;
        }
        match scatter(&s, &v, &st, params, u.x, ctx, || ctx.get_random(st.depth, DIRECTION)) {
            Some(next) => st = next,
            None => return l,
        }
    }
}

/// What a path does at a surface its ray has reached ([`Surface`]), before next-event
/// estimation and its next direction. (The surface is not part of it: moving one, 184 bytes,
/// into it at every hit was a call to `memcpy`, 2-5% of veach-ajar's render.)
struct Vertex {
    /// The model the path uses here, and the probability that it continues by the material's
    /// specular part ([`model_and_delta`]).
    bsdf: Bsdf,
    p_delta: f32,
    /// [`Bsdf::lambertian`] of the model: a cosine lobe's value, density and directions need
    /// none of the model's general code, at each light sample and at the bounce.
    lambertian: Option<Vec3>,
    /// Whether the lights are sampled here, and the probability that the path continues by the
    /// model (for the MIS weights: 0 at the last vertex, where no direction follows).
    nee: bool,
    p_model: f32,
    /// Whether the path sends no ray on from here: its last vertex without MIS.
    at_end: bool,
    /// Whether this is the path's last vertex: it still samples the lights; with MIS it also
    /// draws its model's direction (a specular choice ends the path), and the ray that follows
    /// only counts the MIS share of the emission it reaches (see [`arrive`]).
    last: bool,
}

/// What a path does where its ray meets the surface `s` at distance `t_hit`: the square
/// lights it crossed on the way ([`squares_crossed`]), Beer's law through the medium it
/// crossed, the cone its next rays start with, and the emission it sees there (what it sees
/// added to `l`). `s` is [`Surface::new`] of the ray's hit, made with the ray's cone where it
/// starts. `None` where the path ends at the hit (at its depth limit without next-event
/// estimation).
///
/// MaxRecursionDepth bounds the rays a path sends on, not its direct light: the last vertex
/// still samples the lights, as Whitted shading does at its recursion limit. The course's NEE
/// references measurably include it (diffuse_next_importance: mean luminance 0.953 of the
/// reference without it, 0.995 with it, at the file's depth 3; the variants without NEE match
/// at depth 3, 0.999).
#[inline(always)]
fn arrive(
    scene: &Scene,
    st: &mut PathState,
    s: &Surface,
    t_hit: f32,
    max_depth: u32,
    params: &PathParams,
    l: &mut Vec3,
) -> Option<Vertex> {
    *l += st.beta * squares_crossed(scene, st, t_hit, params);
    if let Some(c) = st.medium {
        st.beta *= (-c * t_hit).exp();
    }
    // From here on the cone is the one the rays leaving this hit start with.
    st.cone = st.cone.at(t_hit);
    *l += st.beta * emission(scene, s, st, params);
    let last = st.depth >= max_depth;
    if last && !params.next_event {
        return None;
    }
    let (bsdf, lit, p_delta) = model_and_delta(s);
    let at_end = last && !(params.mis != Mis::Off && weighs_last(scene));
    let p_model = if at_end { 0.0 } else { (1.0 - p_delta).max(0.0) };
    let lambertian = bsdf.lambertian();
    Some(Vertex { bsdf, p_delta, lambertian, nee: params.next_event && lit, p_model, at_end, last })
}

/// Whether a path's last vertex draws its model's direction (with MIS: [`Vertex::last`]), so
/// that its light samples are weighed against it as every other vertex's are: where some light
/// is a mesh, whose samples (by area over its faces) grow as `1 / d^2` near it. Without that
/// direction a light sample at the last vertex counts in full, and those near a light box were
/// the course Cornell box's fireflies (one seed's pixel of 695 where the converged render has
/// 0.5; its largest squared errors 3e3-6e5 at 14 spp in three seeds of four, 270 with the
/// direction). Every other light's samples stay bounded (points; squares and spheres by solid
/// angle), and there the extra ray costs more than it gains (veach-ajar's square: 7% more time for
/// 0.2% less error; BENCH-journal.md).
#[inline]
fn weighs_last(scene: &Scene) -> bool {
    scene.lights.iter().any(|l| matches!(l, Light::Mesh(_)))
}

/// Whether the ray drawn at a path's last vertex can meet an emitter ([`Scene::emitter_bounds`]):
/// where not, it is not traced, as it would bring nothing.
#[inline(always)]
fn may_bring_emission(scene: &Scene, ray: &Ray) -> bool {
    match scene.emitter_bounds {
        Some(b) => slab(b.min, b.max, ray.o, ray.d.recip(), f32::INFINITY).is_some(),
        None => true,
    }
}

/// What the ray drawn at a path's last vertex (with MIS: [`Vertex::last`]) brings where it meets
/// the surface of `hit`, added to `l`: the squares it crossed and the MIS share of what the
/// surface emits, as [`arrive`] adds them; the path ends there. (The surface is worked out only
/// where it emits.)
#[inline(always)]
fn past_last(scene: &Scene, st: &mut PathState, hit: &Hit, params: &PathParams, l: &mut Vec3) {
    *l += st.beta * squares_crossed(scene, st, hit.t, params);
    if scene.hit_material(hit).emitter.is_none() {
        return;
    }
    if let Some(c) = st.medium {
        st.beta *= (-c * hit.t).exp();
    }
    let s = Surface::new(scene, &st.ray, hit, st.cone);
    *l += st.beta * emission(scene, &s, st, params);
}

/// Whether Russian roulette may stop a path at bounce `depth`.
#[inline(always)]
fn roulette_at(depth: u32, params: &PathParams) -> bool {
    params.russian_roulette && depth >= params.min_depth
}

/// Russian roulette by `u.y`: the path goes on with probability `q = min(1, max channel of its
/// throughput)`, divided by it; `false` where it stops.
#[inline(always)]
fn survives(st: &mut PathState, u: Vec2) -> bool {
    let q = st.beta.max_element().min(1.0);
    if u.y >= q || q.is_nan() {
        return false;
    }
    st.beta /= q;
    true
}

/// What a ray that leaves the scene brings back: the background for camera rays, for the others
/// the square lights it crossed on its way out ([`squares_crossed`]) and the environment lights
/// (weighed as emission is).
fn escaped(scene: &Scene, st: &PathState, params: &PathParams) -> Vec3 {
    if st.full_emission {
        return scene.escaped(&st.ray, st.depth);
    }
    let mut l = squares_crossed(scene, st, f32::INFINITY, params);
    if params.mis == Mis::Off || scene.environments.is_empty() {
        return l;
    }
    let d = st.ray.d.normalize();
    for light in &scene.lights {
        if let Some(env) = light.environment() {
            let light_pdf = light.pdf_li_surface(st.from, st.normal, d) * params.light_choice(scene.lights.len());
            l += env.le(d) * params.mis_weight(st.pdf, light_pdf);
        }
    }
    l
}

/// The light of the course's square area lights that the path's ray crosses before `t_hit` (in
/// the ray's units; infinity for a ray that escapes), for a ray drawn by the reflection model
/// with MIS on: the share of the squares' light that their light samples leave to such
/// directions (see the module doc), weighed as emission is, with Beer's law up to the square
/// inside a dielectric. The squares emit `Radiance` from both sides (`light::area`).
#[inline]
fn squares_crossed(scene: &Scene, st: &PathState, t_hit: f32, params: &PathParams) -> Vec3 {
    if scene.squares.is_empty() || st.full_emission || params.mis == Mis::Off {
        return Vec3::ZERO;
    }
    // Most rays cross no square before their hit, which is decided here, inline: the call
    // worked out the ray's unit direction and saved and restored its registers first, 150
    // instructions a ray on veach-ajar.
    for square in &scene.squares {
        if square.crossing(st.ray.o, st.ray.d).is_some_and(|t| t < t_hit) {
            return squares_crossed_by(scene, st, t_hit, params);
        }
    }
    Vec3::ZERO
}

/// [`squares_crossed`] for a scene with squares (out of line: most scenes have none).
#[inline(never)]
fn squares_crossed_by(scene: &Scene, st: &PathState, t_hit: f32, params: &PathParams) -> Vec3 {
    let mut l = Vec3::ZERO;
    for square in &scene.squares {
        let Some(t) = square.crossing(st.ray.o, st.ray.d) else { continue };
        if t >= t_hit {
            continue;
        }
        // The density its light sample would have drawn this direction with, from where it
        // sampled the lights (worked out only for the rays that cross a square: few do).
        let d = st.ray.d.normalize();
        let choice = params.light_choice(scene.lights.len());
        let light_pdf = square.pdf_li_with(st.from, d, params.light_sampling()) * choice;
        let seen = square.radiance * params.mis_weight(st.pdf, light_pdf);
        l += match st.medium {
            Some(c) => seen * (-c * t).exp(),
            None => seen,
        };
    }
    l
}

/// What the surface emits towards the path, weighed as the module doc says. (Inlined into the
/// AVX2 builds that call it at every hit, most of which find no emitter.)
#[inline(always)]
fn emission(scene: &Scene, s: &Surface, st: &PathState, params: &PathParams) -> Vec3 {
    let Some(e) = s.m.emitter else { return Vec3::ZERO };
    if !s.front {
        return Vec3::ZERO;
    }
    if st.full_emission {
        return e.radiance;
    }
    if params.mis == Mis::Off {
        return Vec3::ZERO;
    }
    weighed_emission(scene, s, st, params, e)
}

/// [`emission`] of the emitter `e` reached by a direction drawn by the reflection model: its MIS
/// share.
#[inline]
fn weighed_emission(scene: &Scene, s: &Surface, st: &PathState, params: &PathParams, e: Emitter) -> Vec3 {
    let light = &scene.lights[e.light as usize];
    // The density `unshadowed` drew this point with.
    let pdf = light.pdf_hit_with(st.from, s.it.p, s.ng, params.light_sampling());
    let light_pdf = pdf * params.light_choice(scene.lights.len());
    e.radiance * params.mis_weight(st.pdf, light_pdf)
}

/// The reflection model a path uses at `s`, around the normal on the viewer's side (a path
/// never leaks through a wall); whether it reflects anything; and the probability that the path
/// continues by the material's specular part. Inside a dielectric the path goes on by
/// reflection and refraction alone: its model is a lobe on the outside (see the module doc).
#[inline(always)]
fn model_and_delta(s: &Surface) -> (Bsdf, bool, f32) {
    let mut bsdf = s.bsdf;
    bsdf.n = s.ns;
    let lit = !bsdf.is_black();
    let p_delta = if !s.m.has_delta() {
        0.0
    } else if !lit || (!s.front && s.dielectric) {
        1.0
    } else {
        delta_share(s.m, &bsdf)
    };
    (bsdf, lit, p_delta)
}

/// The probability of continuing by the specular part of a material that also reflects light by
/// its model: the specular part's mean weight against the model's mean reflectance.
fn delta_share(m: &Material, bsdf: &Bsdf) -> f32 {
    let mean = |v: Vec3| (v.x + v.y + v.z) / 3.0;
    let specular =
        if matches!(m.kind, crate::material::MaterialKind::Dielectric { .. }) { 1.0 } else { mean(m.mirror) };
    let model = mean(bsdf.kd) + mean(bsdf.ks);
    if specular + model > 0.0 { specular / (specular + model) } else { 0.0 }
}

/// The density with which [`scatter`] draws `wi` by the reflection model (before the choice
/// between specular and model).
#[inline]
fn model_pdf(bsdf: &Bsdf, wo: Vec3, wi: Vec3, params: &PathParams) -> f32 {
    if params.importance { bsdf.pdf(wo, wi) } else { warp::pdf_uniform_hemisphere(bsdf.n.dot(wi)) }
}

/// One sample of every light, or of one chosen uniformly (`SampleOneLight`), seen from the
/// surface `s` at the path's vertex `v`.
fn next_event(
    scene: &Scene,
    s: &Surface,
    v: &Vertex,
    st: &PathState,
    params: &PathParams,
    ctx: &SampleCtx,
    stats: &mut RayStats,
) -> Vec3 {
    let n = scene.lights.len();
    if n == 0 {
        return Vec3::ZERO;
    }
    if !params.one_light {
        let mut l = Vec3::ZERO;
        for (i, light) in scene.lights.iter().enumerate() {
            let u = if light.needs_sample() { ctx.get_random(st.depth, FIRST_LIGHT + i as u32) } else { Vec2::ZERO };
            l += traced(scene, unshadowed(light, 1.0, s, v, st, params, u, stats));
        }
        return l;
    }
    let (k, u) = pick_light(ctx.get_random(st.depth, FIRST_LIGHT), n);
    let choice = params.light_choice(n);
    traced(scene, unshadowed(&scene.lights[k], choice, s, v, st, params, u, stats)) / choice
}

/// The light of `n` (at least one) that `SampleOneLight` samples by `u`: by its first coordinate,
/// which is then rescaled to stay uniform for the light.
#[inline(always)]
fn pick_light(u: Vec2, n: usize) -> (usize, Vec2) {
    let x = u.x * n as f32;
    let k = (x as usize).min(n - 1);
    (k, Vec2::new((x - k as f32).clamp(0.0, 1.0 - f32::EPSILON), u.y))
}

/// What a light sample brings: its value where nothing blocks its shadow ray.
#[inline(always)]
fn traced(scene: &Scene, sample: Option<Unshadowed>) -> Vec3 {
    match sample {
        Some(ls) if !scene.occluded(&ls.ray, ls.dist) => ls.value,
        _ => Vec3::ZERO,
    }
}

/// A light sample that brings `value` unless something blocks `ray` before `dist`.
#[derive(Debug, Clone, Copy)]
struct Unshadowed {
    ray: Ray,
    dist: f32,
    value: Vec3,
}

/// What one sample `u` of `light`, which next-event estimation samples with probability
/// `choice`, brings to the surface unless its shadow ray is blocked: `f L / pdf` and its MIS
/// weight (with the probability `v.p_model` that the path goes on by the model), before
/// dividing by `choice`. `None` where the sample brings nothing whatever the shadow ray finds
/// (it is then not traced, nor counted).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn unshadowed(
    light: &Light,
    choice: f32,
    s: &Surface,
    v: &Vertex,
    st: &PathState,
    params: &PathParams,
    u: Vec2,
    stats: &mut RayStats,
) -> Option<Unshadowed> {
    let origin = light_origin(s);
    let ls = light.sample_li_surface_with(s.it.p, origin, v.bsdf.n, u, params.light_sampling())?;
    brought(ls, origin, choice, s, v, st, params, stats)
}

/// What the light sample `ls`, drawn from `origin` (the surface's [`light_origin`]), brings:
/// [`unshadowed`] once the light is sampled (the path tracer's packets sample a light for all
/// their lanes at once).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn brought(
    ls: LightSample,
    origin: Vec3,
    choice: f32,
    s: &Surface,
    v: &Vertex,
    st: &PathState,
    params: &PathParams,
    stats: &mut RayStats,
) -> Option<Unshadowed> {
    if ls.wi.dot(s.ng) <= 0.0 {
        return None;
    }
    let bsdf = &v.bsdf;
    // A Lambertian model's value and density from one cosine: what eval and pdf work out.
    let cos = bsdf.n.dot(ls.wi);
    let f = match v.lambertian {
        Some(kd) if cos > 0.0 => kd * cos,
        Some(_) => return None,
        None => bsdf.eval(s.wo, ls.wi),
    };
    if f == Vec3::ZERO {
        return None;
    }
    stats.shadow_rays += 1;
    let w = if ls.delta || params.mis == Mis::Off {
        1.0
    } else {
        let model = match v.lambertian {
            Some(_) if params.importance => warp::pdf_cosine_hemisphere(cos),
            _ => model_pdf(bsdf, s.wo, ls.wi, params),
        };
        params.mis_weight(ls.pdf * choice, v.p_model * model)
    };
    Some(Unshadowed { ray: st.ray.spawn(origin, ls.wi), dist: ls.dist, value: f * ls.weight * w })
}

/// Where next-event estimation samples the lights from: off the surface on the viewer's side,
/// as far as its rounding needs (see Surface::offset).
#[inline(always)]
fn light_origin(s: &Surface) -> Vec3 {
    s.it.p + s.ng * s.offset
}

/// The path's next ray: by the specular part with probability `v.p_delta` (chosen by `choice`),
/// else by the reflection model, whose sample (dimension `DIRECTION` of the bounce) comes from
/// `direction`, called only then. `None` when the path ends here.
#[allow(clippy::too_many_arguments)]
#[inline]
fn scatter(
    s: &Surface,
    v: &Vertex,
    st: &PathState,
    params: &PathParams,
    choice: f32,
    ctx: &SampleCtx,
    direction: impl FnOnce() -> Vec2,
) -> Option<PathState> {
    let (bsdf, p_delta) = (&v.bsdf, v.p_delta);
    let depth = st.depth;
    let glossy = |event: u32| ctx.get_random(depth, event);
    if choice < p_delta {
        // The specular part (nothing at the last vertex, whose ray only weighs light samples):
        // one of its lobes, by weight.
        if v.last {
            return None;
        }
        let pick = (choice / p_delta).min(1.0 - f32::EPSILON);
        let (sample, lobe) = s.m.sample_delta(s.wo, s.ns, s.front, pick, glossy)?;
        let medium = if !lobe.transmitted {
            st.medium
        } else if s.front {
            s.m.medium()
        } else {
            None
        };
        let ray = s.spawn(&st.ray, lobe.wi, lobe.transmitted);
        let beta = st.beta * sample.f / (sample.pdf * p_delta);
        return Some(PathState {
            ray,
            beta,
            depth: depth + 1,
            full_emission: true,
            from: light_origin(s),
            normal: bsdf.n,
            pdf: 0.0,
            medium,
            cone: st.cone,
        });
    }
    let u = direction();
    let (wi, f, pdf) = if params.importance {
        let b = match v.lambertian {
            Some(kd) => lanes::sample_lambertian(bsdf.n, kd, u)?,
            None => bsdf.sample(s.wo, u)?,
        };
        (b.wi, b.f, b.pdf)
    } else {
        let wi = Frame::new(bsdf.n).to_world(warp::uniform_hemisphere(u));
        (wi, bsdf.eval(s.wo, wi), warp::pdf_uniform_hemisphere(1.0))
    };
    by_model(s, v, st, params, wi, f, pdf)
}

/// The path's next ray in the direction `wi` drawn by the reflection model (with its value `f`
/// and density `pdf`), chosen with probability `1 - v.p_delta`: [`scatter`]'s end (the path
/// tracer's packets draw the directions of Lambertian models for all their lanes at once).
#[inline(always)]
fn by_model(
    s: &Surface,
    v: &Vertex,
    st: &PathState,
    params: &PathParams,
    wi: Vec3,
    f: Vec3,
    pdf: f32,
) -> Option<PathState> {
    let (bsdf, p_model) = (&v.bsdf, 1.0 - v.p_delta);
    let depth = st.depth;
    // Directions below the geometric surface (a shading normal tilted past it) end the path.
    if wi.dot(s.ng) <= 0.0 || pdf <= 0.0 || f == Vec3::ZERO {
        return None;
    }
    let ray = s.spawn(&st.ray, wi, false);
    let beta = st.beta * f / (pdf * p_model);
    Some(PathState {
        ray,
        beta,
        depth: depth + 1,
        full_emission: !params.next_event,
        from: light_origin(s),
        normal: bsdf.n,
        pdf: pdf * p_model,
        medium: st.medium,
        cone: st.cone,
    })
}
