//! `load`: interprets the generic tree of a scene file into a [`SceneDesc`].
//!
//! Everything the format allows is checked here, once, with messages that name the file, line,
//! column and scene path: ids that point nowhere, wrong counts of numbers, non-numbers, NaN and
//! infinities, degenerate cameras, instance cycles. Problems in one element do not stop the others
//! from being checked, so one pass reports all of them. Keys we do not know are warnings (course
//! files carry keys of later homeworks), and so are features read but not rendered yet.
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

use super::desc::*;
use super::json;
use super::tree::{Node, Value};
use crate::camera::Camera;
use crate::error::{Diagnostic, Error, Result};
use crate::geometry::mesh::Shading;
use crate::geometry::plane::Plane;
use crate::geometry::transform::{Transform, build};
use crate::light::Light;
use crate::material::{Material, MaterialKind};
use glam::{DMat4, Vec3};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Default `MaxRecursionDepth` when a scene does not give one.
pub const DEFAULT_MAX_RECURSION_DEPTH: u32 = 6;

/// Reads and loads a scene file (JSON).
pub fn load_file(path: &Path) -> Result<SceneDesc> {
    let bytes = std::fs::read(path).map_err(|cause| Error::Io { path: path.to_path_buf(), cause })?;
    let diag =
        |message: String| Diagnostic { file: path.to_path_buf(), loc: None, path: String::new(), message, help: None };
    let text = String::from_utf8(bytes).map_err(|e| {
        diag(format!(
            "the file is not UTF-8 text (invalid byte at offset {}); is this a scene file?",
            e.utf8_error().valid_up_to()
        ))
    })?;
    let root = json::parse(&text).map_err(|e| Diagnostic {
        file: path.to_path_buf(),
        loc: Some(e.loc),
        path: String::new(),
        message: format!("malformed JSON: {}", e.message),
        help: None,
    })?;
    load_tree(&root, path)
}

/// Interprets a parsed tree; `file` names the source in messages and anchors relative paths.
pub fn load_tree(root: &Node, file: &Path) -> Result<SceneDesc> {
    let mut cx = Ctx { file: file.to_path_buf(), errors: Vec::new(), warnings: Vec::new() };
    let scene = match root.get("Scene") {
        Some(s) if matches!(s.value, Value::Map(_)) => s,
        Some(s) => {
            return Err(cx.diag(Some(s), "Scene", format!("expected an object, found {}", s.kind_name())).into());
        }
        None => {
            return Err(cx
                .diag(Some(root), "", "no \"Scene\" object at the root")
                .help("a scene file looks like {\"Scene\": {\"Cameras\": ..., \"Objects\": ...}}")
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
        ],
    );
    let settings = Settings {
        background: cx.keep(cx.opt_vec3(scene, "Scene", "BackgroundColor", Vec3::ZERO)).unwrap_or(Vec3::ZERO),
        shadow_epsilon: cx.keep(cx.opt_f32(scene, "Scene", "ShadowRayEpsilon", 1e-3)).unwrap_or(1e-3),
        intersection_epsilon: cx.keep(cx.opt_f32(scene, "Scene", "IntersectionTestEpsilon", 1e-6)).unwrap_or(1e-6),
        max_recursion_depth: cx
            .keep(cx.opt_u32(scene, "Scene", "MaxRecursionDepth", DEFAULT_MAX_RECURSION_DEPTH))
            .unwrap_or(DEFAULT_MAX_RECURSION_DEPTH),
    };
    let transforms = cx.transformations(scene);
    let vertices = cx.vertices(scene);
    let materials = cx.materials(scene);
    let cameras = cx.cameras(scene, &transforms);
    let (ambient, lights) = cx.lights(scene, &transforms);
    let objects = cx.objects(scene, &transforms, &vertices, &materials);
    if !cx.errors.is_empty() {
        return Err(Error::Scene(cx.errors));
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
        warnings: cx.warnings,
    })
}

struct Ctx {
    file: PathBuf,
    errors: Vec<Diagnostic>,
    warnings: Vec<Diagnostic>,
}

impl Diagnostic {
    fn help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }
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
}

/// Each element of a repeated key, with its path (`Objects.Mesh[2]`, 1-based, or `Objects.Mesh`
/// for a single element).
fn elements<'n>(parent: &'n Node, path: &str, key: &str) -> Vec<(&'n Node, String)> {
    match parent.get(key) {
        None => Vec::new(),
        Some(n) => match &n.value {
            Value::List(items) => {
                items.iter().enumerate().map(|(i, it)| (it, format!("{path}.{key}[{}]", i + 1))).collect()
            }
            Value::Null => Vec::new(),
            _ => vec![(n, format!("{path}.{key}"))],
        },
    }
}

