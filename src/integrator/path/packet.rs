//! The path tracer for a packet of camera samples (a pixel's samples, or eight neighbouring
//! pixels at one sample each: [`crate::render`]): the eight paths go on in lockstep, bounce by
//! bounce, so that each bounce's closest hits are found as one packet and each light's shadow
//! rays as another ([`Scene::intersect_packet`], [`Scene::occluded_packet`]), and each event's
//! samples are drawn for all lanes at once ([`LaneCtx::draw`]), as are the samples of a light
//! box ([`Light::sample_li_surface_with_lanes`]) and the directions of the lanes that go on by a
//! Lambertian model ([`sample_lambertian_lanes`]), while everything else runs lane by lane
//! through the code [`super::walk`] runs (`arrive`, `brought`, `survives`, `scatter`,
//! `by_model`), so each lane gathers what its path traced alone gathers, bit for bit (but where
//! a packet and a lone ray find two surfaces at exactly the same distance, on an edge, see
//! [`crate::render`]).
//!
//! Tracing a bounce's rays as a packet pays where they meet the same nodes: camera rays and
//! their light samples always, the later bounces only in small scenes, whose few nodes every ray
//! meets. In a scene of more than one object (a top-level BVH), or of one large mesh, the lanes
//! trace their rays alone after the first hit (measured in BENCH.md), but still go on in
//! lockstep, their samples drawn, lights sampled and directions chosen together. Whichever way
//! their rays are traced, the lanes stay in lockstep after the first bounce while at least
//! [`LOCKSTEP_LANES`] of them are live; the rest go on alone ([`walk`]). Splitting
//! (`SplittingFactor`) traces each lane alone from the start.

use super::{
    CHOICE, DIRECTION, FIRST_LIGHT, PathParams, PathState, Unshadowed, Vertex, arrive, brought, by_model, escaped,
    light_origin, max_depth, may_bring_emission, past_last, pick_light, roulette_at, scatter, start, survives, walk,
};
use crate::geometry::Ray;
use crate::geometry::packet::{LANES, RayPacket, lanes};
use crate::integrator::surface::Surface;
use crate::integrator::{LaneCtx, Options, RayStats};
use crate::light::{Light, LightSampling};
use crate::material::brdf::lanes::sample_lambertian_lanes;
use crate::sampling::Dim;
use crate::scene::Scene;
use glam::{Vec2, Vec3};

/// Scenes of one object (a merged mesh) and at most this many triangles trace every bounce's
/// rays as packets; others only the first's (see the module doc). The course's Cornell boxes have a few
/// dozen; veach-ajar, 380 thousand, is faster going on lane by lane (BENCH.md).
const LOCKSTEP_TRIANGLES: usize = 4096;

/// After the first bounce the lanes go on in lockstep while at least this many are live; the
/// last few go on alone ([`walk`]), whose bounce costs less than a packet's of few lanes. Under
/// Russian roulette, whose paths end one by one, keeping the last lanes in lockstep cost the
/// course Cornell box 11% of its time and veach-ajar 7% (BENCH-journal.md).
const LOCKSTEP_LANES: u32 = 4;

/// Radiance arriving along each active camera ray of `p`: [`super::camera_ray`] for each lane.
#[inline(always)]
pub fn camera_packet(
    scene: &Scene,
    p: &RayPacket,
    params: &PathParams,
    opts: &Options,
    ctx: &LaneCtx,
    stats: &mut RayStats,
) -> [Vec3; LANES] {
    let mut out = [Vec3::ZERO; LANES];
    if params.splitting > 1 {
        for i in lanes(p.active) {
            out[i] = super::camera_ray(scene, &p.rays[i], params, opts, &ctx.lane(i), stats);
        }
        return out;
    }
    let max_depth = max_depth(scene, params);
    // Whether the bounces after the first trace their rays as packets (see the module doc).
    let small = scene.objects.len() <= 1 && scene.triangle_count <= LOCKSTEP_TRIANGLES;
    let mut st: [PathState; LANES] = std::array::from_fn(|i| start(&p.rays[i], opts));
    let mut live = p.active;
    let mut depth = 0;
    while live != 0 && (depth == 0 || live.count_ones() >= LOCKSTEP_LANES) {
        let packets = depth == 0 || small;
        bounce(scene, &mut st, &mut live, &mut out, depth, max_depth, packets, params, opts, ctx, stats);
        depth += 1;
    }
    for i in lanes(live) {
        out[i] = walk(scene, st[i], out[i], params, opts, &ctx.lane(i), stats);
    }
    out
}

