//! `glint export --to mitsuba`: a scene as glint loads it, written for Mitsuba 3, so that the
//! same scene can be rendered in a trusted renderer and the images compared.
//!
//! Output, for a scene `NAME.xml` (or `.json`) and a directory `DIR`:
//! - `DIR/NAME/scene.xml`: the first camera's scene (`scene_K.xml` for camera K >= 1 of a file
//!   with several: Mitsuba 3 has one integrator per scene, and the course's is per camera);
//! - `DIR/NAME/meshes/*.ply`: every mesh object (instances included) in world space, binary
//!   little endian, with its shading normals where smooth (`face_normals` where flat), and
//!   spheres that are not spheres in the world (ellipsoids), tessellated.
//!
//! What maps where: cameras and renderers in [`camera`], materials in [`bsdf`], lights in
//! [`lights`]; `LightMesh` and `LightSphere` are their shapes with an `area` emitter of their
//! `Radiance` (one-sided, from the front, as glint's). The sample count is the parameter `spp`
//! (`mitsuba -D spp=N scene.xml`). Image maps that replace `kd` become `bitmap` textures, each
//! written as `DIR/NAME/textures/matK_kd.exr` ([`texture`]), as do checkerboards that replace
//! `kd` on a flat mesh, baked ([`checker`]). Whatever Mitsuba cannot express is
//! named in a warning, never silently changed: the other texture maps, ambient light, infinite
//! planes (exported as large squares), motion blur, absorption in dielectrics; the Phong and
//! Blinn-Phong glossy lobes are approximated by rough reflectors ([`bsdf`]), also warned.
//!
//! The export is made in memory ([`export`]) and written afterwards ([`Export::write`]), so that
//! a caller can refuse warnings (`--strict`) before anything is written.

pub mod bsdf;
pub mod camera;
pub mod checker;
pub mod lights;
pub mod ply;
pub mod texture;
pub mod xml;

use crate::error::{Diagnostic, Error, Result};
use crate::light::Light;
use crate::scene::GeometryCache;
use crate::scene::build::{geometry, similarity_scale};
use crate::scene::desc::SceneDesc;
use camera::LightKinds;
use checker::PlaneUv;
use glam::Vec3;
use ply::{WorldMesh, tessellated_sphere};
use std::collections::{BTreeSet, HashMap};
use std::path::{Path, PathBuf};
use texture::KdMap;
use xml::Element;

/// Rings and segments of a tessellated ellipsoid.
const SPHERE_RINGS: u32 = 64;
const SPHERE_SEGMENTS: u32 = 128;

