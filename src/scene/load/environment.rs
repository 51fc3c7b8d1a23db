//! `Lights.SphericalDirectionalLight`: environment lights, read into
//! [`EnvironmentDesc`]s (their images are decoded by `build`).
//!
//! ```json
//! "Lights": {"SphericalDirectionalLight": {"_id": "1", "_type": "latlong", "ImageId": "1", "Sampler": "cosine"}}
//! ```
//! `ImageId` names a `Textures.Images.Image` (required); `_type` is `latlong` (default) or
//! `probe`; `Sampler` is `uniform`, `cosine` or `importance` (default `importance`, see
//! [`crate::light::EnvSampling`]). An unknown `_type` or `Sampler` is warned and the default
//! used. A light whose image file is missing is left out with a warning (the scene renders
//! without it); one naming an image id that is not defined is an error.

use super::Ctx;
use super::values::{abbreviate, elements, id_list};
use crate::light::{EnvMapping, EnvSampling};
use crate::scene::desc::EnvironmentDesc;
use crate::scene::tree::{Node, Value};

impl Ctx {
    /// The environment lights of the scene's `Lights` (after `textures`, whose images they name).
    pub(super) fn environment_lights(&mut self, scene: &Node) -> Vec<EnvironmentDesc> {
        let mut out = Vec::new();
        let Some(ls) = scene.get("Lights").filter(|n| matches!(n.value, Value::Map(_))) else { return out };
        for (node, path) in elements(ls, "Lights", "SphericalDirectionalLight") {
            self.check_keys(node, &path, &["_id", "_type", "ImageId", "Sampler"]);
            let word = |cx: &Self, key: &str| match node.get(key) {
                None => Ok(None),
                Some(n) => cx.text(n, &format!("{path}.{key}")).map(|s| Some(s.trim().to_string())),
            };
            let r = (|| {
                let mapping = match word(self, "_type")? {
                    None => EnvMapping::LatLong,
                    Some(w) => EnvMapping::parse(&w).unwrap_or_else(|| {
                        let d = self.diag(
                            node.get("_type"),
                            &format!("{path}._type"),
                            format!("unknown environment mapping \"{}\"; latlong is used", abbreviate(&w)),
                        );
                        self.warn(d.with_help(format!("accepted: {}", EnvMapping::NAMES)));
                        EnvMapping::LatLong
                    }),
                };
                let sampling = match word(self, "Sampler")? {
                    None => EnvSampling::default(),
                    Some(w) => EnvSampling::parse(&w).unwrap_or_else(|| {
                        let d = self.diag(
                            node.get("Sampler"),
                            &format!("{path}.Sampler"),
                            format!("unknown environment sampler \"{}\"; importance sampling is used", abbreviate(&w)),
                        );
                        self.warn(d.with_help(format!("accepted: {}", EnvSampling::NAMES)));
                        EnvSampling::default()
                    }),
                };
                let n = self.require(node, &path, "ImageId")?;
                let ipath = format!("{path}.ImageId");
                let id = self.text(n, &ipath)?.trim().to_string();
                Ok((mapping, sampling, id, n, ipath))
            })();
            let Some((mapping, sampling, id, n, ipath)) = self.keep(r) else { continue };
            match self.tex.images.get(&id) {
                Some(file) => out.push(EnvironmentDesc { path: file.clone(), mapping, sampling, origin: path }),
                None if self.tex.missing_images.contains(&id) => {
                    let d = self.diag(
                        Some(n),
                        &ipath,
                        format!(
                            "the image file of image {} is missing; the environment light is left out",
                            abbreviate(&id)
                        ),
                    );
                    self.warn(d);
                }
                None => {
                    let help = if self.tex.images.is_empty() {
                        "the scene defines no images (Textures.Images)".to_string()
                    } else {
                        format!("defined image ids: {}", id_list(self.tex.images.keys().map(String::as_str)))
                    };
                    let d = self.diag(Some(n), &ipath, format!("image {} does not exist", abbreviate(&id)));
                    self.errors.push(d.with_help(help));
                }
            }
        }
        out
    }
}