impl Ctx {
    fn diag(&self, node: Option<&Node>, path: &str, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            file: self.file.clone(),
            loc: node.map(|n| n.loc),
            path: path.to_string(),
            message: message.into(),
            help: None,
        }
    }

    /// Records an error and yields `None`, so checking can go on.
    fn keep<T>(&mut self, r: R<T>) -> Option<T> {
        r.map_err(|d| self.errors.push(d)).ok()
    }

    fn warn(&mut self, d: Diagnostic) {
        self.warnings.push(d);
    }

    fn check_keys(&mut self, node: &Node, path: &str, known: &[&str]) {
        if let Value::Map(entries) = &node.value {
            for (k, v) in entries {
                if !known.contains(&k.as_str()) {
                    let d = self.diag(Some(v), &format!("{path}.{k}"), "unknown key, ignored");
                    let d = d.help(format!("keys read here: {}", known.join(", ")));
                    self.warn(d);
                }
            }
        }
    }

    /// Warns about a known key whose feature glint does not render yet.
    fn unsupported(&mut self, node: &Node, path: &str, key: &str, what: &str) {
        if let Some(n) = node.get(key) {
            let d = self.diag(Some(n), &format!("{path}.{key}"), format!("{what} is not supported yet; ignored"));
            self.warn(d);
        }
    }

    fn text<'n>(&self, node: &'n Node, path: &str) -> R<&'n str> {
        match &node.value {
            Value::Text(s) => Ok(s),
            // `{"_data": "..."}` is the element-with-attributes spelling of a value.
            Value::Map(_) if node.get("_data").and_then(Node::text).is_some() => {
                Ok(node.get("_data").and_then(Node::text).unwrap_or(""))
            }
            _ => Err(self.diag(Some(node), path, format!("expected a string, found {}", node.kind_name()))),
        }
    }

    fn require<'n>(&self, parent: &'n Node, path: &str, key: &str) -> R<&'n Node> {
        parent.get(key).ok_or_else(|| self.diag(Some(parent), path, format!("missing required key \"{key}\"")))
    }

    /// Whitespace-separated numbers, all finite; `count` checks how many.
    fn numbers(&self, node: &Node, path: &str, count: Option<usize>) -> R<Vec<f64>> {
        let text = self.text(node, path)?;
        let mut out = Vec::with_capacity(count.unwrap_or(0));
        for (i, tok) in text.split_ascii_whitespace().enumerate() {
            match tok.parse::<f64>() {
                Ok(v) if v.is_finite() => out.push(v),
                Ok(_) => {
                    return Err(self.diag(
                        Some(node),
                        path,
                        format!("number {} is \"{tok}\"; only finite numbers are accepted", i + 1),
                    ));
                }
                Err(_) => {
                    return Err(self.diag(Some(node), path, format!("\"{tok}\" (item {}) is not a number", i + 1)));
                }
            }
        }
        match count {
            Some(n) if out.len() != n => Err(self.diag(
                Some(node),
                path,
                format!("expected {n} numbers, found {} in \"{}\"", out.len(), abbreviate(text)),
            )),
            _ => Ok(out),
        }
    }

    fn vec3_of(&self, node: &Node, path: &str) -> R<Vec3> {
        let v = self.numbers(node, path, Some(3))?;
        Ok(Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32))
    }

    fn vec3(&self, parent: &Node, path: &str, key: &str) -> R<Vec3> {
        let n = self.require(parent, path, key)?;
        self.vec3_of(n, &format!("{path}.{key}"))
    }

    fn opt_vec3(&self, parent: &Node, path: &str, key: &str, default: Vec3) -> R<Vec3> {
        match parent.get(key) {
            None => Ok(default),
            Some(n) => self.vec3_of(n, &format!("{path}.{key}")),
        }
    }

    fn f64_of(&self, node: &Node, path: &str) -> R<f64> {
        Ok(self.numbers(node, path, Some(1))?[0])
    }

    fn opt_f32(&self, parent: &Node, path: &str, key: &str, default: f32) -> R<f32> {
        match parent.get(key) {
            None => Ok(default),
            Some(n) => Ok(self.f64_of(n, &format!("{path}.{key}"))? as f32),
        }
    }

    fn u32_of(&self, node: &Node, path: &str) -> R<u32> {
        let text = self.text(node, path)?.trim();
        text.parse::<u32>().map_err(|_| {
            self.diag(Some(node), path, format!("expected a whole number >= 0, found \"{}\"", abbreviate(text)))
        })
    }

    fn opt_u32(&self, parent: &Node, path: &str, key: &str, default: u32) -> R<u32> {
        match parent.get(key) {
            None => Ok(default),
            Some(n) => self.u32_of(n, &format!("{path}.{key}")),
        }
    }

    fn id_of(&self, node: &Node, path: &str) -> R<String> {
        match node.get("_id") {
            Some(n) => Ok(self.text(n, &format!("{path}._id"))?.trim().to_string()),
            None => Err(self.diag(Some(node), path, "missing \"_id\"")),
        }
    }

    // ----- Scene-wide tables -----

    fn transformations(&mut self, scene: &Node) -> Transforms {
        let mut out = Transforms::new();
        let Some(t) = scene.get("Transformations") else { return out };
        let path = "Scene.Transformations";
        self.check_keys(t, path, &["Translation", "Scaling", "Rotation", "Composite"]);
        for (key, letter, count) in
            [("Translation", 't', 3), ("Scaling", 's', 3), ("Rotation", 'r', 4), ("Composite", 'c', 16)]
        {
            for (node, p) in elements(t, path, key) {
                let parsed = self.id_of(node, &p).and_then(|id| {
                    let data = node.get("_data").unwrap_or(node);
                    let v = self.numbers(data, &format!("{p}._data"), Some(count))?;
                    let m = match letter {
                        't' => build::translation([v[0], v[1], v[2]]),
                        's' => build::scaling([v[0], v[1], v[2]]),
                        'r' => build::rotation(v[0], [v[1], v[2], v[3]]),
                        _ => build::composite_row_major(v.clone().try_into().unwrap_or([0.0; 16])),
                    };
                    if letter == 'r' && v[1..].iter().all(|&a| a == 0.0) {
                        return Err(self.diag(Some(data), &format!("{p}._data"), "rotation axis is zero"));
                    }
                    if Transform::from_dmat4(m).is_none() {
                        return Err(self.diag(
                            Some(data),
                            &format!("{p}._data"),
                            "the transformation is singular (not invertible)",
                        ));
                    }
                    Ok((id, m))
                });
                if let Some((id, m)) = self.keep(parsed) {
                    out.insert((letter, id), m);
                }
            }
        }
        out
    }

    /// Composes an object's `Transformations` ("r1 t2 s3", applied left to right).
    fn transform_of(&self, node: &Node, path: &str, table: &Transforms) -> R<DMat4> {
        let Some(t) = node.get("Transformations") else { return Ok(DMat4::IDENTITY) };
        let path = format!("{path}.Transformations");
        let text = self.text(t, &path)?;
        let mut m = DMat4::IDENTITY;
        for tok in text.split_ascii_whitespace() {
            let mut chars = tok.chars();
            let letter = chars.next().unwrap_or(' ').to_ascii_lowercase();
            let id = chars.as_str();
            if !"tsrc".contains(letter) || id.is_empty() {
                return Err(self
                    .diag(Some(t), &path, format!("\"{tok}\" is not a transformation reference"))
                    .help("references are t<id>, s<id>, r<id> or c<id> (translation, scaling, rotation, composite)"));
            }
            match table.get(&(letter, id.to_string())) {
                Some(x) => m = *x * m,
                None => {
                    let kind = match letter {
                        't' => "Translation",
                        's' => "Scaling",
                        'r' => "Rotation",
                        _ => "Composite",
                    };
                    let mut defined: Vec<&str> =
                        table.keys().filter(|(l, _)| *l == letter).map(|(_, i)| i.as_str()).collect();
                    defined.sort_by_key(|s| (s.len(), s.to_string()));
                    let help = if defined.is_empty() {
                        format!("the scene defines no {kind}")
                    } else {
                        format!("defined {kind} ids: {}", list(&defined))
                    };
                    return Err(self
                        .diag(Some(t), &path, format!("\"{tok}\" refers to {kind} {id}, which is not defined"))
                        .help(help));
                }
            }
        }
        Ok(m)
    }

    fn vertices(&mut self, scene: &Node) -> Vec<Vec3> {
        let Some(vd) = scene.get("VertexData") else { return Vec::new() };
        let path = "Scene.VertexData";
        let order = match vd.get("_type") {
            None => Some([0, 1, 2]),
            Some(t) => self.text(t, &format!("{path}._type")).ok().and_then(axis_order),
        };
        let Some(order) = order else {
            let d = self
                .diag(vd.get("_type"), &format!("{path}._type"), "unknown vertex layout")
                .help("accepted: xyz or another ordering of x, y, z");
            self.errors.push(d);
            return Vec::new();
        };
        let data = match &vd.value {
            Value::Text(_) => vd,
            _ => match vd.get("_data") {
                Some(d) => d,
                None => return Vec::new(), // PLY-only scenes leave it empty
            },
        };
        let Some(nums) = self.keep(self.numbers(data, &format!("{path}._data"), None)) else { return Vec::new() };
        if nums.len() % 3 != 0 {
            let d = self.diag(
                Some(data),
                &format!("{path}._data"),
                format!("{} numbers is not a whole number of xyz triples", nums.len()),
            );
            self.errors.push(d);
            return Vec::new();
        }
        nums.chunks_exact(3)
            .map(|c| {
                let mut p = [0f32; 3];
                for (k, &axis) in order.iter().enumerate() {
                    p[axis] = c[k] as f32;
                }
                Vec3::from(p)
            })
            .collect()
    }

    fn materials(&mut self, scene: &Node) -> Materials {
        let mut out = Materials { list: Vec::new(), ids: HashMap::new() };
        let Some(ms) = scene.get("Materials") else { return out };
        for (node, path) in elements(ms, "Materials", "Material") {
            let m = self.material(node, &path);
            if let Some(m) = self.keep(m) {
                let id = self.id_of(node, &path).unwrap_or_default();
                if out.ids.contains_key(&id) {
                    let d = self.diag(
                        node.get("_id"),
                        &format!("{path}._id"),
                        format!("material id {id} is defined twice; the first one is used"),
                    );
                    self.warn(d);
                    continue;
                }
                out.ids.insert(id, out.list.len() as u32);
                out.list.push(m);
            }
        }
        out
    }

    fn material(&mut self, node: &Node, path: &str) -> R<Material> {
        self.id_of(node, path)?;
        self.check_keys(
            node,
            path,
            &[
                "_id",
                "_type",
                "AmbientReflectance",
                "DiffuseReflectance",
                "SpecularReflectance",
                "PhongExponent",
                "MirrorReflectance",
                "RefractionIndex",
                "AbsorptionIndex",
                "AbsorptionCoefficient",
                "Roughness",
            ],
        );
        let mut m = Material {
            ambient: self.opt_vec3(node, path, "AmbientReflectance", Vec3::ZERO)?,
            diffuse: self.opt_vec3(node, path, "DiffuseReflectance", Vec3::ZERO)?,
            specular: self.opt_vec3(node, path, "SpecularReflectance", Vec3::ZERO)?,
            phong_exponent: self.opt_f32(node, path, "PhongExponent", 1.0)?,
            mirror: self.opt_vec3(node, path, "MirrorReflectance", Vec3::ZERO)?,
            roughness: self.opt_f32(node, path, "Roughness", 0.0)?,
            kind: MaterialKind::Plain,
        };
        let ty = match node.get("_type") {
            Some(t) => self.text(t, &format!("{path}._type"))?.trim().to_ascii_lowercase(),
            None => String::new(),
        };
        m.kind = match ty.as_str() {
            "" | "plain" | "default" => MaterialKind::Plain,
            "mirror" => MaterialKind::Mirror,
            "conductor" => MaterialKind::Conductor {
                eta: self.opt_f32(node, path, "RefractionIndex", 1.0)?,
                k: self.opt_f32(node, path, "AbsorptionIndex", 0.0)?,
            },
            "dielectric" => {
                let eta = self.opt_f32(node, path, "RefractionIndex", 1.0)?;
                if eta <= 0.0 {
                    return Err(self.diag(
                        node.get("RefractionIndex"),
                        &format!("{path}.RefractionIndex"),
                        format!("refraction index must be positive, found {eta}"),
                    ));
                }
                MaterialKind::Dielectric {
                    eta,
                    absorption: self.opt_vec3(node, path, "AbsorptionCoefficient", Vec3::ZERO)?,
                }
            }
            other => {
                let d = self
                    .diag(
                        node.get("_type"),
                        &format!("{path}._type"),
                        format!("unknown material type \"{other}\"; rendered as a plain Blinn-Phong material"),
                    )
                    .help("known types: mirror, conductor, dielectric (absent = plain)");
                self.warn(d);
                MaterialKind::Plain
            }
        };
        if m.roughness != 0.0 {
            self.unsupported(node, path, "Roughness", "glossy reflection (Roughness)");
        }
        Ok(m)
    }

    fn material_ref(&self, node: &Node, path: &str, materials: &Materials) -> R<u32> {
        let n = self.require(node, path, "Material")?;
        let p = format!("{path}.Material");
        let id = self.text(n, &p)?.trim();
        materials.ids.get(id).copied().ok_or_else(|| {
            let mut ids: Vec<&str> = materials.ids.keys().map(String::as_str).collect();
            ids.sort_by_key(|s| (s.len(), s.to_string()));
            let help = if ids.is_empty() {
                "the scene defines no materials".to_string()
            } else {
                format!("defined material ids: {}", list(&ids))
            };
            self.diag(Some(n), &p, format!("unknown material id \"{id}\"")).help(help)
        })
    }

    /// A 1-based vertex reference (`Center`, `Point`).
    fn vertex_ref(&self, node: &Node, path: &str, key: &str, vertices: &[Vec3]) -> R<Vec3> {
        let n = self.require(node, path, key)?;
        let p = format!("{path}.{key}");
        let i = self.u32_of(n, &p)? as usize;
        if i == 0 || i > vertices.len() {
            return Err(self
                .diag(Some(n), &p, format!("vertex {i} does not exist"))
                .help(format!("VertexData has {} vertices, numbered from 1", vertices.len())));
        }
        Ok(vertices[i - 1])
    }

    // ----- Cameras and lights -----

    fn cameras(&mut self, scene: &Node, transforms: &Transforms) -> Vec<Camera> {
        let mut out = Vec::new();
        let Some(cs) = scene.get("Cameras") else {
            let d = self.diag(Some(scene), "Scene", "the scene has no cameras").help(
                "add Cameras.Camera with Position, Gaze, Up, NearPlane, NearDistance, ImageResolution, ImageName",
            );
            self.errors.push(d);
            return out;
        };
        let list = elements(cs, "Cameras", "Camera");
        if list.is_empty() {
            let d = self.diag(Some(cs), "Cameras", "no Camera element");
            self.errors.push(d);
        }
        for (node, path) in list {
            let c = self.camera(node, &path, transforms);
            if let Some(c) = self.keep(c) {
                out.push(c);
            }
        }
        out
    }

    fn camera(&mut self, node: &Node, path: &str, transforms: &Transforms) -> R<Camera> {
        self.check_keys(
            node,
            path,
            &[
                "_id",
                "_type",
                "_handedness",
                "Position",
                "Gaze",
                "GazePoint",
                "FovY",
                "Up",
                "NearPlane",
                "NearDistance",
                "ImageResolution",
                "ImageName",
                "NumSamples",
                "Transformations",
                "ApertureSize",
                "FocusDistance",
            ],
        );
        let res_node = self.require(node, path, "ImageResolution")?;
        let res = self.numbers(res_node, &format!("{path}.ImageResolution"), Some(2))?;
        if res.iter().any(|&v| v < 1.0 || v.fract() != 0.0 || v > 65536.0) {
            return Err(self.diag(
                Some(res_node),
                &format!("{path}.ImageResolution"),
                format!("resolution must be two whole numbers from 1 to 65536, found {} x {}", res[0], res[1]),
            ));
        }
        let size = (res[0] as u32, res[1] as u32);
        let name_node = self.require(node, path, "ImageName")?;
        let image_name = self.text(name_node, &format!("{path}.ImageName"))?.trim().to_string();
        if image_name.is_empty() {
            return Err(self.diag(Some(name_node), &format!("{path}.ImageName"), "empty image name"));
        }
        let position = self.vec3(node, path, "Position")?;
        let up = self.vec3(node, path, "Up")?;
        let near_distance = match node.get("NearDistance") {
            Some(n) => self.f64_of(n, &format!("{path}.NearDistance"))? as f32,
            None => 1.0,
        };
        let look_at = match node.get("_type") {
            Some(t) => self.text(t, &format!("{path}._type"))?.trim().eq_ignore_ascii_case("lookat"),
            None => false,
        };
        let (gaze, near_plane) = if look_at {
            let target = self.vec3(node, path, "GazePoint")?;
            let fovy = self.f64_of(self.require(node, path, "FovY")?, &format!("{path}.FovY"))? as f32;
            if !(fovy > 0.0 && fovy < 180.0) {
                return Err(self.diag(
                    node.get("FovY"),
                    &format!("{path}.FovY"),
                    format!("field of view must be between 0 and 180 degrees, found {fovy}"),
                ));
            }
            (target - position, Camera::look_at_near_plane(fovy, near_distance, size))
        } else {
            let np = self.require(node, path, "NearPlane")?;
            let v = self.numbers(np, &format!("{path}.NearPlane"), Some(4))?;
            (self.vec3(node, path, "Gaze")?, [v[0] as f32, v[1] as f32, v[2] as f32, v[3] as f32])
        };
        let m = self.transform_of(node, path, transforms)?;
        let (position, gaze, up) = if m == DMat4::IDENTITY {
            (position, gaze, up)
        } else {
            let p = m.transform_point3(position.as_dvec3()).as_vec3();
            (p, m.transform_vector3(gaze.as_dvec3()).as_vec3(), m.transform_vector3(up.as_dvec3()).as_vec3())
        };
        let left = match node.get("_handedness") {
            Some(h) => self.text(h, &format!("{path}._handedness"))?.trim().eq_ignore_ascii_case("left"),
            None => false,
        };
        let mut cam =
            Camera::new(image_name, size, position, gaze, up, near_plane, near_distance, left).ok_or_else(|| {
                if gaze.length_squared() == 0.0 {
                    self.diag(Some(node), path, "the gaze direction is zero (GazePoint equals Position?)")
                } else {
                    self.diag(
                        Some(node),
                        path,
                        "Up is zero or parallel to the gaze direction, so the image has no orientation",
                    )
                }
            })?;
        cam.samples = self.opt_u32(node, path, "NumSamples", 1)?.max(1);
        if cam.samples > 1 {
            self.unsupported(node, path, "NumSamples", "multisampling (NumSamples > 1)");
        }
        for key in ["ApertureSize", "FocusDistance"] {
            self.unsupported(node, path, key, "depth of field");
        }
        Ok(cam)
    }

    fn lights(&mut self, scene: &Node, transforms: &Transforms) -> (Vec3, Vec<Light>) {
        let mut lights = Vec::new();
        let Some(ls) = scene.get("Lights") else { return (Vec3::ZERO, lights) };
        self.check_keys(
            ls,
            "Lights",
            &["AmbientLight", "PointLight", "AreaLight", "DirectionalLight", "SpotLight", "SphericalDirectionalLight"],
        );
        let ambient = self.keep(self.opt_vec3(ls, "Lights", "AmbientLight", Vec3::ZERO)).unwrap_or(Vec3::ZERO);
        for (node, path) in elements(ls, "Lights", "PointLight") {
            self.check_keys(node, &path, &["_id", "Position", "Intensity", "Transformations"]);
            let light = (|| {
                let p = self.vec3(node, &path, "Position")?;
                let intensity = self.vec3(node, &path, "Intensity")?;
                let m = self.transform_of(node, &path, transforms)?;
                Ok(Light::Point { position: m.transform_point3(p.as_dvec3()).as_vec3(), intensity })
            })();
            if let Some(l) = self.keep(light) {
                lights.push(l);
            }
        }
        for key in ["AreaLight", "DirectionalLight", "SpotLight", "SphericalDirectionalLight"] {
            self.unsupported(ls, "Lights", key, key);
        }
        (ambient, lights)
    }

    // ----- Objects -----

    fn objects(&mut self, scene: &Node, transforms: &Transforms, vertices: &[Vec3], materials: &Materials) -> Objects {
        let mut out = Objects::default();
        let Some(os) = scene.get("Objects") else {
            let d =
                self.diag(Some(scene), "Scene", "the scene has no Objects; the image will show only the background");
            self.warn(d);
            return out;
        };
        self.check_keys(
            os,
            "Objects",
            &["Mesh", "MeshInstance", "Triangle", "Sphere", "Plane", "LightMesh", "LightSphere"],
        );
        for key in ["LightMesh", "LightSphere"] {
            self.unsupported(os, "Objects", key, key);
        }
        self.meshes_and_instances(os, transforms, vertices, materials, &mut out);
        self.triangles(os, transforms, vertices, materials, &mut out);
        for (node, path) in elements(os, "Objects", "Sphere") {
            self.check_keys(
                node,
                &path,
                &["_id", "Material", "Center", "Radius", "Transformations", "MotionBlur", "Textures"],
            );
            let s = (|| {
                let material = self.material_ref(node, &path, materials)?;
                let center = self.vertex_ref(node, &path, "Center", vertices)?;
                let rn = self.require(node, &path, "Radius")?;
                let radius = self.f64_of(rn, &format!("{path}.Radius"))? as f32;
                if radius == 0.0 {
                    return Err(self.diag(Some(rn), &format!("{path}.Radius"), "radius is zero"));
                }
                let world_from_object = self.transform_of(node, &path, transforms)?;
                let motion = self.opt_vec3(node, &path, "MotionBlur", Vec3::ZERO)?;
                Ok((SphereDesc { center, radius: radius.abs(), material, world_from_object, motion }, radius < 0.0))
            })();
            if let Some((s, negative)) = self.keep(s) {
                if negative {
                    let d = self.diag(
                        node.get("Radius"),
                        &format!("{path}.Radius"),
                        "negative radius; its absolute value is used",
                    );
                    self.warn(d);
                }
                if s.motion != Vec3::ZERO {
                    self.unsupported(node, &path, "MotionBlur", "motion blur");
                }
                out.spheres.push(s);
            }
        }
        for (node, path) in elements(os, "Objects", "Plane") {
            self.check_keys(node, &path, &["_id", "Material", "Point", "Normal", "Transformations", "Textures"]);
            let p = (|| {
                let material = self.material_ref(node, &path, materials)?;
                let point = self.vertex_ref(node, &path, "Point", vertices)?;
                let normal = self.vec3(node, &path, "Normal")?;
                if normal.length_squared() == 0.0 {
                    return Err(self.diag(node.get("Normal"), &format!("{path}.Normal"), "the plane normal is zero"));
                }
                let m = self.transform_of(node, &path, transforms)?;
                let point = m.transform_point3(point.as_dvec3()).as_vec3();
                let normal = m.inverse().transpose().transform_vector3(normal.as_dvec3()).normalize().as_vec3();
                Ok(Plane { point, normal, material })
            })();
            if let Some(p) = self.keep(p) {
                out.planes.push(p);
            }
        }
        out
    }

    fn shading_of(&self, node: &Node, path: &str) -> R<Shading> {
        match node.get("_shadingMode") {
            None => Ok(Shading::Flat),
            Some(n) => match self.text(n, &format!("{path}._shadingMode"))?.trim().to_ascii_lowercase().as_str() {
                "smooth" => Ok(Shading::Smooth),
                "flat" | "" => Ok(Shading::Flat),
                other => Err(self
                    .diag(Some(n), &format!("{path}._shadingMode"), format!("unknown shading mode \"{other}\""))
                    .help("accepted: smooth, flat")),
            },
        }
    }

    /// Reads a Mesh's faces into a geometry.
    fn mesh_geometry(&self, node: &Node, path: &str, vertices: &[Vec3]) -> R<GeometryDesc> {
        let faces = self.require(node, path, "Faces")?;
        let fpath = format!("{path}.Faces");
        let shading = self.shading_of(node, path)?;
        if let Some(ply) = faces.get("_plyFile") {
            let rel = self.text(ply, &format!("{fpath}._plyFile"))?.trim();
            let dir = self.file.parent().unwrap_or(Path::new(""));
            return Ok(GeometryDesc { source: GeometrySource::Ply(dir.join(rel)), shading, origin: path.to_string() });
        }
        if let Some(t) = faces.get("_type") {
            let ty = self.text(t, &format!("{fpath}._type"))?.trim();
            if !ty.eq_ignore_ascii_case("triangle") {
                return Err(self
                    .diag(Some(t), &format!("{fpath}._type"), format!("unknown face type \"{ty}\""))
                    .help("accepted: triangle"));
            }
        }
        let offset = match faces.get("_vertexOffset") {
            Some(n) => self.numbers(n, &format!("{fpath}._vertexOffset"), Some(1))?[0] as i64,
            None => 0,
        };
        let data = match &faces.value {
            Value::Text(_) => faces,
            _ => self.require(faces, &fpath, "_data")?,
        };
        let dpath = format!("{fpath}._data");
        let text = self.text(data, &dpath)?;
        let mut idx = Vec::new();
        for (i, tok) in text.split_ascii_whitespace().enumerate() {
            let v: i64 = tok.parse().map_err(|_| {
                self.diag(Some(data), &dpath, format!("\"{tok}\" (item {}) is not a vertex index", i + 1))
            })?;
            let v = v + offset;
            if v < 1 || v as usize > vertices.len() {
                return Err(self
                    .diag(Some(data), &dpath, format!("face {} uses vertex {v}, which does not exist", i / 3 + 1))
                    .help(format!("VertexData has {} vertices, numbered from 1", vertices.len())));
            }
            idx.push((v - 1) as u32);
        }
        if idx.len() % 3 != 0 {
            return Err(self.diag(
                Some(data),
                &dpath,
                format!("{} indices is not a whole number of triangles", idx.len()),
            ));
        }
        // Compact to the vertices this mesh uses, so meshes own only their geometry.
        let mut remap = HashMap::new();
        let mut positions = Vec::new();
        let triangles = idx
            .chunks_exact(3)
            .map(|c| {
                [c[0], c[1], c[2]].map(|g| {
                    *remap.entry(g).or_insert_with(|| {
                        positions.push(vertices[g as usize]);
                        positions.len() as u32 - 1
                    })
                })
            })
            .collect();
        Ok(GeometryDesc { source: GeometrySource::Inline { positions, triangles }, shading, origin: path.to_string() })
    }

    fn meshes_and_instances(
        &mut self,
        os: &Node,
        transforms: &Transforms,
        vertices: &[Vec3],
        materials: &Materials,
        out: &mut Objects,
    ) {
        // Meshes and instances share one id space; instances may refer to instances.
        struct Entry<'n> {
            node: &'n Node,
            path: String,
            base: Option<String>,
        }
        let mut by_id: HashMap<String, usize> = HashMap::new();
        let mut entries: Vec<Entry> = Vec::new();
        for key in ["Mesh", "MeshInstance"] {
            for (node, path) in elements(os, "Objects", key) {
                let Some(id) = self.keep(self.id_of(node, &path)) else { continue };
                let base = if key == "MeshInstance" {
                    let b = self
                        .require(node, &path, "_baseMeshId")
                        .and_then(|b| self.text(b, &format!("{path}._baseMeshId")).map(|s| s.trim().to_string()));
                    match self.keep(b) {
                        Some(b) => Some(b),
                        None => continue,
                    }
                } else {
                    None
                };
                if let Some(&prev) = by_id.get(&id) {
                    let d = self
                        .diag(
                            node.get("_id"),
                            &format!("{path}._id"),
                            format!("id {id} is already used by {}", entries[prev].path),
                        )
                        .help("Mesh and MeshInstance ids share one space");
                    self.errors.push(d);
                    continue;
                }
                by_id.insert(id, entries.len());
                entries.push(Entry { node, path, base });
            }
        }
        // Resolved (geometry, material, transform) per entry, computed on demand along chains.
        let mut resolved: Vec<Option<(usize, u32, DMat4)>> = vec![None; entries.len()];
        let mut failed = vec![false; entries.len()];
        for start in 0..entries.len() {
            // Walk down to a resolved entry or a mesh, detecting cycles.
            let mut chain = vec![start];
            let mut broken = false;
            while let Some(&cur) = chain.last() {
                if resolved[cur].is_some() || failed[cur] {
                    break;
                }
                let Some(base) = &entries[cur].base else { break };
                match by_id.get(base) {
                    Some(&b) if chain.contains(&b) => {
                        let names: Vec<String> =
                            chain.iter().chain(std::iter::once(&b)).map(|&i| entries[i].path.clone()).collect();
                        let e = &entries[cur];
                        let d = self.diag(
                            e.node.get("_baseMeshId"),
                            &format!("{}._baseMeshId", e.path),
                            format!("instance cycle: {}", names.join(" -> ")),
                        );
                        self.errors.push(d);
                        broken = true;
                        break;
                    }
                    Some(&b) => chain.push(b),
                    None => {
                        let e = &entries[cur];
                        let mut ids: Vec<&str> = by_id.keys().map(String::as_str).collect();
                        ids.sort_by_key(|s| (s.len(), s.to_string()));
                        let d = self
                            .diag(
                                e.node.get("_baseMeshId"),
                                &format!("{}._baseMeshId", e.path),
                                format!("base mesh {base} does not exist"),
                            )
                            .help(format!("defined Mesh/MeshInstance ids: {}", list(&ids)));
                        self.errors.push(d);
                        broken = true;
                        break;
                    }
                }
            }
            if broken {
                for &i in &chain {
                    failed[i] = true;
                }
                continue;
            }
            // Resolve from the bottom of the chain up.
            for &cur in chain.iter().rev() {
                if resolved[cur].is_some() || failed[cur] {
                    continue;
                }
                let e = &entries[cur];
                let (node, path) = (e.node, e.path.as_str());
                let r = match &e.base {
                    None => (|| {
                        self.check_keys(
                            node,
                            path,
                            &["_id", "_shadingMode", "Material", "Faces", "Transformations", "MotionBlur", "Textures"],
                        );
                        let material = self.material_ref(node, path, materials)?;
                        let geometry = self.mesh_geometry(node, path, vertices)?;
                        let m = self.transform_of(node, path, transforms)?;
                        out.geometries.push(geometry);
                        Ok((out.geometries.len() - 1, material, m))
                    })(),
                    Some(base) => (|| {
                        self.check_keys(
                            node,
                            path,
                            &[
                                "_id",
                                "_baseMeshId",
                                "_resetTransform",
                                "Material",
                                "Transformations",
                                "MotionBlur",
                                "Textures",
                            ],
                        );
                        let b = by_id[base];
                        let Some((geometry, base_material, base_m)) = resolved[b] else {
                            return Err(self.diag(
                                Some(node),
                                path,
                                format!("base mesh {base} could not be loaded (see its error)"),
                            ));
                        };
                        let material = if node.get("Material").is_some() {
                            self.material_ref(node, path, materials)?
                        } else {
                            base_material
                        };
                        let reset = match node.get("_resetTransform") {
                            Some(n) => match self
                                .text(n, &format!("{path}._resetTransform"))?
                                .trim()
                                .to_ascii_lowercase()
                                .as_str()
                            {
                                "true" | "1" => true,
                                "false" | "0" | "" => false,
                                other => {
                                    return Err(self.diag(
                                        Some(n),
                                        &format!("{path}._resetTransform"),
                                        format!("expected true or false, found \"{other}\""),
                                    ));
                                }
                            },
                            None => false,
                        };
                        let own = self.transform_of(node, path, transforms)?;
                        Ok((geometry, material, if reset { own } else { own * base_m }))
                    })(),
                };
                match r {
                    Ok(v) => resolved[cur] = Some(v),
                    Err(d) => {
                        self.errors.push(d);
                        failed[cur] = true;
                    }
                }
            }
        }
        for (i, e) in entries.iter().enumerate() {
            let Some((geometry, material, world_from_object)) = resolved[i] else { continue };
            let Some(motion) = self.keep(self.opt_vec3(e.node, &e.path, "MotionBlur", Vec3::ZERO)) else { continue };
            if motion != Vec3::ZERO {
                self.unsupported(e.node, &e.path, "MotionBlur", "motion blur");
            }
            out.meshes.push(MeshObjectDesc { geometry, material, world_from_object, motion });
        }
    }

    /// Loose triangles: grouped into one geometry per (material, transformation) so that a scene of
    /// many triangles still gets a proper BVH.
    fn triangles(
        &mut self,
        os: &Node,
        transforms: &Transforms,
        vertices: &[Vec3],
        materials: &Materials,
        out: &mut Objects,
    ) {
        let mut groups: Vec<(u32, DMat4, Vec<Vec3>, String)> = Vec::new();
        for (node, path) in elements(os, "Objects", "Triangle") {
            self.check_keys(node, &path, &["_id", "Material", "Indices", "Transformations", "Textures"]);
            let t = (|| {
                let material = self.material_ref(node, &path, materials)?;
                let n = self.require(node, &path, "Indices")?;
                let ipath = format!("{path}.Indices");
                let v = self.numbers(n, &ipath, Some(3))?;
                let mut corners = [Vec3::ZERO; 3];
                for (k, &i) in v.iter().enumerate() {
                    if i.fract() != 0.0 || i < 1.0 || i as usize > vertices.len() {
                        return Err(self
                            .diag(Some(n), &ipath, format!("vertex {i} does not exist"))
                            .help(format!("VertexData has {} vertices, numbered from 1", vertices.len())));
                    }
                    corners[k] = vertices[i as usize - 1];
                }
                let m = self.transform_of(node, &path, transforms)?;
                Ok((material, m, corners))
            })();
            let Some((material, m, corners)) = self.keep(t) else { continue };
            match groups.iter_mut().find(|g| g.0 == material && g.1 == m) {
                Some(g) => g.2.extend(corners),
                None => groups.push((material, m, corners.to_vec(), path.clone())),
            }
        }
        for (material, world_from_object, positions, origin) in groups {
            let triangles = (0..positions.len() as u32 / 3).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect();
            out.geometries.push(GeometryDesc {
                source: GeometrySource::Inline { positions, triangles },
                shading: Shading::Flat,
                origin,
            });
            out.meshes.push(MeshObjectDesc {
                geometry: out.geometries.len() - 1,
                material,
                world_from_object,
                motion: Vec3::ZERO,
            });
        }
    }
}