/// One bounce of the paths `live` (all at `depth`): what [`walk`]'s loop does once for each,
/// the closest hits and each light's shadow rays traced as packets (`packets`) or lane by lane.
/// Paths that end leave `live`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn bounce(
    scene: &Scene,
    st: &mut [PathState; LANES],
    live: &mut u32,
    out: &mut [Vec3; LANES],
    depth: u32,
    max_depth: u32,
    packets: bool,
    params: &PathParams,
    opts: &Options,
    ctx: &LaneCtx,
    stats: &mut RayStats,
) {
    if depth > max_depth {
        // The rays of the last vertices (see `Vertex::last`) that can meet an emitter.
        for i in lanes(*live) {
            if !may_bring_emission(scene, &st[i].ray) {
                *live &= !(1 << i);
            }
        }
        if *live == 0 {
            return;
        }
    }
    stats.rays += live.count_ones() as u64;
    // Camera rays start outside every dielectric: walk's culling condition for the packet.
    let cull = opts.cull_backfaces && depth == 0;
    let hits = if packets {
        scene.intersect_packet(&RayPacket::of(st.map(|s| s.ray), *live), cull)
    } else {
        let mut hits = [None; LANES];
        for i in lanes(*live) {
            hits[i] = scene.intersect(&st[i].ray, f32::INFINITY, cull);
        }
        hits
    };
    // Each hit lane's surface and vertex.
    let mut surfaces: [Option<Surface>; LANES] = [const { None }; LANES];
    let mut vertices: [Option<Vertex>; LANES] = [const { None }; LANES];
    let mut nee = 0u32;
    for i in lanes(*live) {
        let st = &mut st[i];
        let Some(hit) = &hits[i] else {
            out[i] += st.beta * escaped(scene, st, params);
            *live &= !(1 << i);
            continue;
        };
        if depth > max_depth {
            past_last(scene, st, hit, params, &mut out[i]);
            *live &= !(1 << i);
            continue;
        }
        let s = surfaces[i].insert(Surface::new(scene, &st.ray, hit, st.cone));
        match arrive(scene, st, s, hit.t, max_depth, params, &mut out[i]) {
            Some(v) => {
                nee |= (v.nee as u32) << i;
                vertices[i] = Some(v);
            }
            None => *live &= !(1 << i),
        }
    }
    // A bounce's samples of one event for every lane at once (each lane's own draw, bit for bit)
    // are `ctx.draw(Dim::bounce(depth, event))`: called here, not through a closure, which would
    // be compiled for the baseline CPU apart from the AVX2 tile loop (see `NeeLanes::sample`).
    if nee != 0 {
        let mut direct = [Vec3::ZERO; LANES];
        let n = scene.lights.len();
        // Where each lane samples the lights from, for all lanes at once.
        let (mut p, mut origin, mut normal) = ([Vec3::ZERO; LANES], [Vec3::ZERO; LANES], [Vec3::ZERO; LANES]);
        for i in lanes(nee) {
            let s = live_lane(&surfaces, i);
            (p[i], origin[i], normal[i]) = (s.it.p, light_origin(s), live_lane(&vertices, i).bsdf.n);
        }
        let at = NeeLanes {
            p,
            origin,
            normal,
            how: params.light_sampling(),
            surfaces: &surfaces,
            vertices: &vertices,
            st,
            params,
        };
        if !params.one_light {
            // One set of shadow rays for every light: each light's sample sets its lanes anew.
            let mut shadows = Shadows::NONE;
            for (k, light) in scene.lights.iter().enumerate() {
                let u = if light.needs_sample() {
                    ctx.draw(Dim::bounce(depth, FIRST_LIGHT + k as u32))
                } else {
                    [Vec2::ZERO; LANES]
                };
                shadows.mask = 0;
                at.sample(light, nee, 1.0, &u, &mut shadows, stats);
                let unblocked = shadows.unblocked(scene, packets);
                for i in lanes(unblocked) {
                    direct[i] += shadows.value[i];
                }
            }
        } else if n > 0 {
            let choice = params.light_choice(n);
            let u = ctx.draw(Dim::bounce(depth, FIRST_LIGHT));
            let picks = u.map(|u| pick_light(u, n));
            let mut shadows = Shadows::NONE;
            // Each light once, for the lanes that chose it.
            let mut left = nee;
            while left != 0 {
                let k = picks[left.trailing_zeros() as usize].0;
                let mask = lanes(left).filter(|&i| picks[i].0 == k).fold(0u32, |m, i| m | 1 << i);
                at.sample(&scene.lights[k], mask, choice, &picks.map(|p| p.1), &mut shadows, stats);
                left &= !mask;
            }
            let unblocked = shadows.unblocked(scene, packets);
            for i in lanes(nee) {
                let lit = if unblocked >> i & 1 == 1 { shadows.value[i] } else { Vec3::ZERO };
                direct[i] = lit / choice;
            }
        }
        for i in lanes(nee) {
            out[i] += st[i].beta * direct[i];
        }
    }
    // The last vertices send no ray on (but with MIS, see `Vertex::last`).
    for i in lanes(*live) {
        if live_lane(&vertices, i).at_end {
            *live &= !(1 << i);
        }
    }
    let roulette = roulette_at(depth, params);
    // The choice's numbers, drawn only where they decide something (as walk does).
    let mut choices = roulette;
    for i in lanes(*live) {
        choices |= live_lane(&vertices, i).p_delta > 0.0;
    }
    let choice = if choices { ctx.draw(Dim::bounce(depth, CHOICE)) } else { [Vec2::ONE; LANES] };
    let directions = if *live != 0 { ctx.draw(Dim::bounce(depth, DIRECTION)) } else { [Vec2::ZERO; LANES] };
    // The lanes that go on by a Lambertian model (importance-sampled) draw their directions
    // together; the others, and the specular events, lane by lane as walk does.
    let (mut lambertian, mut normal, mut kd) = (0u32, [Vec3::ZERO; LANES], [Vec3::ZERO; LANES]);
    let mut picked = [0.0f32; LANES];
    for i in lanes(*live) {
        let v = live_lane(&vertices, i);
        let u = if v.p_delta > 0.0 || roulette { choice[i] } else { Vec2::ONE };
        if roulette && !survives(&mut st[i], u) {
            *live &= !(1 << i);
            continue;
        }
        picked[i] = u.x;
        if let (true, false, Some(k)) = (params.importance, u.x < v.p_delta, v.lambertian) {
            (normal[i], kd[i]) = (v.bsdf.n, k);
            lambertian |= 1 << i;
        }
    }
    let drawn =
        if lambertian != 0 { sample_lambertian_lanes(lambertian, &normal, &kd, &directions) } else { [None; LANES] };
    for i in lanes(*live) {
        let v = live_lane(&vertices, i);
        let next = if lambertian >> i & 1 == 1 {
            // (A match, not `and_then`, whose closure is compiled for the baseline CPU.)
            match drawn[i] {
                Some(b) => by_model(live_lane(&surfaces, i), v, &st[i], params, b.wi, b.f, b.pdf),
                None => None,
            }
        } else {
            scatter(live_lane(&surfaces, i), v, &st[i], params, picked[i], &ctx.lane(i), || directions[i])
        };
        match next {
            Some(next) => st[i] = next,
            None => *live &= !(1 << i),
        }
    }
}

