//! `VertexData` and the simple objects: spheres, planes and loose triangles (meshes and their
//! instances are in `meshes`).
//!
//! ```json
//! "VertexData": {"_data": "x y z  x y z ...", "_type": "xyz"},   // any ordering of x, y, z
//! "Objects": {"Sphere": {"_id": "1", "Material": "1", "Center": "3", "Radius": "0.5", "Transformations": "t1"},
//!             "Plane": {"_id": "1", "Material": "1", "Point": "4", "Normal": "0 1 0"},
//!             "Triangle": {"_id": "1", "Material": "1", "Indices": "1 2 3"}}
//! ```
//! Vertex references (`Center`, `Point`, `Indices`) are 1-based (0-based with
//! `"ZeroBasedIndexing": "true"` at scene level). A zero radius or plane normal is
//! an error; a negative radius is warned about and its absolute value used.

use super::values::{NUMBER_LIMIT, abbreviate, elements, origin_of};
use super::{Ctx, Materials, Objects, R, Transforms};
use crate::geometry::mesh::Shading;
use crate::geometry::plane::Plane;
use crate::scene::desc::{EmitterDesc, EmitterShape, GeometryDesc, GeometrySource, MeshObjectDesc, Origin, SphereDesc};
use crate::scene::tree::{Node, Value};
use glam::{DMat4, DVec3, Vec2, Vec3};

