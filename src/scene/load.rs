//! `load`: interprets the generic tree of a scene file into a [`SceneDesc`].
//!
//! Everything the format allows is checked here, once, with messages that name the file, line,
//! column and scene path: ids that point nowhere, wrong counts of numbers, non-numbers, NaN and
//! infinities, degenerate cameras, images too large for memory, instance cycles, PLY files that
//! do not exist. Problems in one element do not stop the others from being checked, so one pass
//! reports all of them. Keys we do not know are warnings (course files carry keys of later
//! homeworks), and so are features read but not rendered yet and suspicious values that glint
//! renders anyway (each warning says what glint did instead).
//!
//! The work is split by part of the scene: `values` reads strings, numbers and ids;
//! `transforms`, `materials` (and `brdfs`), `cameras`, `lights`, `objects` (vertices, spheres, planes,
//! triangles) and `meshes` (meshes and instances) read their sections.
//!
//! Format fragment (all values are strings; one element or a list of them):
//! ```json
//! {"Scene": {
//!   "BackgroundColor": "0 0 0", "ShadowRayEpsilon": "1e-3", "IntersectionTestEpsilon": "1e-6",
//!   "MaxRecursionDepth": "6",
//!   "Cameras": {"Camera": {"_id": "1", "Position": "0 0 0", "Gaze": "0 0 -1", "Up": "0 1 0",
//!               "NearPlane": "-1 1 -1 1", "NearDistance": "1", "ImageResolution": "800 800",
//!               "ImageName": "a.png"}},
//!   "Lights": {"AmbientLight": "25 25 25", "PointLight": {"_id": "1", "Position": "0 0 0", "Intensity": "1000 1000 1000"}},
//!   "Materials": {"Material": {"_id": "1", "AmbientReflectance": "1 1 1", "DiffuseReflectance": "1 1 1",
//!                 "SpecularReflectance": "1 1 1", "PhongExponent": "1"}},
//!   "Transformations": {"Translation": {"_id": "1", "_data": "0 0 -2"}},
//!   "VertexData": {"_data": "-1 0 -2  1 0 -2  0 1 -2", "_type": "xyz"},
//!   "Objects": {"Mesh": {"_id": "1", "Material": "1", "Transformations": "t1",
//!                        "Faces": {"_data": "1 2 3", "_type": "triangle"}}}
//! }}
//! ```

mod brdfs;
mod cameras;
mod environment;
mod lights;
mod materials;
mod meshes;
mod objects;
mod renderer;
#[cfg(test)]
mod tests;
mod textures;
mod transforms;
mod values;

pub use cameras::{FILM_BYTES_PER_PIXEL, MAX_FILM_BYTES, MAX_RESOLUTION, MAX_SAMPLES, film_bytes, format_bytes};

use super::desc::*;
use super::dialect;
#[cfg(test)]
use super::json;
use super::source::{self, Format};
use super::tree::{Node, SourceLoc, Value};
use crate::error::{Diagnostic, Error, Result};
use crate::geometry::plane::Plane;
use crate::material::{Emitter, Material, MaterialKind};
use glam::{DMat4, Vec2, Vec3};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use textures::Textures;

/// Default `MaxRecursionDepth` when a scene does not give one.
pub const DEFAULT_MAX_RECURSION_DEPTH: u32 = 6;

/// Largest `MaxRecursionDepth` used: a dielectric doubles the rays at every level, so a deeper
/// tree could take forever; deeper requests are lowered to this with a warning.
pub const RECURSION_DEPTH_LIMIT: u32 = 32;

/// Above this `MaxRecursionDepth`, a scene with dielectrics gets a warning that it may be slow.
const SLOW_DIELECTRIC_DEPTH: u32 = 10;

/// Largest scene file read (the course's biggest is a few MB; meshes belong in PLY files).
pub const MAX_SCENE_BYTES: u64 = 1 << 30;

/// Reads and loads a scene file (JSON or XML). Only regular files are read, up to [`MAX_SCENE_BYTES`].
pub fn load_file(path: &Path) -> Result<SceneDesc> {
    let bytes = read_scene_bytes(path)?;
    load_bytes(&bytes, path)
}

/// The bytes of a scene file: only regular files, up to [`MAX_SCENE_BYTES`].
pub fn read_scene_bytes(path: &Path) -> Result<Vec<u8>> {
    let io = |cause| Error::Io { path: path.to_path_buf(), cause };
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        let what = if meta.is_dir() { "a directory" } else { "not a regular file" };
        return Err(Diagnostic::new(path, None, "", format!("is {what}; a scene is a JSON or XML file")).into());
    }
    if meta.len() > MAX_SCENE_BYTES {
        return Err(Diagnostic::new(
            path,
            None,
            "",
            format!(
                "the file is {}; glint reads scene files up to {}",
                format_bytes(meta.len()),
                format_bytes(MAX_SCENE_BYTES)
            ),
        )
        .with_help("large meshes belong in PLY files (Faces._plyFile)")
        .into());
    }
    std::fs::read(path).map_err(io)
}