/// The axis each number of a vertex goes to, from a layout like "xyz" or "xzy".
fn axis_order(t: &str) -> Option<[usize; 3]> {
    let t = t.trim().to_ascii_lowercase();
    let b = t.as_bytes();
    if b.len() != 3 {
        return None;
    }
    let mut order = [0usize; 3];
    for (k, c) in b.iter().enumerate() {
        order[k] = match c {
            b'x' => 0,
            b'y' => 1,
            b'z' => 2,
            _ => return None,
        };
    }
    let mut seen = order;
    seen.sort_unstable();
    (seen == [0, 1, 2]).then_some(order)
}

fn abbreviate(s: &str) -> String {
    if s.chars().count() <= 60 { s.to_string() } else { format!("{}...", s.chars().take(57).collect::<String>()) }
}

fn list(ids: &[&str]) -> String {
    if ids.len() <= 20 { ids.join(", ") } else { format!("{}, ... ({} in all)", ids[..20].join(", "), ids.len()) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    const CAMERA: &str = r#""Cameras": {"Camera": {"_id": "1", "Position": "0 0 0", "Gaze": "0 0 -1", "Up": "0 1 0",
        "NearPlane": "-1 1 -1 1", "NearDistance": "1", "ImageResolution": "4 4", "ImageName": "a.png"}}"#;

    fn scene(body: &str) -> Result<SceneDesc> {
        let text = format!(
            r#"{{"Scene": {{ {CAMERA}, "Materials": {{"Material": [{{"_id": "1"}}, {{"_id": "2"}}]}}, {body} }}}}"#
        );
        load_tree(&json::parse(&text).expect("test JSON"), Path::new("t.json"))
    }

    fn errors(body: &str) -> String {
        match scene(body) {
            Err(Error::Scene(d)) => d.iter().map(|d| d.to_string()).collect::<Vec<_>>().join("\n"),
            Err(e) => panic!("unexpected error {e}"),
            Ok(_) => panic!("loaded a bad scene"),
        }
    }

    const TRANSFORMS: &str = r#""Transformations": {
        "Translation": [{"_id": "1", "_data": "1 0 0"}, {"_id": "2", "_data": "0 0 5"}],
        "Scaling": {"_id": "1", "_data": "2 2 2"},
        "Rotation": {"_id": "1", "_data": "90 0 0 1"},
        "Composite": {"_id": "1", "_data": "1 0 0 0  0 1 0 3  0 0 1 0  0 0 0 1"}},
        "VertexData": {"_data": "0 0 0  1 0 0  0 1 0"}"#;

    fn mesh_matrices(objects: &str) -> Vec<DMat4> {
        let d = scene(&format!("{TRANSFORMS}, \"Objects\": {{ {objects} }}")).unwrap();
        d.meshes.iter().map(|m| m.world_from_object).collect()
    }

    fn apply(m: DMat4, p: [f64; 3]) -> DVec3 {
        m.transform_point3(DVec3::from(p))
    }

    #[test]
    fn transformations_apply_left_to_right() {
        // "t1 s1": translate by x then scale by 2, so the origin lands at (2, 0, 0).
        let m = mesh_matrices(
            r#""Mesh": {"_id": "1", "Material": "1", "Transformations": "t1 s1", "Faces": {"_data": "1 2 3"}}"#,
        );
        assert!((apply(m[0], [0.0; 3]) - DVec3::new(2.0, 0.0, 0.0)).length() < 1e-12);
        // "s1 t1": scale first, then translate: (1, 0, 0).
        let m = mesh_matrices(
            r#""Mesh": {"_id": "1", "Material": "1", "Transformations": "s1 t1", "Faces": {"_data": "1 2 3"}}"#,
        );
        assert!((apply(m[0], [0.0; 3]) - DVec3::new(1.0, 0.0, 0.0)).length() < 1e-12);
        // Rotation is counter-clockwise in degrees; composite is row-major.
        let m = mesh_matrices(
            r#""Mesh": {"_id": "1", "Material": "1", "Transformations": "r1 c1", "Faces": {"_data": "1 2 3"}}"#,
        );
        assert!((apply(m[0], [1.0, 0.0, 0.0]) - DVec3::new(0.0, 4.0, 0.0)).length() < 1e-12);
    }

    #[test]
    fn instance_chains_compose_or_reset() {
        let m = mesh_matrices(
            r#""Mesh": {"_id": "1", "Material": "2", "Transformations": "t1", "Faces": {"_data": "1 2 3"}},
               "MeshInstance": [
                 {"_id": "4", "_baseMeshId": "3", "Transformations": "t2"},
                 {"_id": "2", "_baseMeshId": "1", "Transformations": "s1"},
                 {"_id": "3", "_baseMeshId": "2", "_resetTransform": "false", "Transformations": "t2", "Material": "1"},
                 {"_id": "5", "_baseMeshId": "3", "_resetTransform": "true", "Transformations": "t2"}]"#,
        );
        let d = scene(&format!(
            "{TRANSFORMS}, \"Objects\": {{ \"Mesh\": {{\"_id\": \"1\", \"Material\": \"2\", \"Faces\": {{\"_data\": \"1 2 3\"}}}}, \"MeshInstance\": {{\"_id\": \"2\", \"_baseMeshId\": \"1\"}} }}"
        ))
        .unwrap();
        // One geometry shared by the mesh and its instance; the instance inherits the material.
        assert_eq!(d.geometries.len(), 1);
        assert_eq!((d.meshes[0].geometry, d.meshes[1].geometry), (0, 0));
        assert_eq!(d.meshes[1].material, 1);
        let o = [0.0; 3];
        assert!((apply(m[0], o) - DVec3::new(1.0, 0.0, 0.0)).length() < 1e-12); // mesh: t1
        // Instances in file order 4, 2, 3, 5.
        assert!((apply(m[1], o) - DVec3::new(2.0, 0.0, 10.0)).length() < 1e-12); // 4 = t2 * 3
        assert!((apply(m[2], o) - DVec3::new(2.0, 0.0, 0.0)).length() < 1e-12); // 2 = s1 * t1
        assert!((apply(m[3], o) - DVec3::new(2.0, 0.0, 5.0)).length() < 1e-12); // 3 = t2 * 2
        assert!((apply(m[4], o) - DVec3::new(0.0, 0.0, 5.0)).length() < 1e-12); // 5 = t2 only
    }

    #[test]
    fn instance_cycles_and_missing_bases_are_reported() {
        let e = errors(&format!(
            "{TRANSFORMS}, \"Objects\": {{ \"MeshInstance\": [{{\"_id\": \"2\", \"_baseMeshId\": \"3\"}}, {{\"_id\": \"3\", \"_baseMeshId\": \"2\"}}, {{\"_id\": \"4\", \"_baseMeshId\": \"9\"}}] }}"
        ));
        assert!(e.contains("instance cycle"), "{e}");
        assert!(e.contains("base mesh 9 does not exist"), "{e}");
    }

    #[test]
    fn bad_references_name_what_exists() {
        let e = errors(&format!(
            "{TRANSFORMS}, \"Objects\": {{ \"Mesh\": {{\"_id\": \"1\", \"Material\": \"1\", \"Transformations\": \"t7\", \"Faces\": {{\"_data\": \"1 2 4\"}}}}, \"Sphere\": {{\"_id\": \"1\", \"Material\": \"3\", \"Center\": \"1\", \"Radius\": \"1\"}} }}"
        ));
        assert!(e.contains("Objects.Sphere.Material: unknown material id \"3\""), "{e}");
        assert!(e.contains("defined material ids: 1, 2"), "{e}");
        // One error per mesh: the first problem found there (the faces), with the vertex count.
        assert!(e.contains("face 1 uses vertex 4, which does not exist"), "{e}");
        assert!(e.contains("VertexData has 3 vertices"), "{e}");
        let e = errors(&format!(
            "{TRANSFORMS}, \"Objects\": {{ \"Mesh\": {{\"_id\": \"1\", \"Material\": \"1\", \"Transformations\": \"t7\", \"Faces\": {{\"_data\": \"1 2 3\"}}}} }}"
        ));
        assert!(
            e.contains("refers to Translation 7, which is not defined") && e.contains("defined Translation ids: 1, 2"),
            "{e}"
        );
    }

    #[test]
    fn numbers_are_checked() {
        let e = errors(r#""VertexData": {"_data": "0 0 nan 1 0 0 0 1 0"}"#);
        assert!(e.contains("only finite numbers"), "{e}");
        let e = errors(r#""BackgroundColor": "1 2", "VertexData": {"_data": "0 0 x"}"#);
        assert!(e.contains("Scene.BackgroundColor: expected 3 numbers, found 2"), "{e}");
        assert!(e.contains("\"x\" (item 3) is not a number"), "{e}");
    }

    #[test]
    fn look_at_camera_and_vertex_layouts() {
        let text = r#"{"Scene": {"Cameras": {"Camera": {"_id": "1", "_type": "lookAt", "Position": "0 0 5",
            "GazePoint": "0 0 0", "Up": "0 1 0", "FovY": "90", "NearDistance": "1", "ImageResolution": "20 10",
            "ImageName": "a.png"}}, "VertexData": {"_data": "1 2 3", "_type": "xzy"},
            "Materials": {"Material": {"_id": "1"}},
            "Objects": {"Sphere": {"_id": "1", "Material": "1", "Center": "1", "Radius": "1"}}}}"#;
        let d = load_tree(&json::parse(text).unwrap(), Path::new("t.json")).unwrap();
        let c = &d.cameras[0];
        assert!((c.w - Vec3::Z).length() < 1e-6);
        assert!((c.near_plane[3] - 1.0).abs() < 1e-6 && (c.near_plane[1] - 2.0).abs() < 1e-6);
        assert_eq!(d.spheres[0].center, Vec3::new(1.0, 3.0, 2.0));
        assert_eq!(d.settings.max_recursion_depth, DEFAULT_MAX_RECURSION_DEPTH);
    }

    #[test]
    fn unknown_keys_warn_and_missing_cameras_fail() {
        let d = scene(r#""Fog": "1", "VertexData": {"_data": "0 0 0"}"#).unwrap();
        assert!(d.warnings.iter().any(|w| w.path == "Scene.Fog" && w.message.contains("unknown key")));
        let e = load_tree(&json::parse(r#"{"Scene": {}}"#).unwrap(), Path::new("t.json")).unwrap_err().to_string();
        assert!(e.contains("no cameras"), "{e}");
        let e = load_tree(&json::parse(r#"{"scene": {}}"#).unwrap(), Path::new("t.json")).unwrap_err().to_string();
        assert!(e.contains("no \"Scene\" object"), "{e}");
    }
}
