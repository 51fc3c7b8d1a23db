//! Meshes and `MeshInstance`s, which share one id space and may form chains.
//!
//! ```json
//! "Objects": {"Mesh": [{"_id": "1", "Material": "1", "_shadingMode": "smooth", "Transformations": "s1",
//!                       "Faces": {"_data": "1 2 3  1 3 4", "_vertexOffset": "0"}},
//!                      {"_id": "2", "Material": "2", "Faces": {"_plyFile": "ply/bunny.ply"}}],
//!             "MeshInstance": {"_id": "3", "_baseMeshId": "2", "_resetTransform": "false",
//!                              "Material": "1", "Transformations": "t1"}}
//! ```
//! Face indices are 1-based into `VertexData` (0-based with `ZeroBasedIndexing`), plus
//! `_vertexOffset`; `_textureOffset` is named as not supported yet; PLY paths are relative to
//! the scene file's folder and must name a file that exists (its contents are read by `build`).
//! An instance takes its base's geometry, its own `Material` or else its base's, and its own
//! transformations times its base's (only its own with `_resetTransform`). Bases that do not
//! exist and cycles of instances are errors.

use super::objects::zero_area;
use super::values::{abbreviate, elements, id_list, origin_of};
use super::{Ctx, Materials, Objects, R, Transforms};
use crate::geometry::mesh::Shading;
use crate::scene::desc::{EmitterDesc, EmitterShape, GeometryDesc, GeometrySource, MeshObjectDesc};
use crate::scene::tree::{Node, Value};
use glam::{DMat4, Vec3};
use std::collections::HashMap;
use std::path::Path;

/// A Mesh or MeshInstance element.
struct Entry<'n> {
    node: &'n Node,
    path: String,
    /// `_baseMeshId`, for instances.
    base: Option<String>,
}

/// What an entry resolves to: geometry index, material index, world-from-object.
type Resolved = (usize, u32, DMat4);

impl Ctx {
    fn shading_of(&self, node: &Node, path: &str) -> R<Shading> {
        match node.get("_shadingMode") {
            None => Ok(Shading::Flat),
            Some(n) => match self.text(n, &format!("{path}._shadingMode"))?.trim().to_ascii_lowercase().as_str() {
                "smooth" => Ok(Shading::Smooth),
                "flat" | "" => Ok(Shading::Flat),
                other => Err(self
                    .diag(
                        Some(n),
                        &format!("{path}._shadingMode"),
                        format!("unknown shading mode \"{}\"", abbreviate(other)),
                    )
                    .with_help("accepted: smooth, flat")),
            },
        }
    }

