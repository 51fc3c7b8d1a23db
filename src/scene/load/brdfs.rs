//! `BRDFs`: the reflection models that materials name with `_BRDF` (HW6,
//! `../shared/FORMAT-HW4-6.md` 3.1).
//!
//! ```json
//! "BRDFs": {"OriginalPhong": {"_id": "1", "Exponent": "50"},
//!           "ModifiedPhong": [{"_id": "2", "_normalized": "true", "Exponent": "90"}],
//!           "OriginalBlinnPhong": {"_id": "3", "Exponent": "50"},
//!           "ModifiedBlinnPhong": {"_id": "4", "_normalized": "false", "Exponent": "50"},
//!           "TorranceSparrow": {"_id": "5", "_kdfresnel": "true", "Exponent": "50"}},
//! "Materials": {"Material": {"_id": "1", "_BRDF": "5", "RefractionIndex": "0.37", "AbsorptionIndex": "2.82", ...}}
//! ```
//! `BRDFs` sits in `Scene` (the course's files) or in `Materials` (read the same). `_normalized`
//! and `_kdfresnel` default to false. The model's `Exponent` is the material's specular exponent
//! (a `PhongExponent` beside it is not used, with a warning); without one, the material's
//! `PhongExponent` is. A material without `_BRDF` is shaded with `OriginalBlinnPhong`, the
//! HW1-HW3 model.
//!
//! Torrance-Sparrow's Fresnel term reads the material's `RefractionIndex` n and
//! `AbsorptionIndex` k (whatever its `_type`): the conductor formula with both, the dielectric one
//! with n alone (FORMAT-HW4-6 Q12: the course shows no such case), and F = 1 with a warning
//! without n.
//!
//! Located errors: a `_BRDF` naming no model. Warnings: an unknown model (materials naming it
//! are shaded with `OriginalBlinnPhong`), a repeated id (the first is used), `_normalized` or
//! `_kdfresnel` on a model they do not apply to.

use super::values::{abbreviate, elements, id_list};
use super::{Ctx, R};
use crate::material::{Brdf, Fresnel, Material};
use crate::scene::tree::{Node, Value};
use std::collections::HashMap;

/// The models of a `BRDFs` section.
const MODELS: [&str; 5] =
    ["OriginalPhong", "ModifiedPhong", "OriginalBlinnPhong", "ModifiedBlinnPhong", "TorranceSparrow"];

/// One entry of `BRDFs`, as a material takes it over.
#[derive(Debug, Clone, Copy)]
pub(super) struct BrdfDesc {
    /// `None` for an unknown model (warned about; its materials keep the default).
    model: Option<Model>,
    exponent: Option<f32>,
}

#[derive(Debug, Clone, Copy)]
enum Model {
    OriginalPhong,
    ModifiedPhong { normalized: bool },
    OriginalBlinnPhong,
    ModifiedBlinnPhong { normalized: bool },
    TorranceSparrow { kdfresnel: bool },
}

/// The scene's BRDFs by file id.
#[derive(Default)]
pub(super) struct Brdfs {
    ids: HashMap<String, BrdfDesc>,
}

impl Ctx {
    /// `Scene.BRDFs` and `Scene.Materials.BRDFs`.
    pub(super) fn brdfs(&mut self, scene: &Node, materials: Option<&Node>) -> Brdfs {
        let mut out = Brdfs::default();
        let sections = [(scene.get("BRDFs"), "BRDFs"), (materials.and_then(|m| m.get("BRDFs")), "Materials.BRDFs")];
        for (section, path) in sections {
            let Some(section) = section else { continue };
            let entries = match &section.value {
                Value::Map(entries) => entries,
                Value::Null => continue,
                _ => {
                    let d =
                        self.diag(Some(section), path, format!("expected an object, found {}", section.kind_name()));
                    self.errors.push(d.with_help(format!("BRDFs holds models by name: {}", MODELS.join(", "))));
                    continue;
                }
            };
            let mut seen = Vec::new();
            for (name, _) in entries {
                if seen.contains(name) {
                    continue; // check_keys below says which one is read
                }
                seen.push(name.clone());
                for (node, epath) in elements(section, path, name) {
                    let Some((id, desc)) = self.brdf(node, &epath, name) else { continue };
                    if out.ids.contains_key(&id) {
                        let d = self.diag(
                            node.get("_id"),
                            &format!("{epath}._id"),
                            format!("BRDF id {} is defined twice; the first one is used", abbreviate(&id)),
                        );
                        self.warn(d);
                        continue;
                    }
                    out.ids.insert(id, desc);
                }
            }
            // Only to warn about a model name given twice (the first is read).
            let names: Vec<&str> = seen.iter().map(String::as_str).collect();
            self.check_keys(section, path, &names);
        }
        out
    }

