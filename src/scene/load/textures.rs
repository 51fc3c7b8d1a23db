//! `Textures` (images and texture maps), `TexCoordData`, and the `Textures` of objects.
//!
//! ```json
//! "Textures": {"Images": {"Image": {"_id": "1", "_data": "textures/earth.jpg"}},
//!              "TextureMap": [{"_id": "1", "_type": "image", "ImageId": "1", "DecalMode": "replace_kd",
//!                              "Interpolation": "bilinear", "Normalizer": "255", "BumpFactor": "1"},
//!                             {"_id": "2", "_type": "perlin", "DecalMode": "bump_normal", "NoiseScale": "1",
//!                              "NoiseConversion": "absval", "NumOctaves": "1"},
//!                             {"_id": "3", "_type": "checkerboard", "DecalMode": "blend_kd", "Scale": "5",
//!                              "Offset": "0", "BlackColor": "0 0 0", "WhiteColor": "1 1 1"}]},
//! "TexCoordData": {"_data": "u v  u v ..."},        // one pair per VertexData entry
//! "Objects": {"Sphere": {..., "Textures": "1 2"}}   // also Mesh, MeshInstance, Triangle, Plane
//! ```
//! Image paths are relative to the scene file (they are decoded by `build`, where an unreadable or
//! oversized image is an error); PNG and JPEG images have 8-bit texels, EXR, HDR and PFM ones
//! linear float texels (divided by `Normalizer` like the others). An image file that does not
//! exist, a map with an unknown type or decal mode, or one naming an image that does not exist, is
//! left out with a warning that says so; an object naming a map that does not exist is an error. The first
//! `replace_background` map replaces the background colour. An object with textures gets a
//! material of its own (its material plus the list of maps), shared with every object of the
//! same material and maps.

use super::values::{abbreviate, elements, id_list};
use super::{Ctx, R};
use crate::scene::desc::{TextureDesc, TextureSource};
use crate::scene::tree::{Node, Value};
use crate::texture::{Checkerboard, Decal, Interpolation, NoiseConversion, Perlin};
use glam::{Vec2, Vec3};
use std::collections::HashMap;
use std::path::Path;

/// The scene's texture maps by file id, and the materials objects with textures got.
#[derive(Default)]
pub(super) struct Textures {
    pub list: Vec<TextureDesc>,
    pub ids: HashMap<String, u32>,
    /// Ids of maps that were left out (their warning said why): objects naming them do not
    /// fail again.
    pub dropped: Vec<String>,
    pub background: Option<u32>,
    /// The readable image files by id (texture maps and environment lights name them), and the
    /// ids of images left out because their files are missing (their warning said so).
    pub images: HashMap<String, std::path::PathBuf>,
    pub missing_images: Vec<String>,
    /// Per textured material (numbered after the file's materials): the file's material and the
    /// maps.
    pub materials: Vec<(u32, Vec<u32>)>,
}

impl Ctx {
    /// `TexCoordData`: (u, v) per vertex.
    pub(super) fn tex_coords(&mut self, scene: &Node) -> Vec<Vec2> {
        let Some(td) = scene.get("TexCoordData") else { return Vec::new() };
        let path = "Scene.TexCoordData";
        if let Some(t) = td.get("_type") {
            let ok = self.text(t, &format!("{path}._type")).is_ok_and(|s| s.trim().eq_ignore_ascii_case("uv"));
            if !ok {
                let d = self.diag(Some(t), &format!("{path}._type"), "unknown texture coordinate layout; read as u v");
                self.warn(d.with_help("accepted: uv"));
            }
        }
        let data = match &td.value {
            Value::Null => return Vec::new(),
            Value::Text(_) => td,
            Value::Map(_) => match td.get("_data") {
                Some(d) => d,
                None => return Vec::new(),
            },
            Value::List(_) => {
                let d = self.diag(Some(td), path, format!("expected an object or a string, found {}", td.kind_name()));
                self.errors.push(d.with_help("TexCoordData is {\"_data\": \"u v  u v ...\"}"));
                return Vec::new();
            }
        };
        let dpath = format!("{path}._data");
        let Some(nums) = self.keep(self.numbers(data, &dpath, None)) else { return Vec::new() };
        if nums.len() % 2 != 0 {
            let d = self.diag(Some(data), &dpath, format!("{} numbers is not a whole number of u v pairs", nums.len()));
            self.errors.push(d);
            return Vec::new();
        }
        nums.chunks_exact(2).map(|c| Vec2::new(c[0] as f32, c[1] as f32)).collect()
    }