/// Loads a scene from the bytes of a file; `file` names it in messages, anchors relative paths and,
/// by its extension, picks the reader (see [`source`]). XML scenes are rewritten into the JSON
/// spelling first ([`dialect`]), with a warning for each rewrite.
pub fn load_bytes(bytes: &[u8], file: &Path) -> Result<SceneDesc> {
    let (mut root, format) = source::parse(bytes, file)?;
    let notes = if format == Format::Xml { dialect::normalize_xml(&mut root, file) } else { Vec::new() };
    let mut desc = load_tree(&root, file)?;
    if !notes.is_empty() {
        desc.warnings.splice(0..0, notes);
    }
    Ok(desc)
}

/// Where in a scene file a scene path (`Objects.Mesh[2].Faces._plyFile`, as in diagnostics) is,
/// read again from the file; `None` when the file or the path cannot be found. Used to point at
/// the scene for problems found after loading (a PLY file that cannot be read).
pub fn locate(file: &Path, path: &str) -> Option<SourceLoc> {
    locate_in(&read_tree(file)?, path)
}

/// The generic tree of a scene file, read again (for [`locate_in`]); `None` when it cannot be.
pub fn read_tree(file: &Path) -> Option<Node> {
    let bytes = std::fs::read(file).ok()?;
    source::parse(&bytes, file).ok().map(|(root, _)| root)
}

/// Where in a scene file's tree `root` a scene path is.
pub fn locate_in(root: &Node, path: &str) -> Option<SourceLoc> {
    let scene = root.get("Scene")?;
    let path = path.strip_prefix("Scene").map_or(path, |p| p.strip_prefix('.').unwrap_or(p));
    scene.at_path(path).map(|n| n.loc)
}

/// Interprets a parsed tree; `file` names the source in messages and anchors relative paths.
pub fn load_tree(root: &Node, file: &Path) -> Result<SceneDesc> {
    let mut cx = Ctx {
        file: file.to_path_buf(),
        errors: Vec::new(),
        warnings: Vec::new(),
        index_base: 1,
        tex: Textures::default(),
        tex_coords: Vec::new(),
        material_count: 0,
    };
    let scene = match root.get("Scene") {
        Some(s) if matches!(s.value, Value::Map(_)) => s,
        Some(s) => {
            return Err(cx.diag(Some(s), "Scene", format!("expected an object, found {}", s.kind_name())).into());
        }
        None => {
            let found = match &root.value {
                Value::Map(entries) if !entries.is_empty() => {
                    let keys: Vec<&str> = entries.iter().take(5).map(|(k, _)| k.as_str()).collect();
                    format!("; the root has {}", keys.join(", "))
                }
                Value::Map(_) => String::new(),
                _ => format!("; the root is {}", root.kind_name()),
            };
            return Err(cx
                .diag(Some(root), "", format!("no \"Scene\" object at the root{found}"))
                .with_help("a scene file looks like {\"Scene\": {\"Cameras\": ..., \"Objects\": ...}} or <Scene><Cameras>...</Cameras>...</Scene>")
                .into());
        }
    };
    cx.check_keys(
        scene,
        "Scene",
        &[
            "BackgroundColor",
            "ShadowRayEpsilon",
            "IntersectionTestEpsilon",
            "MaxRecursionDepth",
            "Cameras",
            "Lights",
            "Materials",
            "Transformations",
            "VertexData",
            "TexCoordData",
            "Objects",
            "Textures",
            "BRDFs",
            "ZeroBasedIndexing",
            "MinRecursionDepth",
        ],
    );
    cx.index_base = match cx.flag(scene, "Scene", "ZeroBasedIndexing") {
        Ok(true) => 0,
        Ok(false) => 1,
        Err(d) => {
            cx.errors.push(d);
            1
        }
    };
    let settings = cx.settings(scene);
    let transforms = cx.transformations(scene);
    let vertices = cx.vertices(scene);
    let mut materials = cx.materials(scene);
    cx.tex_coords = cx.tex_coords(scene);
    cx.tex = cx.textures(scene);
    cx.material_count = materials.list.len() as u32;
    cx.check_depth(scene, &settings, &materials.list);
    let cameras = cx.cameras(scene, &transforms);
    let (ambient, lights) = cx.lights(scene, &transforms);
    let environments = cx.environment_lights(scene);
    let mut objects = cx.objects(scene, &transforms, &vertices, &materials);
    if !cx.errors.is_empty() {
        return Err(Error::Scene(cx.errors));
    }
    // Objects with textures have materials of their own, numbered after the file's.
    let tex = std::mem::take(&mut cx.tex);
    let mut texture_sets = Vec::with_capacity(tex.materials.len());
    for (k, (raw, maps)) in tex.materials.into_iter().enumerate() {
        let mut m = materials.list[raw as usize];
        m.textures = Some(k as u32);
        materials.list.push(m);
        texture_sets.push(maps);
    }
    // Emissive objects, too, numbered after those: each names its own light.
    for (k, e) in objects.emitters.iter().enumerate() {
        let material = match e.shape {
            EmitterShape::Mesh(i) => &mut objects.meshes[i].material,
            EmitterShape::Sphere(i) => &mut objects.spheres[i].material,
        };
        let mut m = materials.list[*material as usize];
        m.emitter = Some(Emitter { radiance: e.radiance, light: (lights.len() + k) as u32 });
        *material = materials.list.len() as u32;
        materials.list.push(m);
    }
    Ok(SceneDesc {
        file: file.to_path_buf(),
        settings,
        cameras,
        ambient,
        lights,
        materials: materials.list,
        geometries: objects.geometries,
        meshes: objects.meshes,
        spheres: objects.spheres,
        planes: objects.planes,
        plane_origins: objects.plane_origins,
        emitters: objects.emitters,
        textures: tex.list,
        texture_sets,
        background_texture: tex.background,
        environments,
        warnings: cx.warnings,
    })
}