    /// One model: its id and what it says (errors are recorded, then `None`).
    fn brdf(&mut self, node: &Node, path: &str, name: &str) -> Option<(String, BrdfDesc)> {
        let id = self.keep(self.id_of(node, path))?;
        if !MODELS.contains(&name) {
            let d = self.diag(
                Some(node),
                path,
                format!(
                    "unknown BRDF model \"{}\"; materials that name it are shaded with OriginalBlinnPhong",
                    abbreviate(name)
                ),
            );
            self.warn(d.with_help(format!("known models: {}", MODELS.join(", "))));
            return Some((id, BrdfDesc { model: None, exponent: None }));
        }
        self.check_keys(node, path, &["_id", "Exponent", "_normalized", "_kdfresnel"]);
        let r: R<BrdfDesc> = (|| {
            let exponent = match node.get("Exponent") {
                Some(e) => Some(self.f64_of(e, &format!("{path}.Exponent"))? as f32),
                None => None,
            };
            if let Some(p) = exponent.filter(|p| *p < 0.0) {
                return Err(self.diag(
                    node.get("Exponent"),
                    &format!("{path}.Exponent"),
                    format!("Exponent must be 0 or more, found {p}"),
                ));
            }
            let normalized = self.flag(node, path, "_normalized")?;
            let kdfresnel = self.flag(node, path, "_kdfresnel")?;
            let model = match name {
                "OriginalPhong" => Model::OriginalPhong,
                "ModifiedPhong" => Model::ModifiedPhong { normalized },
                "OriginalBlinnPhong" => Model::OriginalBlinnPhong,
                "ModifiedBlinnPhong" => Model::ModifiedBlinnPhong { normalized },
                _ => Model::TorranceSparrow { kdfresnel },
            };
            Ok(BrdfDesc { model: Some(model), exponent })
        })();
        let desc = self.keep(r)?;
        let applies = [
            (
                "_normalized",
                matches!(desc.model, Some(Model::ModifiedPhong { .. } | Model::ModifiedBlinnPhong { .. })),
                "ModifiedPhong and ModifiedBlinnPhong",
            ),
            ("_kdfresnel", matches!(desc.model, Some(Model::TorranceSparrow { .. })), "TorranceSparrow"),
        ];
        for (key, applies, to) in applies {
            if let Some(n) = node.get(key).filter(|_| !applies) {
                let d = self.diag(
                    Some(n),
                    &format!("{path}.{key}"),
                    format!("{name} has no {} variant; ignored", &key[1..]),
                );
                self.warn(d.with_help(format!("{} applies to {to}", &key[1..])));
            }
        }
        Some((id, desc))
    }

    /// Gives material `m` the BRDF its `_BRDF` names (see the module doc).
    pub(super) fn material_brdf(&mut self, node: &Node, path: &str, brdfs: &Brdfs, m: &mut Material) -> R<()> {
        let Some(b) = node.get("_BRDF") else { return Ok(()) };
        let bpath = format!("{path}._BRDF");
        let id = self.text(b, &bpath)?.trim();
        let Some(desc) = brdfs.ids.get(id).copied() else {
            let help = if brdfs.ids.is_empty() {
                "the scene defines no BRDFs".to_string()
            } else {
                format!("defined BRDF ids: {}", id_list(brdfs.ids.keys().map(String::as_str)))
            };
            return Err(self.diag(Some(b), &bpath, format!("unknown BRDF id \"{}\"", abbreviate(id))).with_help(help));
        };
        let Some(model) = desc.model else { return Ok(()) };
        if let Some(p) = desc.exponent {
            if let Some(e) = node.get("PhongExponent") {
                let d = self.diag(
                    Some(e),
                    &format!("{path}.PhongExponent"),
                    "PhongExponent is not used; the BRDF's Exponent is",
                );
                self.warn(d);
            }
            m.phong_exponent = p;
        }
        m.brdf = match model {
            Model::OriginalPhong => Brdf::OriginalPhong,
            Model::ModifiedPhong { normalized } => Brdf::ModifiedPhong { normalized },
            Model::OriginalBlinnPhong => Brdf::OriginalBlinnPhong,
            Model::ModifiedBlinnPhong { normalized } => Brdf::ModifiedBlinnPhong { normalized },
            Model::TorranceSparrow { kdfresnel } => {
                let fresnel = match (node.get("RefractionIndex"), node.get("AbsorptionIndex")) {
                    (Some(_), Some(_)) => Fresnel::Conductor {
                        n: self.opt_f32(node, path, "RefractionIndex", 1.0)?,
                        k: self.opt_f32(node, path, "AbsorptionIndex", 0.0)?,
                    },
                    (Some(_), None) => Fresnel::Dielectric { n: self.positive_index(node, path)? },
                    (None, _) => {
                        let d = self.diag(
                            Some(b),
                            &bpath,
                            "a TorranceSparrow material without RefractionIndex: its Fresnel term is taken as 1",
                        );
                        self.warn(d.with_help("the course's Torrance-Sparrow uses the conductor Fresnel with RefractionIndex and AbsorptionIndex"));
                        Fresnel::One
                    }
                };
                Brdf::TorranceSparrow { kdfresnel, fresnel }
            }
        };
        Ok(())
    }

