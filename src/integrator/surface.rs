//! A hit as shading sees it: the surface interaction, its material and reflection model, and
//! which side of the surface the viewer is on. Every integrator starts from one.

use crate::geometry::Ray;
use crate::geometry::interaction::UvGeometry;
use crate::geometry::object::Shape;
use crate::material::{Bsdf, Material, MaterialKind};
use crate::scene::{Hit, Scene, SurfaceInteraction};
use crate::texture::footprint::uv_footprint;
use crate::texture::{Decal, Lookup, RayCone};
use glam::Vec3;

/// What shading needs of a hit.
pub struct Surface<'a> {
    pub it: SurfaceInteraction,
    pub m: &'a Material,
    /// Towards the viewer.
    pub wo: Vec3,
    /// Whether the viewer is on the surface's front side.
    pub front: bool,
    /// Normals on the viewer's side.
    pub ng: Vec3,
    pub ns: Vec3,
    /// Whether the surface separates two media (a dielectric).
    pub dielectric: bool,
    /// The reflection model for light from the lights, around [`Surface::light_normal`].
    pub bsdf: Bsdf,
    /// The ambient term outside dielectrics (`ka * Ia`; what a `replace_all` texture paints).
    ambient: Vec3,
    /// How far off the surface rays leave: `ShadowRayEpsilon`, or more where the hit point's
    /// own rounding is larger (see [`origin_error`]).
    pub offset: f32,
}

/// The footprint in uv of a cone arriving along `ray` (at the hit, `cone`) at a surface of
/// geometric normal `ng` ([`uv_footprint`]). Out of line, so that the hits of materials without
/// trilinear maps, which skip it, never work it out ahead of the branch.
#[cold]
#[inline(never)]
fn footprint(cone: RayCone, ray: &Ray, ng: Vec3, g: &UvGeometry) -> f32 {
    uv_footprint(cone.width, ray.d, ng, g.dpdu, g.dpdv)
}

/// A bound on how far the f32 hit point `o + t*d` of a ray from `o` may lie off the true
/// surface, relative to its coordinates: the rounding of the product and the sum (about an ulp
/// of `|o|` and of `|p|`), of `t` itself (a few ulps of `t*|d| <= |o| + |p|`; spheres solve for
/// `t` in f64, and planes whose f32 test would lose more go to f64, see
/// [`crate::geometry::plane::Plane::intersect`]), and of the offset point (an ulp of `|p|`
/// more), with a margin.
const ORIGIN_ERROR: f32 = 4.0 * f32::EPSILON;

/// How far off the surface a secondary ray must start so that it cannot meet the surface it
/// leaves: the rounding of the hit point `p` of a ray from `o` (see [`ORIGIN_ERROR`]), from the
/// largest coordinates (no square root). Below `ShadowRayEpsilon` 1e-3 wherever `|o| + |p|`
/// stays under about 2000 (the course's scenes but for far hits on their infinite planes; their
/// images are unchanged); far from the origin, where an ulp of a coordinate outgrows the epsilon
/// (4e-3 at 50 000), it keeps rays from starting inside the surface they leave (shadow acne:
/// isolated dark pixels on lit surfaces, bright ones in mirrors), for every shape.
#[inline(always)]
pub fn origin_error(o: Vec3, p: Vec3) -> f32 {
    (max_abs(o) + max_abs(p)) * ORIGIN_ERROR
}

/// The largest coordinate in size, by plain comparisons (`f32::max` pays for NaN rules that a
/// bound does not need).
#[inline(always)]
fn max_abs(v: Vec3) -> f32 {
    let a = v.abs();
    let m = if a.x > a.y { a.x } else { a.y };
    if m > a.z { m } else { a.z }
}

