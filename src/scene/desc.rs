//! `SceneDesc`: the scene as written, typed and checked, defaults applied and ids resolved, but with
//! no heavy work done yet (PLY files are named, not read; no BVH). `build` turns it into a `Scene`.

use crate::camera::Camera;
use crate::error::Diagnostic;
use crate::geometry::mesh::Shading;
use crate::geometry::plane::Plane;
use crate::light::{EnvMapping, EnvSampling, Light};
use crate::material::Material;
use crate::texture::{Checkerboard, Decal, Interpolation, Perlin};
use glam::{DMat4, Vec2, Vec3};
use std::path::PathBuf;

/// Scene-wide settings with the defaults of the course.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    pub background: Vec3,
    /// Offset of secondary-ray origins along the normal (`ShadowRayEpsilon`, default 1e-3).
    pub shadow_epsilon: f32,
    /// Tolerance of intersection tests (`IntersectionTestEpsilon`, default 1e-6).
    pub intersection_epsilon: f32,
    /// Bounces off mirrors, conductors and dielectrics (`MaxRecursionDepth`).
    pub max_recursion_depth: u32,
}

/// Where a mesh's triangles come from.
#[derive(Debug, Clone, PartialEq)]
pub enum GeometrySource {
    /// Triangles given in the scene file, with the vertices they use (compacted, 0-based).
    Inline { positions: Vec<Vec3>, triangles: Vec<[u32; 3]> },
    /// A PLY file (absolute or relative to the working directory once resolved).
    Ply(PathBuf),
}

/// One unique piece of triangle geometry, shared by every object that shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct GeometryDesc {
    pub source: GeometrySource,
    pub shading: Shading,
    /// Where it was defined, for messages (`Objects.Mesh[2]`).
    pub origin: String,
    /// Per-vertex texture coordinates of inline triangles (`TexCoordData`, indexed like the
    /// compacted positions); PLY files carry their own.
    pub uvs: Option<Vec<Vec2>>,
}

/// What a texture map reads, before images are decoded.
#[derive(Debug, Clone, PartialEq)]
pub enum TextureSource {
    /// An image file (absolute or relative to the working directory once resolved).
    Image {
        path: PathBuf,
        interpolation: Interpolation,
    },
    Checkerboard(Checkerboard),
    Perlin(Perlin),
}

/// A `Textures.TextureMap`.
#[derive(Debug, Clone, PartialEq)]
pub struct TextureDesc {
    pub source: TextureSource,
    pub decal: Decal,
    pub normalizer: f32,
    pub bump_factor: f32,
    /// Where it was defined, for messages (`Textures.TextureMap[2]`).
    pub origin: String,
}

/// A `Lights.SphericalDirectionalLight`, before its image is decoded.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvironmentDesc {
    /// The image file (resolved against the scene file's folder).
    pub path: PathBuf,
    pub mapping: EnvMapping,
    pub sampling: EnvSampling,
    /// Where it was defined, for messages (`Lights.SphericalDirectionalLight[2]`).
    pub origin: String,
}

/// Where an object was written in the scene file, to name it in messages and in the object-id
/// outputs ([`crate::aov`]): its element (`Objects.Mesh[2]`), its `_id` and the `Material` it
/// names, as written.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Origin {
    pub path: String,
    pub id: String,
    pub material: String,
}

impl Origin {
    /// The element kind: `Mesh`, `MeshInstance`, `Triangle`, `Sphere`, `Plane`, `LightMesh`,
    /// `LightSphere` (the last part of the path, without its index).
    pub fn kind(&self) -> &str {
        let last = self.path.rsplit('.').next().unwrap_or("");
        last.split('[').next().unwrap_or(last)
    }
}

/// A Mesh or MeshInstance placed in the world.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshObjectDesc {
    pub geometry: usize,
    pub material: u32,
    pub world_from_object: DMat4,
    /// Translation over the shutter interval (`MotionBlur`).
    pub motion: Vec3,
    pub origin: Origin,
}

#[derive(Debug, Clone, PartialEq)]
pub struct SphereDesc {
    pub center: Vec3,
    pub radius: f32,
    pub material: u32,
    pub world_from_object: DMat4,
    pub motion: Vec3,
    pub origin: Origin,
}

/// Which object an emitter is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EmitterShape {
    /// An index into [`SceneDesc::meshes`].
    Mesh(usize),
    /// An index into [`SceneDesc::spheres`].
    Sphere(usize),
}

/// An emissive object (`LightMesh`, `LightSphere`): its light is the scene's light number
/// `lights.len() + k` for the `k`-th emitter, made by `build` from the object's geometry.
#[derive(Debug, Clone, PartialEq)]
pub struct EmitterDesc {
    pub shape: EmitterShape,
    pub radiance: Vec3,
    /// Where it was defined, for messages (`Objects.LightMesh[1]`).
    pub origin: String,
}

#[derive(Debug, Clone)]
pub struct SceneDesc {
    pub file: PathBuf,
    pub settings: Settings,
    pub cameras: Vec<Camera>,
    pub ambient: Vec3,
    pub lights: Vec<Light>,
    pub materials: Vec<Material>,
    pub geometries: Vec<GeometryDesc>,
    pub meshes: Vec<MeshObjectDesc>,
    pub spheres: Vec<SphereDesc>,
    pub planes: Vec<Plane>,
    /// Where each of `planes` was written.
    pub plane_origins: Vec<Origin>,
    pub emitters: Vec<EmitterDesc>,
    /// Texture maps (`Textures.TextureMap`), and the lists of them that textured materials
    /// ([`Material::textures`]) name; the map that replaces the background, if any.
    pub textures: Vec<TextureDesc>,
    pub texture_sets: Vec<Vec<u32>>,
    pub background_texture: Option<u32>,
    /// Environment lights; `build` decodes their images and adds them after `lights`.
    pub environments: Vec<EnvironmentDesc>,
    /// Things that did not stop loading but deserve a word (unknown keys, ignored features).
    pub warnings: Vec<Diagnostic>,
}