/// Lane `i`'s entry of one of a bounce's per-lane arrays (surfaces, vertices), which every live
/// lane has. (A function, not a closure: closures over these arrays fell out of line, compiled
/// for the baseline CPU and called from the AVX2 tile loop at every use; see `NeeLanes::sample`.)
#[inline(always)]
fn live_lane<T>(entries: &[Option<T>; LANES], i: usize) -> &T {
    entries[i].as_ref().expect("a live lane has a surface and a vertex")
}

/// Where a packet's lanes sample the lights from (next-event estimation at one bounce): their
/// points, the points their shadow rays leave from, their models' normals, and their surfaces
/// and vertices.
struct NeeLanes<'s, 'a> {
    p: [Vec3; LANES],
    origin: [Vec3; LANES],
    normal: [Vec3; LANES],
    how: LightSampling,
    surfaces: &'s [Option<Surface<'a>>; LANES],
    vertices: &'s [Option<Vertex>; LANES],
    st: &'s [PathState; LANES],
    params: &'s PathParams,
}

impl NeeLanes<'_, '_> {
    /// The samples of `light` (chosen with probability `choice`) for the lanes of `mask`, each
    /// drawn with its own `u`, and what each brings unless its shadow ray is blocked, set in
    /// `into`. (A method, not a closure: a closure is compiled for the baseline CPU, apart from
    /// the AVX2 build of the tile loop that an inlined method joins; as a closure this ran 26%
    /// of the course Cornell box's instructions, in baseline code.)
    #[inline(always)]
    fn sample(
        &self,
        light: &Light,
        mask: u32,
        choice: f32,
        u: &[Vec2; LANES],
        into: &mut Shadows,
        stats: &mut RayStats,
    ) {
        let drawn = light.sample_li_surface_with_lanes(mask, &self.p, &self.origin, &self.normal, u, self.how);
        for i in lanes(drawn.mask) {
            let ls = drawn.get(i).expect("a lane of the mask has a sample");
            let (s, v) = (live_lane(self.surfaces, i), live_lane(self.vertices, i));
            if let Some(shadow) = brought(ls, self.origin[i], choice, s, v, &self.st[i], self.params, stats) {
                into.set(i, shadow);
            }
        }
    }
}

