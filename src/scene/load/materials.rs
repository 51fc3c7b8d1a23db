//! `Materials` and the references to them (`"Material": "3"`).
//!
//! ```json
//! "Materials": {"Material": [{"_id": "1", "AmbientReflectance": "r g b", "DiffuseReflectance": "r g b",
//!   "SpecularReflectance": "r g b", "PhongExponent": "1",            // all optional, default 0 (exponent 1)
//!   "_type": "mirror | conductor | dielectric",                       // absent: plain Blinn-Phong
//!   "MirrorReflectance": "r g b", "RefractionIndex": "1.5", "AbsorptionIndex": "0",
//!   "AbsorptionCoefficient": "r g b", "Roughness": "0"}]}
//! ```
//! An unknown `_type` is rendered as a plain material, with a warning; a repeated id keeps the
//! first definition, with a warning. `Transparency` (older XML scenes: `dialect` makes such
//! materials dielectrics) is used only as that mark. `_BRDF` names the material's reflection model
//! (see `brdfs`; absent: the HW1-HW3 Blinn-Phong).
//! `_degamma: "true"` (HW5, `../shared/FORMAT-HW4-6.md` section 2.3) linearizes the ambient,
//! diffuse and specular reflectances as read: each channel `c` becomes `c^2.2` (the exponent is
//! not stated anywhere; 2.2 is what every student version uses and every scene's `Gamma`).

use super::brdfs::Brdfs;
use super::values::{abbreviate, elements, id_list};
use super::{Ctx, Materials, R};
use crate::material::{Brdf, Material, MaterialKind};
use crate::scene::tree::Node;
use glam::Vec3;
use std::collections::HashMap;

/// The exponent `_degamma` raises reflectances to.
const DEGAMMA: f32 = 2.2;

impl Ctx {
    pub(super) fn materials(&mut self, scene: &Node) -> Materials {
        let mut out = Materials { list: Vec::new(), ids: HashMap::new() };
        let ms = self.section(scene, "Materials", "\"Material\": {...} or a list of them");
        let brdfs = self.brdfs(scene, ms);
        let Some(ms) = ms else { return out };
        self.check_keys(ms, "Materials", &["Material", "BRDFs"]);
        for (node, path) in elements(ms, "Materials", "Material") {
            let m = self.material(node, &path, &brdfs);
            let Some((id, m)) = self.keep(m) else { continue };
            if out.ids.contains_key(&id) {
                let d = self.diag(
                    node.get("_id"),
                    &format!("{path}._id"),
                    format!("material id {} is defined twice; the first one is used", abbreviate(&id)),
                );
                self.warn(d);
                continue;
            }
            out.ids.insert(id, out.list.len() as u32);
            out.list.push(m);
        }
        out
    }

    fn material(&mut self, node: &Node, path: &str, brdfs: &Brdfs) -> R<(String, Material)> {
        let id = self.id_of(node, path)?;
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
                "Transparency",
                "_BRDF",
                "_degamma",
            ],
        );
        let degamma = match node.get("_degamma") {
            None => false,
            Some(n) => {
                let dpath = format!("{path}._degamma");
                let v = self.text(n, &dpath)?.trim().to_ascii_lowercase();
                match v.as_str() {
                    "true" | "1" => true,
                    "false" | "0" | "" => false,
                    _ => {
                        let d = self.diag(
                            Some(n),
                            &dpath,
                            format!("\"{}\" is not true or false; the colours are used as written", abbreviate(&v)),
                        );
                        self.warn(d);
                        false
                    }
                }
            }
        };
        let mut m = Material {
            ambient: self.opt_vec3(node, path, "AmbientReflectance", Vec3::ZERO)?,
            diffuse: self.opt_vec3(node, path, "DiffuseReflectance", Vec3::ZERO)?,
            specular: self.opt_vec3(node, path, "SpecularReflectance", Vec3::ZERO)?,
            phong_exponent: self.opt_f32(node, path, "PhongExponent", 1.0)?,
            mirror: self.opt_vec3(node, path, "MirrorReflectance", Vec3::ZERO)?,
            roughness: self.opt_f32(node, path, "Roughness", 0.0)?,
            kind: MaterialKind::Plain,
            brdf: Brdf::OriginalBlinnPhong,
            textures: None,
            emitter: None,
        };
        self.material_brdf(node, path, brdfs, &mut m)?;
        if degamma {
            let linear = |c: Vec3| c.abs().powf(DEGAMMA) * c.signum();
            (m.ambient, m.diffuse, m.specular) = (linear(m.ambient), linear(m.diffuse), linear(m.specular));
        }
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
                        format!(
                            "unknown material type \"{}\"; rendered as a plain Blinn-Phong material",
                            abbreviate(other)
                        ),
                    )
                    .with_help("known types: mirror, conductor, dielectric (absent = plain)");
                self.warn(d);
                MaterialKind::Plain
            }
        };
        if let Some(t) = node.get("Transparency") {
            let tpath = format!("{path}.Transparency");
            let v = self.vec3_of(t, &tpath)?;
            let dielectric = matches!(m.kind, MaterialKind::Dielectric { .. });
            if !dielectric || v != Vec3::ONE {
                let what = if dielectric {
                    "a dielectric transmits what the Fresnel equations leave, whatever its Transparency"
                } else {
                    "only dielectrics let light through"
                };
                let d = self.diag(Some(t), &tpath, format!("Transparency is not used; {what}"));
                self.warn(d.with_help("XML scenes of the years before types marked a dielectric by a Transparency"));
            }
        }
        Ok((id, m))
    }

    pub(super) fn material_ref(&self, node: &Node, path: &str, materials: &Materials) -> R<u32> {
        let n = self.require(node, path, "Material")?;
        let p = format!("{path}.Material");
        let id = self.text(n, &p)?.trim();
        materials.ids.get(id).copied().ok_or_else(|| {
            let help = if materials.ids.is_empty() {
                "the scene defines no materials".to_string()
            } else {
                format!("defined material ids: {}", id_list(materials.ids.keys().map(String::as_str)))
            };
            self.diag(Some(n), &p, format!("unknown material id \"{}\"", abbreviate(id))).with_help(help)
        })
    }
}