    /// `RefractionIndex`, which must be positive.
    fn positive_index(&self, node: &Node, path: &str) -> R<f32> {
        let n = self.opt_f32(node, path, "RefractionIndex", 1.0)?;
        if n <= 0.0 {
            return Err(self.diag(
                node.get("RefractionIndex"),
                &format!("{path}.RefractionIndex"),
                format!("refraction index must be positive, found {n}"),
            ));
        }
        Ok(n)
    }
}

#[cfg(test)]
mod tests {
    use super::super::load_tree;
    use crate::error::Error;
    use crate::material::{Brdf, Fresnel};
    use crate::scene::desc::SceneDesc;
    use crate::scene::json;
    use std::path::Path;

    const CAMERA: &str = r#""Cameras": {"Camera": {"_id": "1", "Position": "0 0 0", "Gaze": "0 0 -1", "Up": "0 1 0",
        "NearPlane": "-1 1 -1 1", "NearDistance": "1", "ImageResolution": "4 4", "ImageName": "a.png"}}"#;

    fn load(body: &str) -> crate::error::Result<SceneDesc> {
        let sphere = r#""VertexData": {"_data": "0 0 0"},
            "Objects": {"Sphere": {"_id": "1", "Material": "1", "Center": "1", "Radius": "1"}}"#;
        let text = format!(r#"{{"Scene": {{ {CAMERA}, {sphere}, {body} }}}}"#);
        load_tree(&json::parse(&text).expect("test JSON"), Path::new("t.json"))
    }

    fn warnings(d: &SceneDesc) -> String {
        d.warnings.iter().map(|w| w.to_string()).collect::<Vec<_>>().join("\n")
    }

    const BRDFS: &str = r#""BRDFs": {
        "OriginalPhong": {"_id": "1", "Exponent": "50"},
        "ModifiedPhong": [{"_id": "2", "_normalized": "true", "Exponent": "90"}, {"_id": "3"}],
        "OriginalBlinnPhong": {"_id": "4", "Exponent": "7"},
        "ModifiedBlinnPhong": {"_id": "5", "_normalized": "false", "Exponent": "50"},
        "TorranceSparrow": [{"_id": "6", "_kdfresnel": "true", "Exponent": "50"}, {"_id": "7"}, {"_id": "8"}]}"#;

    #[test]
    fn materials_take_their_models_and_exponents() {
        let d = load(&format!(
            r#"{BRDFS}, "Materials": {{"Material": [
            {{"_id": "1", "_BRDF": "1"}}, {{"_id": "2", "_BRDF": "2"}}, {{"_id": "3", "_BRDF": "3", "PhongExponent": "12"}},
            {{"_id": "4", "_BRDF": "4"}}, {{"_id": "5", "_BRDF": "5"}},
            {{"_id": "6", "_BRDF": "6", "RefractionIndex": "0.37", "AbsorptionIndex": "2.82"}},
            {{"_id": "7", "_BRDF": "7", "RefractionIndex": "1.5"}}, {{"_id": "8", "_BRDF": "8"}},
            {{"_id": "9", "PhongExponent": "3"}}]}}"#
        ))
        .unwrap();
        let m: Vec<(Brdf, f32)> = d.materials.iter().map(|m| (m.brdf, m.phong_exponent)).collect();
        assert_eq!(m[0], (Brdf::OriginalPhong, 50.0));
        assert_eq!(m[1], (Brdf::ModifiedPhong { normalized: true }, 90.0));
        // No Exponent: the material's PhongExponent.
        assert_eq!(m[2], (Brdf::ModifiedPhong { normalized: false }, 12.0));
        assert_eq!(m[3], (Brdf::OriginalBlinnPhong, 7.0));
        assert_eq!(m[4], (Brdf::ModifiedBlinnPhong { normalized: false }, 50.0));
        let conductor = Fresnel::Conductor { n: 0.37, k: 2.82 };
        assert_eq!(m[5], (Brdf::TorranceSparrow { kdfresnel: true, fresnel: conductor }, 50.0));
        let dielectric = Fresnel::Dielectric { n: 1.5 };
        assert_eq!(m[6], (Brdf::TorranceSparrow { kdfresnel: false, fresnel: dielectric }, 1.0));
        assert_eq!(m[7], (Brdf::TorranceSparrow { kdfresnel: false, fresnel: Fresnel::One }, 1.0));
        // No BRDF: the HW1-HW3 model.
        assert_eq!(m[8], (Brdf::OriginalBlinnPhong, 3.0));
        let w = warnings(&d);
        assert!(w.contains("Materials.Material[8]._BRDF") && w.contains("Fresnel term is taken as 1"), "{w}");
        assert_eq!(d.warnings.len(), 1, "{w}");
    }

    #[test]
    fn an_unknown_brdf_id_is_a_located_error() {
        let Err(Error::Scene(e)) =
            load(&format!(r#"{BRDFS}, "Materials": {{"Material": {{"_id": "1", "_BRDF": "99"}}}}"#))
        else {
            panic!("loaded a material naming no BRDF")
        };
        let e = e.iter().map(|d| d.to_string()).collect::<Vec<_>>().join("\n");
        assert!(e.contains("Materials.Material._BRDF") && e.contains("unknown BRDF id \"99\""), "{e}");
        assert!(e.contains("defined BRDF ids: 1, 2, 3"), "{e}");
    }

    #[test]
    fn what_is_ignored_is_named() {
        let d = load(
            r#""BRDFs": {"OriginalPhong": {"_id": "1", "_normalized": "true", "_kdfresnel": "true", "Shininess": "2"},
                         "Ward": {"_id": "2", "Alpha": "0.1"},
                         "OriginalBlinnPhong": {"_id": "1"}},
               "Materials": {"Material": [{"_id": "1", "_BRDF": "2", "PhongExponent": "5"},
                                          {"_id": "2", "_BRDF": "1", "PhongExponent": "5"}]}"#,
        )
        .unwrap();
        let w = warnings(&d);
        for expected in [
            "BRDFs.OriginalPhong._normalized: OriginalPhong has no normalized variant",
            "BRDFs.OriginalPhong._kdfresnel: OriginalPhong has no kdfresnel variant",
            "BRDFs.OriginalPhong.Shininess: unknown key",
            "BRDFs.Ward: unknown BRDF model \"Ward\"",
            "BRDFs.OriginalBlinnPhong._id: BRDF id 1 is defined twice",
        ] {
            assert!(w.contains(expected), "missing {expected:?} in\n{w}");
        }
        // The unknown model's material keeps the default; OriginalPhong without Exponent keeps 5.
        assert_eq!((d.materials[0].brdf, d.materials[0].phong_exponent), (Brdf::OriginalBlinnPhong, 5.0));
        assert_eq!((d.materials[1].brdf, d.materials[1].phong_exponent), (Brdf::OriginalPhong, 5.0));
    }

    #[test]
    fn a_phong_exponent_beside_the_brdf_exponent_is_named() {
        let d = load(&format!(
            r#"{BRDFS}, "Materials": {{"Material": {{"_id": "1", "_BRDF": "1", "PhongExponent": "3"}}}}"#
        ))
        .unwrap();
        assert_eq!(d.materials[0].phong_exponent, 50.0);
        let w = warnings(&d);
        assert!(w.contains("Materials.Material.PhongExponent: PhongExponent is not used"), "{w}");
    }

    #[test]
    fn brdfs_inside_materials_are_read_too() {
        let d = load(
            r#""Materials": {"BRDFs": {"ModifiedPhong": {"_id": "1", "_normalized": "1", "Exponent": "9"}},
                             "Material": {"_id": "1", "_BRDF": "1"}}"#,
        )
        .unwrap();
        assert_eq!(d.materials[0].brdf, Brdf::ModifiedPhong { normalized: true });
        assert!(d.warnings.is_empty(), "{}", warnings(&d));
    }
}
