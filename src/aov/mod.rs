//! Auxiliary outputs (AOVs): what each pixel's camera ray first meets, beside the image, for
//! finding which part of a scene makes an image differ (`glint check`) and for denoisers.
//!
//! One camera ray per pixel, through its centre (what a one-sample render traces:
//! [`crate::render::centre_rays`]), gives: the shading normal on the viewer's side, the distance
//! to the hit (depth), the diffuse reflectance (albedo), the uv, the object and material ids
//! ([`ids`]), the path class (background, a surface seen directly, or a mirror, conductor or
//! dielectric, through which something else is seen) and, per light, whether the light reaches
//! the hit (the shadow ray the Whitted integrator sends, with the light's centre for lights
//! with extent). [`write`] writes them as EXR and PNG files.
//!
//! They cost only when asked: a second pass over the pixels after the image, in no hot loop.

pub mod ids;
pub mod write;

pub use ids::{ObjectInfo, ObjectTable, tag_objects};

use crate::geometry::packet::{LANES, RayPacket, lanes};
use crate::integrator::surface::Surface;
use crate::scene::Scene;
use crate::texture::RayCone;
use glam::{Vec2, Vec3};

/// The auxiliary outputs glint writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Aov {
    Normal,
    Depth,
    Albedo,
    Uv,
    Object,
    Material,
    /// Background, direct hit, or a specular surface (mirror, conductor, glass) first.
    Path,
    /// One mask per light: lit, shadowed, facing away.
    Visibility,
}

impl Aov {
    pub const ALL: [Aov; 8] =
        [Aov::Normal, Aov::Depth, Aov::Albedo, Aov::Uv, Aov::Object, Aov::Material, Aov::Path, Aov::Visibility];

    /// The name `--aov` takes and the files carry (`NAME.normal.exr`).
    pub fn name(self) -> &'static str {
        match self {
            Aov::Normal => "normal",
            Aov::Depth => "depth",
            Aov::Albedo => "albedo",
            Aov::Uv => "uv",
            Aov::Object => "object",
            Aov::Material => "material",
            Aov::Path => "path",
            Aov::Visibility => "visibility",
        }
    }

    pub fn by_name(name: &str) -> Option<Aov> {
        Aov::ALL.into_iter().find(|a| a.name() == name)
    }
}

/// What a pixel's camera ray first meets, by the kind of its path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub enum PathClass {
    /// Nothing: the background or the environment.
    #[default]
    Background,
    /// A surface lit directly (diffuse, glossy).
    Direct,
    /// A mirror, conductor or dielectric first: what the pixel shows is mostly seen through it.
    Specular,
}

/// Whether a light reaches a pixel's first hit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub enum Visibility {
    /// No hit, or a surface that reflects no direct light (a mirror, glass).
    #[default]
    None,
    Lit,
    /// Something blocks the shadow ray.
    Shadowed,
    /// The light is behind the surface.
    Away,
}

/// The AOVs of one camera, row-major, `width * height` entries each.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AovFrame {
    pub width: u32,
    pub height: u32,
    pub normal: Vec<Vec3>,
    /// Distance along the camera ray; infinite for no hit.
    pub depth: Vec<f32>,
    pub albedo: Vec<Vec3>,
    pub uv: Vec<Vec2>,
    /// Object ids ([`ObjectTable`]); `None` for no hit, or in a scene built without ids.
    pub object: Vec<Option<u32>>,
    /// Material ids (the scene's materials before tagging); `None` for no hit.
    pub material: Vec<Option<u32>>,
    pub path: Vec<PathClass>,
    /// Per light of the scene, per pixel.
    pub visibility: Vec<Vec<Visibility>>,
}

/// Lights whose visibility is recorded (the rest are left out of the masks).
pub const MAX_LIGHTS: usize = 16;

#[derive(Debug, Clone, Copy, Default)]
struct Px {
    normal: Vec3,
    depth: f32,
    albedo: Vec3,
    uv: Vec2,
    object: Option<u32>,
    material: Option<u32>,
    path: PathClass,
    visibility: [Visibility; MAX_LIGHTS],
}

/// The AOVs of camera `camera` of `scene`; `ids` names the objects of a scene built with
/// [`tag_objects`].
pub fn render_aovs(scene: &Scene, camera: usize, ids: Option<&ObjectTable>, cull_backfaces: bool) -> AovFrame {
    let cam = &scene.cameras[camera];
    // One ray through each pixel's centre: the cone of a one-sample render.
    let cone = RayCone::camera(cam.pixel_spread());
    let px =
        crate::render::centre_rays(scene, camera, &|p: &RayPacket| first_hits(scene, p, ids, cull_backfaces, cone));
    let lights = scene.lights.len().min(MAX_LIGHTS);
    AovFrame {
        width: cam.width,
        height: cam.height,
        normal: px.iter().map(|p| p.normal).collect(),
        depth: px.iter().map(|p| p.depth).collect(),
        albedo: px.iter().map(|p| p.albedo).collect(),
        uv: px.iter().map(|p| p.uv).collect(),
        object: px.iter().map(|p| p.object).collect(),
        material: px.iter().map(|p| p.material).collect(),
        path: px.iter().map(|p| p.path).collect(),
        visibility: (0..lights).map(|l| px.iter().map(|p| p.visibility[l]).collect()).collect(),
    }
}

fn first_hits(scene: &Scene, p: &RayPacket, ids: Option<&ObjectTable>, cull: bool, cone: RayCone) -> [Px; LANES] {
    let hits = scene.intersect_packet(p, cull);
    let mut out = [Px { depth: f32::INFINITY, ..Px::default() }; LANES];
    for i in lanes(p.active) {
        let Some(h) = &hits[i] else { continue };
        let ray = &p.rays[i];
        let s = Surface::new(scene, ray, h, cone);
        let o = &mut out[i];
        o.normal = s.ns;
        o.depth = h.t;
        o.albedo = s.bsdf.kd;
        o.uv = scene.uv_geometry(ray, h).uv;
        let m = s.it.material;
        o.object = ids.and_then(|t| t.object_of(m));
        o.material = Some(ids.map_or(m, |t| t.material_of(m)));
        o.path = if s.m.has_delta() { PathClass::Specular } else { PathClass::Direct };
        if !s.lit() {
            continue;
        }
        let (origin, n) = (s.light_origin(), s.light_normal());
        for (li, light) in scene.lights.iter().take(MAX_LIGHTS).enumerate() {
            let ls = light.sample_li_surface(s.it.p, origin, n, Vec2::splat(0.5));
            o.visibility[li] = match ls {
                Some(ls) if n.dot(ls.wi) > 0.0 => {
                    if scene.occluded(&ray.spawn(origin, ls.wi), ls.dist) {
                        Visibility::Shadowed
                    } else {
                        Visibility::Lit
                    }
                }
                _ => Visibility::Away,
            };
        }
    }
    out
}

/// A colour for id `id`, well apart from its neighbours' (golden-ratio hues), in 8-bit levels.
pub fn palette(id: u32) -> [u8; 3] {
    let h = (id as f32 * 0.618_034 + 0.1).fract() * 6.0;
    let (s, v) = (0.65 + 0.35 * ((id / 7) % 2) as f32, 0.95 - 0.3 * ((id / 3) % 2) as f32);
    let c = v * s;
    let x = c * (1.0 - ((h % 2.0) - 1.0).abs());
    let (r, g, b) = match h as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    [r, g, b].map(|t| ((t + m) * 255.0).round().clamp(0.0, 255.0) as u8)
}