impl<'a> Surface<'a> {
    /// The surface `ray` meets at `hit`; `cone` is the ray's cone where it starts (read by
    /// trilinear textures only; the cone rays leaving the surface start with is
    /// `cone.at(hit.t)`).
    #[inline(always)]
    pub fn new(scene: &'a Scene, ray: &Ray, hit: &Hit, cone: RayCone) -> Self {
        let it = scene.interaction(ray, hit);
        let m = &scene.materials[it.material as usize];
        let wo = -ray.d;
        let front = it.ng.dot(wo) >= 0.0;
        let (ng, ns) = if front { (it.ng, it.ns) } else { (-it.ng, -it.ns) };
        let dielectric = matches!(m.kind, MaterialKind::Dielectric { .. });
        // The normal direct lighting uses: the surface's own shading normal, not one turned
        // towards the viewer, so that a surface seen from behind is lit by the lights on its
        // other side, as in the course's renderers (the HW1 references agree by up to 4 dB more
        // this way). Dielectrics, whose two sides are distinct media, use the normal on the
        // viewer's side.
        let light_normal = if dielectric { ns } else { it.ns };
        let bsdf = m.bsdf(light_normal);
        let ambient = m.ambient * scene.ambient;
        let (eps, err) = (scene.settings.shadow_epsilon, origin_error(ray.o, it.p));
        let offset = if err > eps { err } else { eps };
        // (Written out in each arm, the untextured surface is built where the caller keeps it:
        // built once for both, and handed to `textured`, it was built aside and copied out, a
        // call to `memcpy` at every hit.)
        match m.textures {
            None => Surface { it, m, wo, front, ng, ns, dielectric, bsdf, ambient, offset },
            Some(set) => Surface { it, m, wo, front, ng, ns, dielectric, bsdf, ambient, offset }
                .textured(scene, ray, hit, set, cone),
        }
    }

    /// [`Surface::new`] for a material with textures (kept out of the untextured path): the
    /// colour maps resolve kd and ks, a normal or bump map replaces the shading normal, and a
    /// `replace_all` map paints the surface.
    #[cold]
    #[inline(never)]
    fn textured(mut self, scene: &'a Scene, ray: &Ray, hit: &Hit, set: u32, cone: RayCone) -> Self {
        #[cfg(target_arch = "x86_64")]
        if crate::render::has_avx2() {
            // SAFETY: the CPU has every feature `textured_avx2` is compiled for.
            unsafe { self.textured_avx2(scene, ray, hit, set, cone) };
            return self;
        }
        self.textured_body(scene, ray, hit, set, cone);
        self
    }

    /// [`Surface::textured`] compiled for AVX2, like the tile loop that calls it (see
    /// `TileJob::render_avx2`: the same IEEE operations in the same order, so the same bits).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,bmi1,bmi2,lzcnt,popcnt")]
    unsafe fn textured_avx2(&mut self, scene: &'a Scene, ray: &Ray, hit: &Hit, set: u32, cone: RayCone) {
        self.textured_body(scene, ray, hit, set, cone)
    }

