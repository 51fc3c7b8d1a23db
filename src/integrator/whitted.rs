//! The course's recursive ray tracing model (HW1-HW3).
//!
//! At a hit: `L = ka*Ia + sum over visible point lights of (kd*max(0, n.l) + ks*max(0, n.h)^p) * I/d^2`,
//! plus, below `MaxRecursionDepth` bounces, `km * L(reflected)` for mirrors, `Fr * km * L(reflected)`
//! for conductors, and `Fr * L(reflected) + (1 - Fr) * L(refracted)` for dielectrics (total
//! internal reflection keeps only the reflected part). Light travelling a distance `x` inside a
//! dielectric is attenuated by `exp(-c*x)` (Beer's law). Camera rays that hit nothing see the
//! background colour; secondary rays that hit nothing bring back black. Normals are turned to
//! face the incoming ray; secondary rays start `ShadowRayEpsilon` off the surface along the
//! geometric normal, on the side they leave towards.

use super::RayStats;
use crate::geometry::Ray;
use crate::light::Light;
use crate::material::{MaterialKind, fresnel};
use crate::scene::Scene;
use glam::Vec3;

/// Options of the integrator.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Options {
    /// Ignore back faces for camera rays (never for shadow rays or rays inside dielectrics).
    pub cull_backfaces: bool,
}

/// Radiance arriving along a camera ray.
pub fn camera_ray(scene: &Scene, ray: &Ray, opts: &Options, stats: &mut RayStats) -> Vec3 {
    trace(scene, ray, 0, None, opts, stats)
}

#[inline]
fn reflect(d: Vec3, n: Vec3) -> Vec3 {
    d - 2.0 * d.dot(n) * n
}

/// `medium` is the absorption coefficient of the dielectric the ray travels through, if any.
fn trace(scene: &Scene, ray: &Ray, depth: u32, medium: Option<Vec3>, opts: &Options, stats: &mut RayStats) -> Vec3 {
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
    // Direct lighting uses the surface's own shading normal, not one turned towards the viewer:
    // a surface seen from behind is lit by the lights on its other side, as in the course's
    // renderers (the HW1 references agree by up to 4 dB more this way). Dielectrics, whose two
    // sides are distinct media, use the normal on the viewer's side.
    let ns_light = if matches!(m.kind, MaterialKind::Dielectric { .. }) { ns } else { it.ns };
    let eps = scene.settings.shadow_epsilon;
    let above = it.p + ng * eps;
    // Shadow rays leave along the shading normal: on smooth meshes near the terminator, leaving
    // along the geometric normal makes them hit the neighbouring faces (the course references
    // match this choice by 15 to 18 dB on the smooth HW1 scenes).
    let sh_origin = it.p + ns_light * eps;

    // The inner side of a dielectric gets no ambient term (the HW1 glass references match this
    // by 20 dB over adding it); other surfaces a ray meets inside a medium do.
    let inner_side = medium.is_some() && matches!(m.kind, MaterialKind::Dielectric { .. });
    let mut l = if inner_side { Vec3::ZERO } else { m.ambient * scene.ambient };
    for light in &scene.lights {
        match *light {
            Light::Point { position, intensity } => {
                let to = position - sh_origin;
                let d2 = to.length_squared();
                let dist = d2.sqrt();
                let wi = to / dist;
                if ns_light.dot(wi) <= 0.0 {
                    continue;
                }
                stats.shadow_rays += 1;
                if scene.occluded(&Ray::new(sh_origin, wi), dist) {
                    continue;
                }
                l += m.blinn_phong(ns_light, wo, wi, intensity / d2);
            }
        }
    }

    if depth < scene.settings.max_recursion_depth {
        let reflected = || Ray::new(above, reflect(ray.d, ns).normalize());
        match m.kind {
            MaterialKind::Plain => {}
            MaterialKind::Mirror => {
                l += m.mirror * trace(scene, &reflected(), depth + 1, medium, opts, stats);
            }
            MaterialKind::Conductor { eta, k } => {
                let fr = fresnel::conductor(ns.dot(wo), eta, k);
                l += m.mirror * fr * trace(scene, &reflected(), depth + 1, medium, opts, stats);
            }
            MaterialKind::Dielectric { eta, absorption } => {
                let (n1, n2) = if front { (1.0, eta) } else { (eta, 1.0) };
                let cos_i = ns.dot(wo).max(0.0);
                match fresnel::dielectric(cos_i, n1, n2) {
                    Some((fr, cos_t)) => {
                        let ratio = n1 / n2;
                        let t_dir = (ray.d * ratio + ns * (ratio * cos_i - cos_t)).normalize();
                        let refracted = Ray::new(it.p - ng * eps, t_dir);
                        // Entering the object puts the ray in its medium; leaving puts it in air.
                        let inner = if front { Some(absorption) } else { None };
                        l += fr * trace(scene, &reflected(), depth + 1, medium, opts, stats);
                        l += (1.0 - fr) * trace(scene, &refracted, depth + 1, inner, opts, stats);
                    }
                    None => l += trace(scene, &reflected(), depth + 1, medium, opts, stats),
                }
            }
        }
    }
    if let Some(c) = medium {
        l *= (-c * hit.t).exp();
    }
    l
}