    /// `Scene.Textures`.
    pub(super) fn textures(&mut self, scene: &Node) -> Textures {
        let mut out = Textures::default();
        let Some(ts) = self.section(scene, "Textures", "Images and TextureMap") else { return out };
        self.check_keys(ts, "Textures", &["Images", "TextureMap"]);
        let mut images: HashMap<String, (std::path::PathBuf, String)> = HashMap::new();
        if let Some(is) = ts.get("Images").filter(|n| n.value != Value::Null) {
            self.check_keys(is, "Textures.Images", &["Image"]);
            for (node, path) in elements(is, "Textures.Images", "Image") {
                let r = (|| {
                    let id = self.id_of(node, &path)?;
                    let rel = self.text(node, &path)?.trim();
                    if rel.is_empty() {
                        return Err(self.diag(Some(node), &path, "empty image file name"));
                    }
                    let full = self.file.parent().unwrap_or(Path::new("")).join(rel);
                    let problem = match std::fs::metadata(&full) {
                        Ok(m) if m.is_file() => None,
                        Ok(_) => Some("is not a regular file".to_string()),
                        Err(e) => Some(format!("cannot be opened: {e}")),
                    };
                    Ok((id, full, rel.to_string(), problem))
                })();
                let Some((id, full, rel, problem)) = self.keep(r) else { continue };
                if let Some(problem) = problem {
                    out.missing_images.push(id);
                    // The scene still renders, without the maps that use this image.
                    let d = self
                        .diag(
                            Some(node),
                            &path,
                            format!(
                                "image file \"{}\" {problem}; texture maps using it are left out",
                                abbreviate(&rel)
                            ),
                        )
                        .with_help(format!("looked for {} (relative to the scene file's folder)", full.display()));
                    self.warn(d);
                    continue;
                }
                images.entry(id).or_insert((full, path));
            }
        }
        out.images = images.iter().map(|(id, (file, _))| (id.clone(), file.clone())).collect();
        for (node, path) in elements(ts, "Textures", "TextureMap") {
            let Some(id) = self.keep(self.id_of(node, &path)) else { continue };
            match self.texture_map(node, &path, &images) {
                Ok(Some(t)) => {
                    if out.ids.contains_key(&id) {
                        let d = self.diag(
                            node.get("_id"),
                            &format!("{path}._id"),
                            format!("texture map id {} is defined twice; the first one is used", abbreviate(&id)),
                        );
                        self.warn(d);
                        continue;
                    }
                    if t.decal == Decal::ReplaceBackground && out.background.is_none() {
                        out.background = Some(out.list.len() as u32);
                    }
                    out.ids.insert(id, out.list.len() as u32);
                    out.list.push(t);
                }
                Ok(None) => out.dropped.push(id),
                Err(d) => {
                    self.errors.push(d);
                    out.dropped.push(id);
                }
            }
        }
        out
    }