/// The state of one load: the file, and the problems found so far.
struct Ctx {
    file: PathBuf,
    errors: Vec<Diagnostic>,
    warnings: Vec<Diagnostic>,
    /// What the first vertex is numbered: 1, or 0 with `ZeroBasedIndexing`.
    index_base: u32,
    /// The texture maps, and the materials objects with textures got.
    tex: Textures,
    /// `TexCoordData`.
    tex_coords: Vec<Vec2>,
    /// How many materials the file defines.
    material_count: u32,
}

type R<T> = std::result::Result<T, Diagnostic>;

/// Materials by file id, with the list they index.
struct Materials {
    list: Vec<Material>,
    ids: HashMap<String, u32>,
}

/// `Scene.Transformations`, by kind letter and id.
type Transforms = HashMap<(char, String), DMat4>;

#[derive(Default)]
struct Objects {
    geometries: Vec<GeometryDesc>,
    meshes: Vec<MeshObjectDesc>,
    spheres: Vec<SphereDesc>,
    planes: Vec<Plane>,
    plane_origins: Vec<crate::scene::desc::Origin>,
    emitters: Vec<EmitterDesc>,
}

impl Ctx {
    fn settings(&mut self, scene: &Node) -> Settings {
        let background = self.opt_vec3(scene, "Scene", "BackgroundColor", Vec3::ZERO);
        let shadow_epsilon = self.epsilon(scene, "ShadowRayEpsilon", 1e-3);
        let intersection_epsilon = self.epsilon(scene, "IntersectionTestEpsilon", 1e-6);
        let depth = self.opt_int(scene, "Scene", "MaxRecursionDepth", 0, u32::MAX as i64);
        let mut max_recursion_depth = self
            .keep(depth)
            .map_or(DEFAULT_MAX_RECURSION_DEPTH, |d| d.map_or(DEFAULT_MAX_RECURSION_DEPTH, |d| d as u32));
        if max_recursion_depth > RECURSION_DEPTH_LIMIT {
            let d = self.diag(
                scene.get("MaxRecursionDepth"),
                "Scene.MaxRecursionDepth",
                format!(
                    "MaxRecursionDepth {max_recursion_depth} is above glint's limit; {RECURSION_DEPTH_LIMIT} is used"
                ),
            );
            self.warn(d.with_help("a dielectric doubles the rays at every level, so deep trees take very long"));
            max_recursion_depth = RECURSION_DEPTH_LIMIT;
        }
        Settings {
            background: self.keep(background).unwrap_or(Vec3::ZERO),
            shadow_epsilon: self.keep(shadow_epsilon).unwrap_or(1e-3),
            intersection_epsilon: self.keep(intersection_epsilon).unwrap_or(1e-6),
            max_recursion_depth,
        }
    }

    /// A tolerance, which cannot be negative.
    fn epsilon(&self, scene: &Node, key: &str, default: f32) -> R<f32> {
        let e = self.opt_f32(scene, "Scene", key, default)?;
        if e < 0.0 {
            return Err(self.diag(
                scene.get(key),
                &format!("Scene.{key}"),
                format!("{key} must be 0 or more, found {e}"),
            ));
        }
        Ok(e)
    }

    /// Warns when dielectrics and a deep recursion could make the ray tree explode.
    fn check_depth(&mut self, scene: &Node, settings: &Settings, materials: &[Material]) {
        let depth = settings.max_recursion_depth;
        if depth > SLOW_DIELECTRIC_DEPTH && materials.iter().any(|m| matches!(m.kind, MaterialKind::Dielectric { .. }))
        {
            let d = self.diag(
                scene.get("MaxRecursionDepth"),
                "Scene.MaxRecursionDepth",
                format!(
                    "MaxRecursionDepth {depth} with dielectric materials: every level can double the rays \
                     (up to 2^{depth} per pixel), so the render may take very long"
                ),
            );
            self.warn(
                d.with_help(format!("the course scenes use 6; {SLOW_DIELECTRIC_DEPTH} or less keeps glass fast")),
            );
        }
    }
}