/// The shadow rays of a packet's light samples (the lanes of `mask`; the others hold no meaning),
/// each with what its sample brings where nothing blocks it ([`Unshadowed`], kept lane-wise for
/// the packet).
#[derive(Clone, Copy)]
struct Shadows {
    mask: u32,
    rays: [Ray; LANES],
    dist: [f32; LANES],
    value: [Vec3; LANES],
}

impl Shadows {
    /// No lane has a shadow ray.
    const NONE: Shadows = Shadows {
        mask: 0,
        rays: [Ray { o: Vec3::ZERO, d: Vec3::Z, time: 0.0 }; LANES],
        dist: [0.0; LANES],
        value: [Vec3::ZERO; LANES],
    };

    #[inline(always)]
    fn set(&mut self, i: usize, s: Unshadowed) {
        (self.rays[i], self.dist[i], self.value[i]) = (s.ray, s.dist, s.value);
        self.mask |= 1 << i;
    }

    /// The lanes whose shadow rays nothing blocks, traced as one packet (`packets`) or lane by lane.
    #[inline(always)]
    fn unblocked(&self, scene: &Scene, packets: bool) -> u32 {
        if self.mask == 0 {
            return 0;
        }
        if !packets {
            return lanes(self.mask)
                .filter(|&i| !scene.occluded(&self.rays[i], self.dist[i]))
                .fold(0, |m, i| m | 1 << i);
        }
        self.mask & !scene.occluded_packet(&RayPacket::of(self.rays, self.mask), &self.dist)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrator::path::Mis;
    use crate::sampling::{Sampler, SamplerKind};
    use crate::scene::{GeometryCache, build, load};
    use std::path::Path;

    /// A glossy floor and a Lambertian wall lit by a point light, a square area light and a light
    /// quad, with a glass sphere (its lobe and absorption too) and a mirror sphere; `moving` blurs the mirror
    /// sphere's motion, which keeps it out of the merged mesh (a scene of several objects).
    fn scene(moving: bool) -> Scene {
        let blur = if moving { r#", "MotionBlur": "0 0.2 0""# } else { "" };
        let vertices = "-3 0 -3  -3 0 3  3 0 3  3 0 -3  -3 0 -3  3 0 -3  3 4 -3  -3 4 -3  \
            -2 3 -2  2 3 -2  2 3 2  -2 3 2  -0.8 0.7 0  0.9 0.6 -0.5";
        let json = format!(
            r#"{{"Scene": {{"MaxRecursionDepth": "4",
            "Cameras": {{"Camera": {{"_id": "1", "Position": "0 1.5 4", "Gaze": "0 -0.2 -1", "Up": "0 1 0",
                "NearPlane": "-1 1 -1 1", "NearDistance": "1", "ImageResolution": "8 8", "ImageName": "p.exr"}}}},
            "Lights": {{"PointLight": {{"_id": "1", "Position": "1 2.5 1", "Intensity": "8 8 8"}},
                "AreaLight": {{"_id": "2", "Position": "-1.5 2 0.5", "Normal": "0.5 -1 0", "Size": "0.8", "Radiance": "3 3 3"}}}},
            "Materials": {{"Material": [
                {{"_id": "1", "DiffuseReflectance": "0.5 0.4 0.3", "SpecularReflectance": "0.2 0.2 0.2", "PhongExponent": "20"}},
                {{"_id": "2", "_type": "dielectric", "DiffuseReflectance": "0 0 0", "SpecularReflectance": "0.3 0.3 0.3",
                  "PhongExponent": "50", "RefractionIndex": "1.5", "AbsorptionCoefficient": "0.1 0.2 0.3"}},
                {{"_id": "3", "_type": "mirror", "DiffuseReflectance": "0.1 0.1 0.1", "MirrorReflectance": "0.8 0.8 0.8"}},
                {{"_id": "4", "DiffuseReflectance": "0 0 0"}},
                {{"_id": "5", "DiffuseReflectance": "0.6 0.6 0.5"}}]}},
            "VertexData": {{"_data": "{vertices}"}},
            "Objects": {{
                "Mesh": [{{"_id": "1", "Material": "1", "Faces": {{"_data": "1 2 3 1 3 4"}}}},
                         {{"_id": "2", "Material": "5", "Faces": {{"_data": "5 6 7 5 7 8"}}}}],
                "LightMesh": {{"_id": "3", "Material": "4", "Radiance": "2 2 2", "Faces": {{"_data": "9 10 11 9 11 12"}}}},
                "Sphere": [{{"_id": "1", "Material": "2", "Center": "13", "Radius": "0.7"}},
                           {{"_id": "2", "Material": "3", "Center": "14", "Radius": "0.6"{blur}}}]}}}}}}"#
        );
        let desc = load::load_bytes(json.as_bytes(), Path::new("packet.json")).expect("loads");
        build(&desc, &GeometryCache::new()).expect("builds").0
    }

    #[test]
    fn packets_of_paths_gather_what_each_path_gathers_alone_bit_for_bit() {
        let opts = Options { cull_backfaces: false, clamp: None, cone_spread: 0.0 };
        let p = PathParams::default();
        let nee = PathParams { next_event: true, importance: true, ..p };
        let params = [
            p,
            PathParams { importance: true, ..p },
            nee,
            PathParams { mis: Mis::Power, ..nee },
            PathParams { mis: Mis::Balance, russian_roulette: true, min_depth: 1, ..nee },
            PathParams { mis: Mis::Power, one_light: true, russian_roulette: true, ..nee },
            PathParams { splitting: 3, ..nee },
        ];
        for moving in [false, true] {
            let scene = scene(moving);
            // Both ways of going on after the first bounce are tested: in lockstep (one object)
            // and lane by lane (several).
            assert_eq!(scene.objects.len() > 1, moving);
            let sampler = Sampler::new(SamplerKind::Sobol, 64, 3);
            let o = Vec3::new(0.0, 1.5, 4.0);
            for params in params {
                let mut stats = (RayStats::default(), RayStats::default());
                let mut lit = 0;
                for pixel in 0..48u32 {
                    // A pixel's eight samples: directions spread over the view, not all lanes live.
                    let rays: [Ray; LANES] = std::array::from_fn(|i| {
                        let (x, y) = ((pixel % 8) as f32 / 4.0 - 1.0, (pixel / 8) as f32 / 4.0 - 1.0);
                        Ray::new(o, Vec3::new(x + 0.03 * i as f32, y - 0.2 - 0.02 * i as f32, -1.0))
                    });
                    let active = if pixel % 5 == 0 { 0b1011_0110 } else { 0xff };
                    let ctx = LaneCtx::pixel(&sampler, pixel * 7919, 16 * (pixel % 4));
                    let packet =
                        camera_packet(&scene, &RayPacket::new(&rays, active), &params, &opts, &ctx, &mut stats.0);
                    for i in 0..LANES {
                        let alone = if active >> i & 1 == 1 {
                            super::super::camera_ray(&scene, &rays[i], &params, &opts, &ctx.lane(i), &mut stats.1)
                        } else {
                            Vec3::ZERO
                        };
                        let bits = |v: Vec3| v.to_array().map(f32::to_bits);
                        assert_eq!(
                            bits(packet[i]),
                            bits(alone),
                            "{params:?}, moving {moving}, pixel {pixel}, lane {i}"
                        );
                        lit += (alone != Vec3::ZERO) as u32;
                    }
                }
                // The same rays traced and counted; samples gather light (a tenth of them without NEE).
                assert_eq!(stats.0, stats.1, "{params:?}");
                assert!(lit > 20, "{params:?}: {lit} samples lit");
            }
        }
    }
}