    /// One TextureMap; `None` (after a warning) when it is left out.
    fn texture_map(
        &mut self,
        node: &Node,
        path: &str,
        images: &HashMap<String, (std::path::PathBuf, String)>,
    ) -> R<Option<TextureDesc>> {
        self.check_keys(
            node,
            path,
            &[
                "_id",
                "_type",
                "ImageId",
                "DecalMode",
                "Interpolation",
                "Normalizer",
                "BumpFactor",
                "NoiseScale",
                "NoiseConversion",
                "NumOctaves",
                "Scale",
                "Offset",
                "BlackColor",
                "WhiteColor",
            ],
        );
        let word = |cx: &Self, key: &str| -> R<Option<String>> {
            match node.get(key) {
                None => Ok(None),
                Some(n) => Ok(Some(cx.text(n, &format!("{path}.{key}"))?.trim().to_ascii_lowercase())),
            }
        };
        let Some(decal_word) = word(self, "DecalMode")? else {
            let d = self.diag(Some(node), path, "texture map without a DecalMode; left out");
            self.warn(d.with_help(format!("decal modes: {}", Decal::NAMES)));
            return Ok(None);
        };
        let Some(decal) = Decal::parse(&decal_word) else {
            let d = self.diag(
                node.get("DecalMode"),
                &format!("{path}.DecalMode"),
                format!("unknown decal mode \"{}\"; the texture map is left out", abbreviate(&decal_word)),
            );
            self.warn(d.with_help(format!("decal modes: {}", Decal::NAMES)));
            return Ok(None);
        };
        let ty = word(self, "_type")?.unwrap_or_else(|| "image".into());
        let bump_factor = self.opt_f32(node, path, "BumpFactor", 1.0)?;
        let (source, default_normalizer) = match ty.as_str() {
            "image" => {
                let n = self.require(node, path, "ImageId")?;
                let ipath = format!("{path}.ImageId");
                let id = self.text(n, &ipath)?.trim();
                let Some((file, _)) = images.get(id) else {
                    let help = if images.is_empty() {
                        "the scene defines no (readable) images".to_string()
                    } else {
                        format!("defined image ids: {}", id_list(images.keys().map(String::as_str)))
                    };
                    let d = self.diag(
                        Some(n),
                        &ipath,
                        format!(
                            "image {} does not exist or cannot be read; the texture map is left out",
                            abbreviate(id)
                        ),
                    );
                    self.warn(d.with_help(help));
                    return Ok(None);
                };
                let interpolation = match word(self, "Interpolation")?.as_deref() {
                    None => Interpolation::Nearest,
                    Some(w) => match Interpolation::parse(w) {
                        Some(i) => i,
                        None => {
                            let d = self.diag(
                                node.get("Interpolation"),
                                &format!("{path}.Interpolation"),
                                format!("unknown interpolation \"{}\"; nearest is used", abbreviate(w)),
                            );
                            self.warn(d.with_help(format!("accepted: {}", Interpolation::NAMES)));
                            Interpolation::Nearest
                        }
                    },
                };
                (TextureSource::Image { path: file.clone(), interpolation }, 255.0)
            }
            "checkerboard" => {
                let c = Checkerboard {
                    scale: self.opt_f32(node, path, "Scale", 1.0)?,
                    offset: self.opt_f32(node, path, "Offset", 0.0)?,
                    black: self.opt_vec3(node, path, "BlackColor", Vec3::ZERO)?,
                    white: self.opt_vec3(node, path, "WhiteColor", Vec3::ONE)?,
                };
                (TextureSource::Checkerboard(c), 1.0)
            }
            "perlin" => {
                let conversion = match word(self, "NoiseConversion")?.as_deref() {
                    None | Some("linear") => NoiseConversion::Linear,
                    Some("absval") => NoiseConversion::Absval,
                    Some(other) => {
                        let d = self.diag(
                            node.get("NoiseConversion"),
                            &format!("{path}.NoiseConversion"),
                            format!("unknown noise conversion \"{}\"; linear is used", abbreviate(other)),
                        );
                        self.warn(d.with_help("accepted: linear, absval"));
                        NoiseConversion::Linear
                    }
                };
                let octaves = self.opt_int(node, path, "NumOctaves", 1, 16)?.unwrap_or(1) as u32;
                let p = Perlin { scale: self.opt_f32(node, path, "NoiseScale", 1.0)?, conversion, octaves };
                (TextureSource::Perlin(p), 1.0)
            }
            other => {
                let d = self
                    .diag(
                        node.get("_type"),
                        &format!("{path}._type"),
                        format!("unknown texture type \"{}\"; the texture map is left out", abbreviate(other)),
                    )
                    .with_help("texture types: image, perlin, checkerboard");
                self.warn(d);
                return Ok(None);
            }
        };
        let normalizer = self.opt_f32(node, path, "Normalizer", default_normalizer)?;
        if normalizer == 0.0 {
            return Err(self.diag(node.get("Normalizer"), &format!("{path}.Normalizer"), "Normalizer is zero"));
        }
        if decal.is_normal() && matches!(source, TextureSource::Checkerboard(_)) {
            let d = self.diag(
                node.get("DecalMode"),
                &format!("{path}.DecalMode"),
                "a checkerboard does not change normals; the texture map does nothing",
            );
            self.warn(d);
        }
        if decal == Decal::ReplaceNormal && matches!(source, TextureSource::Perlin(_)) {
            let d = self.diag(
                node.get("DecalMode"),
                &format!("{path}.DecalMode"),
                "replace_normal needs an image; the Perlin texture map does nothing",
            );
            self.warn(d.with_help("Perlin noise changes normals with bump_normal"));
        }
        Ok(Some(TextureDesc { source, decal, normalizer, bump_factor, origin: path.to_string() }))
    }

