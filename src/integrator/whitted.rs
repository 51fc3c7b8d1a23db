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

use super::RayStats;
use crate::geometry::Ray;
use crate::light::Light;
use crate::material::{Material, MaterialKind, fresnel};
use crate::sampling::{Dim, Sampler};
use crate::scene::Scene;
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
    let it = scene.interaction(ray, &hit);
    let m = &scene.materials[it.material as usize];
    let wo = -ray.d;
    let front = it.ng.dot(wo) >= 0.0;
    let (ng, ns) = if front { (it.ng, it.ns) } else { (-it.ng, -it.ns) };
    let eps = scene.settings.shadow_epsilon;
    let dielectric = matches!(m.kind, MaterialKind::Dielectric { .. });

    // The inner side of a dielectric gets no ambient term (the HW1 glass references match this
    // by 20 dB over adding it); other surfaces a ray meets inside a medium do.
    let mut l = if medium.is_some() && dielectric { Vec3::ZERO } else { m.ambient * scene.ambient };
    // Direct lighting uses the surface's own shading normal, not one turned towards the viewer:
    // a surface seen from behind is lit by the lights on its other side, as in the course's
    // renderers (the HW1 references agree by up to 4 dB more this way). Dielectrics, whose two
    // sides are distinct media, use the normal on the viewer's side.
    let ns_light = if dielectric { ns } else { it.ns };
    l += direct(scene, ray, m, it.p + ns_light * eps, ns_light, wo, depth, ctx, stats);

    if depth < scene.settings.max_recursion_depth {
        let above = it.p + ng * eps;
        let reflected = || {
            let d = perturb(reflect(ray.d, ns).normalize(), m.roughness, ctx.get(depth, GLOSSY_REFLECTION));
            ray.spawn(above, d)
        };
        match m.kind {
            MaterialKind::Plain => {}
            MaterialKind::Mirror => {
                l += m.mirror * trace(scene, &reflected(), depth + 1, medium, opts, ctx, stats);
            }
            MaterialKind::Conductor { eta, k } => {
                let fr = fresnel::conductor(ns.dot(wo), eta, k);
                l += m.mirror * fr * trace(scene, &reflected(), depth + 1, medium, opts, ctx, stats);
            }
            MaterialKind::Dielectric { eta, absorption } => {
                let (n1, n2) = if front { (1.0, eta) } else { (eta, 1.0) };
                let cos_i = ns.dot(wo).max(0.0);
                match fresnel::dielectric(cos_i, n1, n2) {
                    Some((fr, cos_t)) => {
                        let ratio = n1 / n2;
                        let t_dir = (ray.d * ratio + ns * (ratio * cos_i - cos_t)).normalize();
                        let t_dir = perturb(t_dir, m.roughness, ctx.get(depth, GLOSSY_REFRACTION));
                        let refracted = ray.spawn(it.p - ng * eps, t_dir);
                        // Entering the object puts the ray in its medium; leaving puts it in air.
                        let inner = if front { Some(absorption) } else { None };
                        l += fr * trace(scene, &reflected(), depth + 1, medium, opts, ctx, stats);
                        l += (1.0 - fr) * trace(scene, &refracted, depth + 1, inner, opts, ctx, stats);
                    }
                    None => l += trace(scene, &reflected(), depth + 1, medium, opts, ctx, stats),
                }
            }
        }
    }
    if let Some(c) = medium {
        l *= (-c * hit.t).exp();
    }
    l
}

/// Blinn-Phong lighting from every light that `origin` (the shading point, already offset along
/// `n`) sees.
#[allow(clippy::too_many_arguments)]
fn direct(
    scene: &Scene,
    ray: &Ray,
    m: &Material,
    origin: Vec3,
    n: Vec3,
    wo: Vec3,
    depth: u32,
    ctx: &SampleCtx,
    stats: &mut RayStats,
) -> Vec3 {
    let mut l = Vec3::ZERO;
    // Mirrors and glass usually reflect no light directly (zero diffuse and specular): their
    // shadow rays would only ever be multiplied by zero.
    if m.diffuse == Vec3::ZERO && m.specular == Vec3::ZERO {
        return l;
    }
    for (i, light) in scene.lights.iter().enumerate() {
        let target = match light {
            Light::Point { position, .. } => *position,
            Light::Area(a) => a.point(ctx.get(depth, FIRST_LIGHT + i as u32)),
        };
        let to = target - origin;
        let d2 = to.length_squared();
        let dist = d2.sqrt();
        let wi = to / dist;
        if n.dot(wi) <= 0.0 || !wi.is_finite() {
            continue;
        }
        stats.shadow_rays += 1;
        if scene.occluded(&ray.spawn(origin, wi), dist) {
            continue;
        }
        let e = match light {
            Light::Point { intensity, .. } => *intensity / d2,
            Light::Area(a) => a.contribution(wi, d2),
        };
        l += m.blinn_phong(n, wo, wi, e);
    }
    l
}