impl Ctx {
    pub(super) fn vertices(&mut self, scene: &Node) -> Vec<Vec3> {
        let Some(vd) = scene.get("VertexData") else { return Vec::new() };
        let path = "Scene.VertexData";
        let order = match vd.get("_type") {
            None => Some([0, 1, 2]),
            Some(t) => self.text(t, &format!("{path}._type")).ok().and_then(axis_order),
        };
        let Some(order) = order else {
            let d = self
                .diag(vd.get("_type"), &format!("{path}._type"), "unknown vertex layout")
                .with_help("accepted: xyz or another ordering of x, y, z");
            self.errors.push(d);
            return Vec::new();
        };
        let data = match &vd.value {
            Value::Text(_) => vd,
            Value::Null => return Vec::new(),
            Value::List(_) => {
                let d = self.diag(Some(vd), path, format!("expected an object or a string, found {}", vd.kind_name()));
                self.errors.push(d.with_help("VertexData is {\"_data\": \"x y z  x y z ...\"}"));
                return Vec::new();
            }
            _ => match vd.get("_data") {
                Some(d) => d,
                None => return Vec::new(), // PLY-only scenes leave it empty
            },
        };
        let dpath = format!("{path}._data");
        let Some(nums) = self.keep(self.numbers(data, &dpath, None)) else { return Vec::new() };
        if nums.len() % 3 != 0 {
            let d =
                self.diag(Some(data), &dpath, format!("{} numbers is not a whole number of xyz triples", nums.len()));
            self.errors.push(d.with_help(format!("the last vertex has {} of its 3 numbers", nums.len() % 3)));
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

    /// A 1-based vertex reference (`Center`, `Point`).
    fn vertex_ref(&self, node: &Node, path: &str, key: &str, vertices: &[Vec3]) -> R<Vec3> {
        let n = self.require(node, path, key)?;
        let p = format!("{path}.{key}");
        let text = self.text(n, &p)?.trim();
        let base = self.index_base;
        let help = || {
            let coordinates = text.split_ascii_whitespace().count() == 3;
            let note =
                if coordinates { format!("{key} is the number of a vertex, not coordinates; ") } else { String::new() };
            format!("{note}VertexData has {} vertices, numbered from {base}", vertices.len())
        };
        let base = u64::from(base);
        match text.parse::<u64>() {
            Ok(i) if i >= base && i - base < vertices.len() as u64 => Ok(vertices[(i - base) as usize]),
            Ok(i) => Err(self.diag(Some(n), &p, format!("vertex {i} does not exist")).with_help(help())),
            Err(_) => Err(self
                .diag(Some(n), &p, format!("expected a vertex number, found \"{}\"", abbreviate(text)))
                .with_help(help())),
        }
    }

    pub(super) fn objects(
        &mut self,
        scene: &Node,
        transforms: &Transforms,
        vertices: &[Vec3],
        materials: &Materials,
    ) -> Objects {
        let mut out = Objects::default();
        if scene.get("Objects").is_some_and(|o| !matches!(o.value, Value::Map(_) | Value::Null)) {
            self.section(scene, "Objects", "Mesh, MeshInstance, Triangle, Sphere and Plane");
            return out;
        }
        let Some(os) = scene.get("Objects").filter(|o| o.value != Value::Null) else {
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
        self.meshes_and_instances(os, transforms, vertices, materials, &mut out);
        self.light_meshes(os, transforms, vertices, materials, &mut out);
        self.triangles(os, transforms, vertices, materials, &mut out);
        self.spheres(os, transforms, vertices, materials, &mut out, false);
        self.spheres(os, transforms, vertices, materials, &mut out, true);
        self.planes(os, transforms, vertices, materials, &mut out);
        out
    }

    /// `Sphere`s, or with `emitting` the `LightSphere`s (spheres with a `Radiance`, which do not
    /// move).
    fn spheres(
        &mut self,
        os: &Node,
        transforms: &Transforms,
        vertices: &[Vec3],
        materials: &Materials,
        out: &mut Objects,
        emitting: bool,
    ) {
        let key = if emitting { "LightSphere" } else { "Sphere" };
        for (node, path) in elements(os, "Objects", key) {
            let known: &[&str] = if emitting {
                &["_id", "Material", "Center", "Radius", "Transformations", "Textures", "Radiance"]
            } else {
                &["_id", "Material", "Center", "Radius", "Transformations", "MotionBlur", "Textures"]
            };
            self.check_object_keys(node, &path, known);
            let radiance = if emitting {
                let r = self.radiance(node, &path);
                match self.keep(r) {
                    Some(r) => r,
                    None => continue,
                }
            } else {
                Vec3::ZERO
            };
            let s = (|| {
                let material = self.material_ref(node, &path, materials)?;
                let center = self.vertex_ref(node, &path, "Center", vertices)?;
                let rn = self.require(node, &path, "Radius")?;
                let radius = self.f64_of(rn, &format!("{path}.Radius"))? as f32;
                if radius == 0.0 {
                    return Err(self.diag(Some(rn), &format!("{path}.Radius"), "radius is zero"));
                }
                let world_from_object = self.transform_of(node, &path, transforms)?;
                let r = Vec3::splat(radius.abs());
                if !world_box_is_finite(&world_from_object, center - r, center + r) {
                    return Err(self.diag(
                        Some(rn),
                        &format!("{path}.Radius"),
                        "the sphere (placed by its transformations) reaches beyond the accepted range (1e18)",
                    ));
                }
                let motion = if emitting { Vec3::ZERO } else { self.opt_vec3(node, &path, "MotionBlur", Vec3::ZERO)? };
                let origin = origin_of(node, &path);
                let s = SphereDesc { center, radius: radius.abs(), material, world_from_object, motion, origin };
                Ok((s, radius < 0.0))
            })();
            let Some((mut s, negative)) = self.keep(s) else { continue };
            match self.object_material(node, &path, s.material) {
                Ok(m) => s.material = m,
                Err(d) => {
                    self.errors.push(d);
                    continue;
                }
            }
            if negative {
                let d = self.diag(
                    node.get("Radius"),
                    &format!("{path}.Radius"),
                    format!("negative radius; its absolute value {} is used", s.radius),
                );
                self.warn(d);
            }
            out.spheres.push(s);
            if emitting {
                out.emitters.push(EmitterDesc {
                    shape: EmitterShape::Sphere(out.spheres.len() - 1),
                    radiance,
                    origin: path.clone(),
                });
            }
        }
    }

    /// The `Radiance` of an emissive object (required; negative is warned about).
    pub(super) fn radiance(&mut self, node: &Node, path: &str) -> R<Vec3> {
        let r = self.vec3(node, path, "Radiance")?;
        if r.min_element() < 0.0 {
            let d = self.diag(node.get("Radiance"), &format!("{path}.Radiance"), "negative radiance (it darkens)");
            self.warn(d);
        }
        Ok(r)
    }

    fn planes(
        &mut self,
        os: &Node,
        transforms: &Transforms,
        vertices: &[Vec3],
        materials: &Materials,
        out: &mut Objects,
    ) {
        for (node, path) in elements(os, "Objects", "Plane") {
            self.check_object_keys(node, &path, &["_id", "Material", "Point", "Normal", "Transformations", "Textures"]);
            let p = (|| {
                let material = self.material_ref(node, &path, materials)?;
                let point = self.vertex_ref(node, &path, "Point", vertices)?;
                let normal = self.vec3(node, &path, "Normal")?.as_dvec3();
                if normal.length_squared() == 0.0 {
                    return Err(self.diag(node.get("Normal"), &format!("{path}.Normal"), "the plane normal is zero"));
                }
                let m = self.transform_of(node, &path, transforms)?;
                let point = m.transform_point3(point.as_dvec3()).as_vec3();
                let normal = m.inverse().transpose().transform_vector3(normal).normalize_or_zero().as_vec3();
                if !point.is_finite() || normal == Vec3::ZERO || !normal.is_finite() {
                    return Err(self.diag(
                        Some(node),
                        &path,
                        "the plane (placed by its transformations) is out of 32-bit float range",
                    ));
                }
                Ok(Plane::new(point, normal, material))
            })();
            let Some(mut p) = self.keep(p) else { continue };
            match self.object_material(node, &path, p.material) {
                Ok(m) => p.material = m,
                Err(d) => {
                    self.errors.push(d);
                    continue;
                }
            }
            out.planes.push(p);
            out.plane_origins.push(origin_of(node, &path));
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
        let mut groups: Vec<TriangleGroup> = Vec::new();
        for (node, path) in elements(os, "Objects", "Triangle") {
            self.check_object_keys(node, &path, &["_id", "Material", "Indices", "Transformations", "Textures"]);
            let t = (|| {
                let material = self.material_ref(node, &path, materials)?;
                let n = self.require(node, &path, "Indices")?;
                let ipath = format!("{path}.Indices");
                let v = self.numbers(n, &ipath, Some(3))?;
                let mut corners = [Vec3::ZERO; 3];
                let mut uvs = [Vec2::ZERO; 3];
                for (k, &i) in v.iter().enumerate() {
                    let base = f64::from(self.index_base);
                    let help = || format!("VertexData has {} vertices, numbered from {base}", vertices.len());
                    if i.fract() != 0.0 {
                        return Err(self
                            .diag(Some(n), &ipath, format!("vertex index {i} is not a whole number"))
                            .with_help(help()));
                    }
                    if i < base || i - base >= vertices.len() as f64 {
                        return Err(self.diag(Some(n), &ipath, format!("vertex {i} does not exist")).with_help(help()));
                    }
                    corners[k] = vertices[(i - base) as usize];
                    uvs[k] = self.tex_coords.get((i - base) as usize).copied().unwrap_or(Vec2::ZERO);
                }
                let m = self.transform_of(node, &path, transforms)?;
                Ok((material, m, corners, uvs))
            })();
            let Some((material, m, corners, uvs)) = self.keep(t) else { continue };
            let material = match self.object_material(node, &path, material) {
                Ok(m) => m,
                Err(d) => {
                    self.errors.push(d);
                    continue;
                }
            };
            if zero_area(corners[0], corners[1], corners[2]) {
                let d = self.diag(node.get("Indices"), &format!("{path}.Indices"), "zero-area triangle skipped");
                self.warn(d);
                continue;
            }
            match groups.iter_mut().find(|g| g.0 == material && g.1 == m) {
                Some(g) => {
                    g.2.extend(corners);
                    g.3.extend(uvs);
                }
                None => groups.push((material, m, corners.to_vec(), uvs.to_vec(), origin_of(node, &path))),
            }
        }
        let with_uvs = !self.tex_coords.is_empty();
        for (material, world_from_object, positions, uvs, first) in groups {
            let triangles = (0..positions.len() as u32 / 3).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect();
            out.geometries.push(GeometryDesc {
                source: GeometrySource::Inline { positions, triangles },
                shading: Shading::Flat,
                origin: first.path.clone(),
                uvs: with_uvs.then_some(uvs),
            });
            out.meshes.push(MeshObjectDesc {
                geometry: out.geometries.len() - 1,
                material,
                world_from_object,
                motion: Vec3::ZERO,
                origin: first,
            });
        }
    }
}

/// Loose triangles of one material and transformation: corners, their uvs, and where the first is.
type TriangleGroup = (u32, DMat4, Vec<Vec3>, Vec<Vec2>, Origin);

/// Whether a triangle has no area (or one that overflows), as the mesh builder judges it.
pub(super) fn zero_area(a: Vec3, b: Vec3, c: Vec3) -> bool {
    let cross = (b - a).cross(c - a);
    !(cross.length_squared() > 0.0 && cross.is_finite())
}

/// Whether the box `lo..hi`, placed by `m`, stays within f32 range.
fn world_box_is_finite(m: &DMat4, lo: Vec3, hi: Vec3) -> bool {
    (0..8).all(|i| {
        let pick = |bit: u32, a: f32, b: f32| f64::from(if i & (1 << bit) == 0 { a } else { b });
        let corner = DVec3::new(pick(0, lo.x, hi.x), pick(1, lo.y, hi.y), pick(2, lo.z, hi.z));
        let p = m.transform_point3(corner);
        p.is_finite() && p.abs().max_element() <= NUMBER_LIMIT
    })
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