    /// Reads a Mesh's faces into a geometry; zero-area faces are dropped with a warning.
    fn mesh_geometry(&mut self, node: &Node, path: &str, vertices: &[Vec3]) -> R<GeometryDesc> {
        let faces = self.require(node, path, "Faces")?;
        let fpath = format!("{path}.Faces");
        self.check_keys(faces, &fpath, &["_data", "_type", "_plyFile", "_vertexOffset", "_textureOffset"]);
        let shading = self.shading_of(node, path)?;
        if let Some(ply) = faces.get("_plyFile") {
            let ppath = format!("{fpath}._plyFile");
            let rel = self.text(ply, &ppath)?.trim();
            if rel.is_empty() {
                return Err(self.diag(Some(ply), &ppath, "empty PLY file name"));
            }
            let dir = self.file.parent().unwrap_or(Path::new(""));
            let full = dir.join(rel);
            let problem = match std::fs::metadata(&full) {
                Ok(m) if m.is_file() => None,
                Ok(_) => Some("is not a regular file".to_string()),
                Err(e) => Some(format!("cannot be opened: {e}")),
            };
            if let Some(problem) = problem {
                return Err(self
                    .diag(Some(ply), &ppath, format!("PLY file \"{}\" {problem}", abbreviate(rel)))
                    .with_help(format!("looked for {} (relative to the scene file's folder)", full.display())));
            }
            return Ok(GeometryDesc {
                source: GeometrySource::Ply(full),
                shading,
                origin: path.to_string(),
                uvs: None,
            });
        }
        if let Some(t) = faces.get("_type") {
            let ty = self.text(t, &format!("{fpath}._type"))?.trim();
            if !ty.eq_ignore_ascii_case("triangle") {
                return Err(self
                    .diag(Some(t), &format!("{fpath}._type"), format!("unknown face type \"{}\"", abbreviate(ty)))
                    .with_help("accepted: triangle"));
            }
        }
        let offset = match faces.get("_vertexOffset") {
            Some(n) => self.int_of(n, &format!("{fpath}._vertexOffset"), -(u32::MAX as i64), u32::MAX as i64)?,
            None => 0,
        };
        let tex_offset = match faces.get("_textureOffset") {
            Some(n) => self.int_of(n, &format!("{fpath}._textureOffset"), -(u32::MAX as i64), u32::MAX as i64)?,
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
                self.diag(Some(data), &dpath, format!("\"{}\" (item {}) is not a vertex index", abbreviate(tok), i + 1))
            })?;
            let v = v.saturating_add(offset);
            let base = i64::from(self.index_base);
            if v < base || (v - base) as u64 >= vertices.len() as u64 {
                let shown = if offset == 0 { String::new() } else { format!(" (with _vertexOffset {offset})") };
                return Err(self
                    .diag(
                        Some(data),
                        &dpath,
                        format!("face {} uses vertex {v}{shown}, which does not exist", i / 3 + 1),
                    )
                    .with_help(format!("VertexData has {} vertices, numbered from {base}", vertices.len())));
            }
            idx.push((v - base) as u32);
        }
        if idx.len() % 3 != 0 {
            return Err(self.diag(
                Some(data),
                &dpath,
                format!("{} indices is not a whole number of triangles", idx.len()),
            ));
        }
        let (mut kept, mut skipped, mut first) = (Vec::with_capacity(idx.len()), 0, None);
        for (f, c) in idx.chunks_exact(3).enumerate() {
            let [a, b, d] = [c[0], c[1], c[2]].map(|i| vertices.get(i as usize).copied().unwrap_or(Vec3::ZERO));
            if zero_area(a, b, d) {
                skipped += 1;
                let b = self.index_base;
                first.get_or_insert((f + 1, [c[0] + b, c[1] + b, c[2] + b]));
            } else {
                kept.extend_from_slice(c);
            }
        }
        if let Some((f, [a, b, c])) = first {
            let d = self.diag(
                Some(data),
                &dpath,
                format!("{skipped} zero-area face(s) skipped (the first is face {f}, vertices {a} {b} {c})"),
            );
            self.warn(d);
        } else if idx.is_empty() {
            let d = self.diag(Some(data), &dpath, "the mesh has no faces; it shows nothing");
            self.warn(d);
        }
        // Compact to the vertices this mesh uses, so meshes own only their geometry.
        let mut remap = HashMap::new();
        let mut positions = Vec::new();
        let triangles = kept
            .chunks_exact(3)
            .map(|c| {
                [c[0], c[1], c[2]].map(|g| {
                    *remap.entry(g).or_insert_with(|| {
                        positions.push(vertices.get(g as usize).copied().unwrap_or(Vec3::ZERO));
                        positions.len() as u32 - 1
                    })
                })
            })
            .collect();
        // Texture coordinates: vertex g (0-based, after _vertexOffset) reads TexCoordData entry
        // g - _vertexOffset + _textureOffset.
        let uvs = if self.tex_coords.is_empty() {
            None
        } else {
            let mut order: Vec<(u32, u32)> = remap.iter().map(|(&g, &k)| (k, g)).collect();
            order.sort_unstable();
            let mut uvs = Vec::with_capacity(order.len());
            for (_, g) in order {
                let t = i64::from(g) - offset + tex_offset;
                match usize::try_from(t).ok().and_then(|t| self.tex_coords.get(t)) {
                    Some(&uv) => uvs.push(uv),
                    None => {
                        let base = i64::from(self.index_base);
                        return Err(self
                            .diag(
                                Some(data),
                                &dpath,
                                format!(
                                    "a face uses texture coordinate {} (with _textureOffset {tex_offset}), which does not exist",
                                    t + base
                                ),
                            )
                            .with_help(format!(
                                "TexCoordData has {} (u, v) pairs, numbered from {base}",
                                self.tex_coords.len()
                            )));
                    }
                }
            }
            Some(uvs)
        };
        Ok(GeometryDesc {
            source: GeometrySource::Inline { positions, triangles },
            shading,
            origin: path.to_string(),
            uvs,
        })
    }

    pub(super) fn meshes_and_instances(
        &mut self,
        os: &Node,
        transforms: &Transforms,
        vertices: &[Vec3],
        materials: &Materials,
        out: &mut Objects,
    ) {
        let (entries, by_id) = self.mesh_entries(os);
        let n = entries.len();
        let mut resolved: Vec<Option<Resolved>> = vec![None; n];
        let mut failed = vec![false; n];
        let mut on_chain = vec![false; n];
        for start in 0..n {
            if resolved[start].is_some() || failed[start] {
                continue;
            }
            // Walk down the bases to a mesh or to something already settled.
            let mut chain = vec![start];
            on_chain[start] = true;
            let mut broken = false;
            while let Some(&cur) = chain.last() {
                let Some(base) = &entries[cur].base else { break };
                let e = &entries[cur];
                let bpath = format!("{}._baseMeshId", e.path);
                match by_id.get(base) {
                    Some(&b) if on_chain[b] => {
                        let from = chain.iter().position(|&i| i == b).unwrap_or(0);
                        let mut names: Vec<&str> = chain[from..].iter().map(|&i| entries[i].path.as_str()).collect();
                        names.push(entries[b].path.as_str());
                        if names.len() > 8 {
                            let k = names.len();
                            names = [&names[..3], &["..."], &names[k - 3..]].concat();
                        }
                        let d = self.diag(
                            e.node.get("_baseMeshId"),
                            &bpath,
                            format!("instance cycle: {}", names.join(" -> ")),
                        );
                        self.errors.push(d);
                        broken = true;
                        break;
                    }
                    Some(&b) if resolved[b].is_some() || failed[b] => break,
                    Some(&b) => {
                        chain.push(b);
                        on_chain[b] = true;
                    }
                    None => {
                        let d = self
                            .diag(
                                e.node.get("_baseMeshId"),
                                &bpath,
                                format!("base mesh {} does not exist", abbreviate(base)),
                            )
                            .with_help(format!(
                                "defined Mesh/MeshInstance ids: {}",
                                id_list(by_id.keys().map(String::as_str))
                            ));
                        self.errors.push(d);
                        broken = true;
                        break;
                    }
                }
            }
            for &i in &chain {
                on_chain[i] = false;
            }
            if broken {
                for &i in &chain {
                    failed[i] = true;
                }
                continue;
            }
            // Resolve from the bottom of the chain up.
            for &cur in chain.iter().rev() {
                let e = &entries[cur];
                let r = match &e.base {
                    None => self.mesh(e.node, &e.path, transforms, vertices, materials, out).map(Some),
                    Some(base) => {
                        // A base that failed has its own error; this instance just fails with it.
                        match by_id.get(base).and_then(|&b| resolved[b]) {
                            Some(b) => self.instance(e.node, &e.path, b, transforms, materials).map(Some),
                            None => Ok(None),
                        }
                    }
                };
                match r {
                    Ok(Some(v)) => resolved[cur] = Some(v),
                    Ok(None) => failed[cur] = true,
                    Err(d) => {
                        self.errors.push(d);
                        failed[cur] = true;
                    }
                }
            }
        }
        for (e, r) in entries.iter().zip(&resolved) {
            let Some((geometry, material, world_from_object)) = *r else { continue };
            let Some(motion) = self.keep(self.opt_vec3(e.node, &e.path, "MotionBlur", Vec3::ZERO)) else { continue };
            let origin = origin_of(e.node, &e.path);
            out.meshes.push(MeshObjectDesc { geometry, material, world_from_object, motion, origin });
        }
    }

    /// The Mesh and MeshInstance elements in file order (meshes first), and their index by id.
    fn mesh_entries<'n>(&mut self, os: &'n Node) -> (Vec<Entry<'n>>, HashMap<String, usize>) {
        let mut by_id: HashMap<String, usize> = HashMap::new();
        let mut entries: Vec<Entry> = Vec::new();
        for key in ["Mesh", "MeshInstance"] {
            let known: &[&str] = if key == "Mesh" {
                &["_id", "_shadingMode", "Material", "Faces", "Transformations", "MotionBlur", "Textures"]
            } else {
                &["_id", "_baseMeshId", "_resetTransform", "Material", "Transformations", "MotionBlur", "Textures"]
            };
            for (node, path) in elements(os, "Objects", key) {
                self.check_object_keys(node, &path, known);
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
                            format!("id {} is already used by {}", abbreviate(&id), entries[prev].path),
                        )
                        .with_help("Mesh and MeshInstance ids share one space");
                    self.errors.push(d);
                    continue;
                }
                by_id.insert(id, entries.len());
                entries.push(Entry { node, path, base });
            }
        }
        (entries, by_id)
    }

    fn mesh(
        &mut self,
        node: &Node,
        path: &str,
        transforms: &Transforms,
        vertices: &[Vec3],
        materials: &Materials,
        out: &mut Objects,
    ) -> R<Resolved> {
        let material = self.material_ref(node, path, materials)?;
        let material = self.object_material(node, path, material)?;
        let geometry = self.mesh_geometry(node, path, vertices)?;
        let m = self.transform_of(node, path, transforms)?;
        out.geometries.push(geometry);
        Ok((out.geometries.len() - 1, material, m))
    }

    /// `LightMesh`es: meshes with a `Radiance`, which are not instanced and do not move (their
    /// ids are their own: the course's files number them from 1 beside the meshes).
    pub(super) fn light_meshes(
        &mut self,
        os: &Node,
        transforms: &Transforms,
        vertices: &[Vec3],
        materials: &Materials,
        out: &mut Objects,
    ) {
        for (node, path) in elements(os, "Objects", "LightMesh") {
            let known = ["_id", "_shadingMode", "Material", "Faces", "Transformations", "Textures", "Radiance"];
            self.check_object_keys(node, &path, &known);
            let r = self.radiance(node, &path).and_then(|radiance| {
                let (geometry, material, world_from_object) =
                    self.mesh(node, &path, transforms, vertices, materials, out)?;
                let origin = origin_of(node, &path);
                Ok((radiance, MeshObjectDesc { geometry, material, world_from_object, motion: Vec3::ZERO, origin }))
            });
            let Some((radiance, mesh)) = self.keep(r) else { continue };
            out.meshes.push(mesh);
            out.emitters.push(EmitterDesc { shape: EmitterShape::Mesh(out.meshes.len() - 1), radiance, origin: path });
        }
    }

    fn instance(
        &mut self,
        node: &Node,
        path: &str,
        base: Resolved,
        transforms: &Transforms,
        materials: &Materials,
    ) -> R<Resolved> {
        let (geometry, base_material, base_m) = base;
        let material =
            if node.get("Material").is_some() { self.material_ref(node, path, materials)? } else { base_material };
        let material = self.object_material(node, path, material)?;
        let reset = self.flag(node, path, "_resetTransform")?;
        let own = self.transform_of(node, path, transforms)?;
        let m = if reset { own } else { own * base_m };
        let m = self.usable(
            m,
            node.get("Transformations").or(Some(node)),
            path,
            "the instance's transformations and its base's compose to a matrix that",
        )?;
        Ok((geometry, material, m))
    }
}
