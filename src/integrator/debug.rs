//! Debug integrators: views of a scene that show what its first hits are made of, for finding
//! why an image looks wrong (flipped normals, a material on the wrong object, light leaks).
//! Values are in the course's 0-255 units, so PNGs show them directly.

use super::surface::Surface;
use super::{LaneCtx, Options, RayStats};
use crate::geometry::packet::{LANES, RayPacket, lanes};
use crate::sampling::warp::{Frame, cosine_hemisphere};
use crate::scene::Scene;
use glam::Vec3;

/// The first hit of every active lane, shaded by `shade` (misses are black).
#[inline(always)]
fn first_hits(
    scene: &Scene,
    p: &RayPacket,
    opts: &Options,
    stats: &mut RayStats,
    mut shade: impl FnMut(usize, &Surface, &mut RayStats) -> Vec3,
) -> [Vec3; LANES] {
    stats.rays += p.active.count_ones() as u64;
    let hits = scene.intersect_packet(p, opts.cull_backfaces);
    let mut out = [Vec3::ZERO; LANES];
    for i in lanes(p.active) {
        if let Some(h) = &hits[i] {
            out[i] = shade(i, &Surface::new(scene, &p.rays[i], h, opts.camera_cone()), stats);
        }
    }
    out
}

/// The shading normal on the viewer's side as `255 * (n + 1) / 2`.
pub fn normal_packet(scene: &Scene, p: &RayPacket, opts: &Options, stats: &mut RayStats) -> [Vec3; LANES] {
    first_hits(scene, p, opts, stats, |_, s, _| (s.ns + Vec3::ONE) * 127.5)
}

/// The diffuse reflectance (`DiffuseReflectance`, 0-1) as `255 * kd`.
pub fn albedo_packet(scene: &Scene, p: &RayPacket, opts: &Options, stats: &mut RayStats) -> [Vec3; LANES] {
    first_hits(scene, p, opts, stats, |_, s, _| s.bsdf.kd * 255.0)
}

/// The distance to the hit as `255 * (1 - 0.9 t / D)`, `D` the diagonal of the scene's finite
/// objects (at least 1e-3).
pub fn depth_packet(scene: &Scene, p: &RayPacket, opts: &Options, stats: &mut RayStats) -> [Vec3; LANES] {
    let far = scene_size(scene);
    let hits = scene.intersect_packet(p, opts.cull_backfaces);
    stats.rays += p.active.count_ones() as u64;
    std::array::from_fn(|i| match &hits[i] {
        Some(h) if p.active & (1 << i) != 0 => Vec3::splat(255.0 * (1.0 - 0.9 * h.t / far).max(0.0)),
        _ => Vec3::ZERO,
    })
}

/// The texture coordinates as `255 * (fract(u), fract(v), 0)`.
pub fn uv_packet(scene: &Scene, p: &RayPacket, opts: &Options, stats: &mut RayStats) -> [Vec3; LANES] {
    let hits = scene.intersect_packet(p, opts.cull_backfaces);
    stats.rays += p.active.count_ones() as u64;
    std::array::from_fn(|i| match &hits[i] {
        Some(h) if p.active & (1 << i) != 0 => scene.uv_geometry(&p.rays[i], h).uv.fract().extend(0.0) * 255.0,
        _ => Vec3::ZERO,
    })
}

/// A colour per material of the built scene ([`crate::aov::palette`]): per object of the file
/// in a scene built with object ids ([`crate::aov::tag_objects`]).
pub fn objects_packet(scene: &Scene, p: &RayPacket, opts: &Options, stats: &mut RayStats) -> [Vec3; LANES] {
    first_hits(scene, p, opts, stats, |_, s, _| Vec3::from_array(crate::aov::palette(s.it.material).map(f32::from)))
}

/// The diagonal of the scene's finite objects (at least 1e-3; 1 for a scene of planes only).
fn scene_size(scene: &Scene) -> f32 {
    let bounds = scene.tlas.bounds();
    if bounds.is_empty() { 1.0 } else { (bounds.max - bounds.min).length().max(1e-3) }
}

/// 255 where a cosine-weighted direction above the hit is open for a tenth of the scene's
/// diagonal, 0 where it is blocked: averaged over a pixel's samples, the open share.
pub fn ao_packet(scene: &Scene, p: &RayPacket, opts: &Options, ctx: &LaneCtx, stats: &mut RayStats) -> [Vec3; LANES] {
    let bounds = scene.tlas.bounds();
    let reach = if bounds.is_empty() { 1.0 } else { 0.1 * (bounds.max - bounds.min).length().max(1e-3) };
    first_hits(scene, p, opts, stats, |i, s, stats| {
        let u = ctx.lane(i).get_random(0, 0);
        let wi = Frame::new(s.ns).to_world(cosine_hemisphere(u));
        stats.shadow_rays += 1;
        let ray = s.spawn(&p.rays[i], wi, false);
        if scene.occluded(&ray, reach) { Vec3::ZERO } else { Vec3::splat(255.0) }
    })
}

#[cfg(test)]
mod tests {
    use super::super::{Integrator, PathParams};

    #[test]
    fn every_integrator_has_a_name_that_finds_it() {
        for i in Integrator::ALL {
            assert_eq!(Integrator::by_name(i.name()), Some(i));
        }
        assert_eq!(Integrator::by_name("path"), Some(Integrator::Path(PathParams::RECOMMENDED)));
        assert_eq!(Integrator::by_name("bidirectional"), None);
    }
}