    #[inline(always)]
    fn textured_body(&mut self, scene: &'a Scene, ray: &Ray, hit: &Hit, set: u32, cone: RayCone) {
        let g = scene.uv_geometry(ray, hit);
        let it = &mut self.it;
        let mut bsdf = self.bsdf;
        let mut paint = None;
        // Solid textures (checkerboard, Perlin) read the point in the object's own space (a
        // merged mesh keeps each textured object's: `scene::merge`; see the checkerboard).
        let set = &scene.texture_sets[set as usize];
        // Trilinear maps average over the cone's footprint (worked out only for them).
        let footprint = if set.footprint { footprint(cone.at(hit.t), ray, it.ng, &g) } else { 0.0 };
        let at = Lookup { uv: g.uv, p: g.p_object, footprint };
        // Bump maps on transformed meshes displace in the mesh's own space (its tangents and
        // normal there), and the normal found is taken to the world: bump_mapping_transformed's
        // scaled (-0.05, 0.05, 0.05) floor matches this (45.2 dB against 21.0 in
        // world space, where the 20 times shorter tangents tilt the normal 20 times as much).
        // Spheres displace in world space, as FORMAT-HW4-6 1.5 measured (its 0.27 against 2.8).
        let mesh_space = match &scene.objects.get(it.primitive.index as usize) {
            Some(o) if !it.primitive.plane => match &o.shape {
                Shape::Mesh(m) => o.transform.as_ref().or_else(|| m.space_at(it.primitive.slot)),
                Shape::Sphere { .. } => None,
            },
            _ => None,
        };
        for &t in &set.maps {
            let map = &scene.textures[t as usize];
            match map.decal {
                Decal::ReplaceKd => bsdf.kd = map.colour(at),
                Decal::BlendKd => bsdf.kd = (bsdf.kd + map.colour(at)) * 0.5,
                Decal::ReplaceKs => bsdf.ks = map.colour(at),
                Decal::ReplaceAll => paint = Some(map.colour(at)),
                Decal::BumpNormal if mesh_space.is_some() => {
                    let x = mesh_space.expect("checked");
                    let n = (x.world_from_object.matrix3.transpose() * it.ns).normalize_or_zero();
                    let (dpdu, dpdv) = (x.vector_to_object(g.dpdu), x.vector_to_object(g.dpdv));
                    let bumped = x.normal_to_world(map.normal(at, n, dpdu, dpdv)).normalize_or_zero();
                    if bumped.is_finite() && bumped != Vec3::ZERO {
                        it.ns = bumped;
                    }
                }
                Decal::ReplaceNormal | Decal::BumpNormal => it.ns = map.normal(at, it.ns, g.dpdu, g.dpdv),
                Decal::ReplaceBackground => {}
            }
        }
        // The shading normal stays on the geometric normal's side.
        if it.ns.dot(it.ng) < 0.0 {
            it.ns = -it.ns;
        }
        self.ns = if self.front { it.ns } else { -it.ns };
        bsdf.n = if self.dielectric { self.ns } else { it.ns };
        if let Some(c) = paint {
            // Painted: no lighting, no ambient, no shadows.
            (bsdf.kd, bsdf.ks) = (Vec3::ZERO, Vec3::ZERO);
            self.ambient = c;
        }
        self.bsdf = bsdf;
    }

    /// The ambient term. The inner side of a dielectric gets none (the HW1 glass references
    /// match this by 20 dB over adding it); other surfaces a ray meets inside a medium do.
    #[inline]
    pub fn ambient(&self, medium: Option<Vec3>) -> Vec3 {
        if medium.is_some() && self.dielectric { Vec3::ZERO } else { self.ambient }
    }

    /// The radiance the surface itself sends towards the viewer: an emissive object's, from its
    /// front (FORMAT-HW4-6 3.3: a ray that hits one returns exactly its `Radiance`).
    #[inline(always)]
    pub fn emitted(&self) -> Vec3 {
        match self.m.emitter {
            Some(e) if self.front => e.radiance,
            _ => Vec3::ZERO,
        }
    }

    /// The normal direct lighting uses (see [`Surface::new`]).
    #[inline]
    pub fn light_normal(&self) -> Vec3 {
        self.bsdf.n
    }

    /// Where shadow rays leave: [`Surface::offset`] (`ShadowRayEpsilon`) off the surface along
    /// the light normal.
    #[inline]
    pub fn light_origin(&self) -> Vec3 {
        self.it.p + self.light_normal() * self.offset
    }

    /// Whether direct light can reach the viewer from here at all: mirrors and glass usually
    /// reflect none (zero diffuse and specular), and their shadow rays would only ever be
    /// multiplied by zero.
    #[inline]
    pub fn lit(&self) -> bool {
        !self.bsdf.is_black()
    }

    /// A ray leaving the surface along `wi`, [`Surface::offset`] (`ShadowRayEpsilon`) off it on
    /// the side `wi` goes to (the viewer's side unless `transmitted`).
    #[inline]
    pub fn spawn(&self, ray: &Ray, wi: Vec3, transmitted: bool) -> Ray {
        let eps = self.offset;
        let o = if transmitted { self.it.p - self.ng * eps } else { self.it.p + self.ng * eps };
        ray.spawn(o, wi)
    }
}