/// A scene ready to be written.
#[derive(Debug, Clone, PartialEq)]
pub struct Export {
    /// Files relative to the scene's own output directory, and their bytes.
    pub files: Vec<(PathBuf, Vec<u8>)>,
    /// One Mitsuba scene per camera.
    pub cameras: Vec<ExportedCamera>,
    /// What Mitsuba cannot express, located in the scene.
    pub warnings: Vec<Diagnostic>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct ExportedCamera {
    /// The scene file of this camera, relative to the scene's output directory.
    pub xml: PathBuf,
    /// The camera's `ImageName`.
    pub image_name: String,
}

impl Export {
    /// Writes the files under `dir` (created when missing); returns their paths.
    pub fn write(&self, dir: &Path) -> Result<Vec<PathBuf>> {
        let mut written = Vec::new();
        for (rel, bytes) in &self.files {
            let path = dir.join(rel);
            if let Some(parent) = path.parent() {
                std::fs::create_dir_all(parent).map_err(|e| Error::Io { path: parent.to_path_buf(), cause: e })?;
            }
            std::fs::write(&path, bytes).map_err(|e| Error::Io { path: path.clone(), cause: e })?;
            written.push(path);
        }
        Ok(written)
    }
}

/// The materials whose checkerboard replacing `kd` is baked ([`checker`]): those of one flat
/// mesh that no other object shares, with the mesh's plane.
fn checker_bakes(desc: &SceneDesc, built: &[std::sync::Arc<crate::geometry::mesh::Mesh>]) -> HashMap<u32, PlaneUv> {
    let mut users: HashMap<u32, usize> = HashMap::new();
    let materials = desc.meshes.iter().map(|m| m.material);
    for k in materials.chain(desc.spheres.iter().map(|s| s.material)).chain(desc.planes.iter().map(|p| p.material)) {
        *users.entry(k).or_default() += 1;
    }
    let mut bakes = HashMap::new();
    for m in &desc.meshes {
        let Some(set) = desc.materials.get(m.material as usize).and_then(|x| x.textures) else { continue };
        if users[&m.material] != 1 || !matches!(texture::diffuse_map(desc, set, &mut |_| {}), Some(KdMap::Checker(..)))
        {
            continue;
        }
        if let Some(plane) = PlaneUv::of(&built[m.geometry]) {
            bakes.insert(m.material, plane);
        }
    }
    bakes
}

/// The output directory of `scene` under `dir`: `dir/<scene stem>`.
pub fn scene_dir(dir: &Path, scene: &Path) -> PathBuf {
    dir.join(scene.file_stem().unwrap_or(scene.as_os_str()))
}

/// Exports a loaded scene, reading its meshes through `cache`.
pub fn export(desc: &SceneDesc, cache: &GeometryCache) -> Result<Export> {
    let mut warnings: Vec<Diagnostic> = Vec::new();
    let mut warn_at = |path: &str, message: String| {
        let d = Diagnostic::new(&desc.file, None, path, message);
        if !warnings.contains(&d) {
            warnings.push(d);
        }
    };
    let mut files = Vec::new();
    let mut shapes = Vec::new();
    let mut used_materials = BTreeSet::new();
    let mut bounds = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    let grow = |b: &mut (Vec3, Vec3), p: Vec3| {
        b.0 = b.0.min(p);
        b.1 = b.1.max(p);
    };
    let emitter_of_mesh = |i: usize| {
        desc.emitters.iter().find(|e| e.shape == crate::scene::desc::EmitterShape::Mesh(i)).map(|e| e.radiance)
    };
    let emitter_of_sphere = |i: usize| {
        desc.emitters.iter().find(|e| e.shape == crate::scene::desc::EmitterShape::Sphere(i)).map(|e| e.radiance)
    };

    // Meshes and mesh instances, each in world space.
    let mut built = Vec::with_capacity(desc.geometries.len());
    for g in &desc.geometries {
        let (mesh, note) = geometry(g, cache)?;
        if let Some(n) = note {
            warn_at(&g.origin, n);
        }
        built.push(mesh);
    }
    let bakes = checker_bakes(desc, &built);
    for (k, m) in desc.meshes.iter().enumerate() {
        let origin = &desc.geometries[m.geometry].origin;
        let mesh = &built[m.geometry];
        if mesh.tris.is_empty() {
            continue;
        }
        if m.motion != Vec3::ZERO {
            warn_at(origin, "motion blur is not exported: the mesh is where it is at the shutter's opening".into());
        }
        let emitter = emitter_of_mesh(k);
        // A baked checkerboard's uvs run over the mesh's plane.
        let baked_uvs =
            bakes.get(&m.material).map(|plane| mesh.positions.iter().map(|&p| plane.uv(p)).collect::<Vec<_>>());
        let mut world = WorldMesh::placed(
            &mesh.positions,
            mesh.normals.as_deref(),
            baked_uvs.as_deref().or(mesh.uvs.as_deref()),
            &mesh.tris,
            &m.world_from_object,
        );
        // Emitters emit from their faces' fronts, as glint's mesh lights: no shading normals.
        if emitter.is_some() {
            world = world.flat();
        }
        for &p in &world.positions {
            grow(&mut bounds, p);
        }
        let file = PathBuf::from(format!("meshes/mesh_{k}.ply"));
        shapes.push(ply_shape(&file, &world, m.material, emitter, origin));
        files.push((file, world.to_ply()));
        used_materials.insert(m.material);
    }

    // Spheres: Mitsuba's where they are spheres in the world, else triangles.
    for (k, s) in desc.spheres.iter().enumerate() {
        let origin = format!("Objects (sphere {k})");
        let emitter = emitter_of_sphere(k);
        if s.motion != Vec3::ZERO {
            warn_at(&origin, "motion blur is not exported: the sphere is where it is at the shutter's opening".into());
        }
        used_materials.insert(s.material);
        let x = s.world_from_object;
        if let Some(scale) = similarity_scale(&x) {
            let center = x.transform_point3(s.center.as_dvec3()).as_vec3();
            let radius = (s.radius as f64 * scale) as f32;
            grow(&mut bounds, center - Vec3::splat(radius));
            grow(&mut bounds, center + Vec3::splat(radius));
            let mut e = Element::plugin("shape", "sphere")
                .comment(&origin)
                .point("center", center)
                .float("radius", radius)
                .child(Element::new("ref").attr("id", material_id(s.material)));
            if let Some(r) = emitter {
                e = e.child(area_emitter(r));
            }
            shapes.push(e);
        } else {
            warn_at(
                &origin,
                format!(
                    "the sphere's transformation is not a similarity (an ellipsoid): exported as {} triangles",
                    2 * SPHERE_SEGMENTS * (SPHERE_RINGS - 1)
                ),
            );
            let (p, n, t) = tessellated_sphere(s.center, s.radius, SPHERE_RINGS, SPHERE_SEGMENTS);
            let world = WorldMesh::placed(&p, Some(&n), None, &t, &x);
            for &p in &world.positions {
                grow(&mut bounds, p);
            }
            let file = PathBuf::from(format!("meshes/sphere_{k}.ply"));
            shapes.push(ply_shape(&file, &world, s.material, emitter, &origin));
            files.push((file, world.to_ply()));
        }
    }

    // Planes: large squares (Mitsuba has no infinite shapes), after the extent is known.
    for c in &desc.cameras {
        grow(&mut bounds, c.position);
    }
    let size = (bounds.1 - bounds.0).length();
    for (k, p) in desc.planes.iter().enumerate() {
        let half = 1e3 * size.max(1.0);
        warn_at(
            "Objects.Plane",
            format!(
                "plane {k} is infinite; Mitsuba has no infinite shape: exported as a square of edge {}",
                2.0 * half
            ),
        );
        let (u, v) = p.normal.any_orthonormal_pair();
        let m = glam::Mat4::from_cols(
            (u * half).extend(0.0),
            (v * half).extend(0.0),
            p.normal.extend(0.0),
            p.point.extend(1.0),
        );
        used_materials.insert(p.material);
        shapes.push(
            Element::plugin("shape", "rectangle")
                .comment(format!("Plane {k}"))
                .child(
                    Element::new("transform")
                        .attr("name", "to_world")
                        .child(Element::new("matrix").attr("value", camera::matrix_text(&m))),
                )
                .child(Element::new("ref").attr("id", material_id(p.material))),
        );
    }

    // Materials, once each.
    let mut bsdfs = Vec::new();
    for &k in &used_materials {
        let Some(m) = desc.materials.get(k as usize) else { continue };
        let path = format!("Materials (material {k})");
        let map = m.textures.and_then(|set| texture::diffuse_map(desc, set, &mut |w| warn_at(&path, w)));
        let map = match map {
            None => None,
            Some(KdMap::Image(t)) => Some(texture::DiffuseMap::read(desc, cache, t)?),
            Some(KdMap::Checker(t, c)) => match bakes.get(&k) {
                Some(plane) => Some(texture::DiffuseMap::baked(t, plane.bake(c))),
                None => {
                    let why = " (it is baked into an image only over a flat mesh that alone has its material)";
                    warn_at(&path, texture::checkerboard_left_out(t, why));
                    None
                }
            },
        };
        let e = match map {
            None => bsdf::bsdf(m, desc.ambient, None, &mut |w| warn_at(&path, w)).0,
            Some(map) => {
                // The map's file holds kd times the factor the BSDF applies, known once it is made.
                let file = texture::diffuse_file(k);
                let bitmap = map.bitmap(&file, &mut |w| warn_at(&path, w));
                let (e, factor) = bsdf::bsdf(m, desc.ambient, Some(bitmap), &mut |w| warn_at(&path, w));
                files.push((file.clone(), map.exr(&file, factor)?));
                e
            }
        };
        bsdfs.push(e.attr("id", material_id(k)).comment(format!("material {k}")));
    }

    // Lights.
    let mut emitters = Vec::new();
    let mut kinds = LightKinds::default();
    for (k, l) in desc.lights.iter().enumerate() {
        let kind = match l {
            Light::Point(_) => "PointLight",
            Light::Area(_) => "AreaLight",
            Light::Directional(_) => "DirectionalLight",
            Light::Spot(_) => "SpotLight",
            Light::Mesh(_) | Light::Sphere(_) => "Objects",
            Light::Environment(_) => "SphericalDirectionalLight",
        };
        kinds.non_geometric |= !matches!(l, Light::Mesh(_) | Light::Sphere(_));
        let path = format!("Lights.{kind} (light {k})");
        emitters.extend(lights::light(l, &mut |w| warn_at(&path, w)));
    }
    if let Some(bg) = lights::background(desc.settings.background) {
        emitters.push(bg);
    }
    if !desc.environments.is_empty() {
        warn_at("Lights.SphericalDirectionalLight", "environment lights are not exported".into());
    }
    if desc.background_texture.is_some() {
        warn_at("Textures", "the background texture is not exported".into());
    }

    // One scene per camera.
    let clip = camera::clip_range(size);
    let mut cameras = Vec::new();
    for (k, cam) in desc.cameras.iter().enumerate() {
        let path = format!("Cameras.Camera[{k}]");
        let sensor = camera::sensor(cam, clip, &mut |w| warn_at(&path, w));
        let integrator =
            camera::integrator(cam.integrator, desc.settings.max_recursion_depth, kinds, &mut |w| warn_at(&path, w));
        let mut scene = Element::new("scene")
            .attr("version", "3.0.0")
            .comment(format!(
                "{} camera {k} ({}), exported by glint; render with: mitsuba -D spp={} FILE",
                desc.file.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default(),
                cam.image_name,
                cam.samples
            ))
            .child(Element::new("default").attr("name", "spp").attr("value", cam.samples.max(1).to_string()))
            .child(integrator)
            .child(sensor);
        scene.children.extend(bsdfs.iter().cloned());
        scene.children.extend(shapes.iter().cloned());
        scene.children.extend(emitters.iter().cloned());
        let xml = PathBuf::from(if k == 0 { "scene.xml".to_string() } else { format!("scene_{k}.xml") });
        files.push((xml.clone(), scene.document().into_bytes()));
        cameras.push(ExportedCamera { xml, image_name: cam.image_name.clone() });
    }
    if desc.cameras.is_empty() {
        warn_at("Cameras", "the scene has no camera: nothing exported".into());
        files.clear();
    }
    Ok(Export { files, cameras, warnings })
}

fn material_id(k: u32) -> String {
    format!("mat{k}")
}

fn area_emitter(radiance: Vec3) -> Element {
    Element::plugin("emitter", "area").rgb("radiance", radiance)
}

/// A `ply` shape of `file` with material `material` and, for emitters, its radiance.
fn ply_shape(file: &Path, mesh: &WorldMesh, material: u32, emitter: Option<Vec3>, origin: &str) -> Element {
    let mut e = Element::plugin("shape", "ply")
        .comment(format!("{origin}: {} triangles", mesh.tris.len()))
        .string("filename", &file.to_string_lossy());
    if mesh.normals.is_none() {
        e = e.boolean("face_normals", true);
    }
    e = e.child(Element::new("ref").attr("id", material_id(material)));
    if let Some(r) = emitter {
        e = e.child(area_emitter(r));
    }
    e
}

/// Loads `scene` and exports it (reading its PLY files through `cache`); the loader's warnings
/// come first among the export's.
pub fn export_file(scene: &Path, cache: &GeometryCache) -> Result<Export> {
    let mut desc = crate::scene::load::load_file(scene)?;
    let load_warnings = std::mem::take(&mut desc.warnings);
    let mut e = export(&desc, cache)?;
    e.warnings.splice(0..0, load_warnings);
    Ok(e)
}