    /// The material of an object: `material`, or with the object's `Textures` a material of its
    /// own (numbered after the file's `base_count` materials).
    pub(super) fn textured_material(
        &mut self,
        node: &Node,
        path: &str,
        material: u32,
        base_count: u32,
        textures: &mut Textures,
    ) -> R<u32> {
        let Some(n) = node.get("Textures").filter(|n| n.value != Value::Null) else { return Ok(material) };
        let tpath = format!("{path}.Textures");
        let text = self.text(n, &tpath)?;
        let mut maps = Vec::new();
        for id in text.split_ascii_whitespace() {
            match textures.ids.get(id) {
                Some(&i) => {
                    let t = &textures.list[i as usize];
                    if t.decal == Decal::ReplaceBackground {
                        let d = self.diag(
                            Some(n),
                            &tpath,
                            format!(
                                "texture map {} replaces the background; on an object it does nothing",
                                abbreviate(id)
                            ),
                        );
                        self.warn(d);
                    } else if !maps.contains(&i) {
                        maps.push(i);
                    }
                }
                None if textures.dropped.iter().any(|d| d == id) => {}
                None => {
                    let help = if textures.ids.is_empty() {
                        "the scene defines no texture maps".to_string()
                    } else {
                        format!("defined texture map ids: {}", id_list(textures.ids.keys().map(String::as_str)))
                    };
                    return Err(self
                        .diag(Some(n), &tpath, format!("texture map {} does not exist", abbreviate(id)))
                        .with_help(help));
                }
            }
        }
        let normal_maps = maps.iter().filter(|&&i| textures.list[i as usize].decal.is_normal()).count();
        if normal_maps > 1 {
            let d = self.diag(Some(n), &tpath, "more than one map changes the normal; the last one is used");
            self.warn(d);
        }
        // An instance of a textured mesh with textures of its own replaces its base's.
        let raw =
            if material >= base_count { textures.materials[(material - base_count) as usize].0 } else { material };
        if maps.is_empty() {
            return Ok(raw);
        }
        let k = match textures.materials.iter().position(|(m, s)| *m == raw && *s == maps) {
            Some(k) => k,
            None => {
                textures.materials.push((raw, maps));
                textures.materials.len() - 1
            }
        };
        Ok(base_count + k as u32)
    }
}
