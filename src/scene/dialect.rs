//! `dialect`: what the XML scenes of the years before 2025 say differently, rewritten in the
//! tree into the spelling of the JSON format, so that one loader reads both and `glint convert`
//! writes JSON that renders the same.
//!
//! Before materials had a `type` attribute, a material's kind followed from its values: a
//! `Transparency` and a `RefractionIndex` made it a dielectric, a non-zero `MirrorReflectance` a
//! mirror. So, in an XML scene:
//! * a material without a type that has a non-zero `Transparency` and a `RefractionIndex` is a
//!   dielectric (in any file);
//! * a material without a type that has a non-zero `MirrorReflectance` is a mirror, in files
//!   of the untyped years only: files where no material has a type and that do not use the
//!   texture syntax of the typed years (`Textures` with `Images` or `TextureMap`, 2020 on). The
//!   files of the typed years mean "plain" by no type, as the JSON format does; there such a
//!   material is plain, with a warning. The texture syntax is the mark because it is measured:
//!   hw4 galactica (2022) has one untyped material with `MirrorReflectance 1 1 1` and no types,
//!   and its references show that ship plain (47.5 dB as plain, 24.7 dB as a mirror).
//!
//! * Mesh and MeshInstance ids were numbered apart (hw4 veach_ajar has Mesh 1 and MeshInstance 1,
//!   whose `baseMeshId` names meshes); JSON gives them one id space. A MeshInstance whose id is
//!   also a Mesh's gets a fresh number, so `baseMeshId` goes on meaning the mesh.
//!
//! Each rewrite is a warning saying what was done. [`mark_plain_for_xml`] is the other direction,
//! for writing XML from JSON: it gives such materials `type="plain"`, so that reading the XML
//! back does not make mirrors of them.

use super::tree::{Node, Value};
use crate::error::Diagnostic;
use std::path::Path;

/// What an untyped material would be read as in XML, if not plain.
fn inferred(m: &Node, file_has_types: bool) -> Option<&'static str> {
    if m.get("_type").is_some() {
        return None;
    }
    if nonzero(m.get("Transparency")) && m.get("RefractionIndex").is_some() {
        Some("dielectric")
    } else if nonzero(m.get("MirrorReflectance")) && !file_has_types {
        Some("mirror")
    } else {
        None
    }
}

/// Whether a value is numbers of which one is not zero (text that is not numbers is not).
fn nonzero(n: Option<&Node>) -> bool {
    let Some(n) = n else { return false };
    let text = n.text().or_else(|| n.get("_data").and_then(Node::text)).unwrap_or("");
    let nums: Option<Vec<f64>> = text.split_ascii_whitespace().map(|t| t.parse().ok()).collect();
    nums.is_some_and(|v| v.iter().any(|&x| x != 0.0))
}

/// The `Material` elements of a tree, with their scene paths.
fn materials_mut(root: &mut Node) -> Vec<(&mut Node, String)> {
    let Some(list) = root.get_mut("Scene").and_then(|s| s.get_mut("Materials")).and_then(|m| m.get_mut("Material"))
    else {
        return Vec::new();
    };
    let single = !matches!(list.value, Value::List(_));
    list.items_mut()
        .into_iter()
        .enumerate()
        .map(|(i, m)| {
            let path = if single { "Materials.Material".to_string() } else { format!("Materials.Material[{}]", i + 1) };
            (m, path)
        })
        .filter(|(m, _)| matches!(m.value, Value::Map(_)))
        .collect()
}

/// Whether the tree is in the spelling of the typed years: some material has a `_type`, or the
/// file uses their texture syntax (`Textures.Images`, `Textures.TextureMap`).
fn file_has_types(root: &mut Node) -> bool {
    let textures = root.get("Scene").and_then(|s| s.get("Textures"));
    let typed_textures = textures.is_some_and(|t| t.get("Images").is_some() || t.get("TextureMap").is_some());
    typed_textures || materials_mut(root).iter().any(|(m, _)| m.get("_type").is_some())
}

/// Gives a material the key `_type` (after its `_id`), at the material's place in the file.
fn set_type(m: &mut Node, ty: &str) {
    let loc = m.loc;
    if let Value::Map(entries) = &mut m.value {
        let at = entries.iter().position(|(k, _)| k == "_id").map_or(0, |i| i + 1);
        entries.insert(at, ("_type".to_string(), Node::new(Value::Text(ty.to_string()), loc)));
    }
}

/// Rewrites an XML scene's tree into the JSON spelling (see the module doc); the warnings say what
/// was done, naming `file`.
pub fn normalize_xml(root: &mut Node, file: &Path) -> Vec<Diagnostic> {
    let typed = file_has_types(root);
    let mut notes = Vec::new();
    for (m, path) in materials_mut(root) {
        match inferred(m, typed) {
            Some(ty) => {
                let why = if ty == "dielectric" {
                    "it has a Transparency and a RefractionIndex"
                } else {
                    "it has a MirrorReflectance and nothing in this file is in the typed years' spelling"
                };
                let d = Diagnostic::new(
                    file,
                    Some(m.loc),
                    &path,
                    format!("material without a type read as a {ty}: {why} (the rule of the XML scenes before types)"),
                )
                .with_help(format!("write type=\"{ty}\" (or type=\"plain\") to say which is meant"));
                notes.push(d);
                set_type(m, ty);
            }
            None if m.get("_type").is_none() && nonzero(m.get("MirrorReflectance")) => {
                let d = Diagnostic::new(
                    file,
                    m.get("MirrorReflectance").map(|n| n.loc),
                    &format!("{path}.MirrorReflectance"),
                    "a material without a type is plain, so its MirrorReflectance is not used (this \
                     file is in the typed years' spelling: material types or Textures with Images or \
                     TextureMap)",
                )
                .with_help("write type=\"mirror\" to make it a mirror");
                notes.push(d);
            }
            None => {}
        }
    }
    renumber_instances(root, file, &mut notes);
    notes
}

/// The elements `key` of `Scene.Objects`.
fn objects_mut<'n>(root: &'n mut Node, key: &str) -> Vec<&'n mut Node> {
    match root.get_mut("Scene").and_then(|s| s.get_mut("Objects")).and_then(|o| o.get_mut(key)) {
        Some(list) => list.items_mut(),
        None => Vec::new(),
    }
}

/// Gives MeshInstances whose ids are also Mesh ids fresh numbers (see the module doc).
fn renumber_instances(root: &mut Node, file: &Path, notes: &mut Vec<Diagnostic>) {
    let id = |n: &Node| n.get("_id").and_then(Node::text).map(|s| s.trim().to_string());
    let meshes: std::collections::HashSet<String> = objects_mut(root, "Mesh").iter().filter_map(|m| id(m)).collect();
    let mut instances = objects_mut(root, "MeshInstance");
    let single = instances.len() == 1;
    let taken: Vec<u64> = meshes
        .iter()
        .chain(instances.iter().filter_map(|m| id(m)).collect::<Vec<_>>().iter())
        .filter_map(|s| s.parse().ok())
        .collect();
    let mut next = taken.iter().max().map_or(1, |m| m.saturating_add(1));
    for (i, inst) in instances.iter_mut().enumerate() {
        let Some(old) = id(inst) else { continue };
        if !meshes.contains(&old) {
            continue;
        }
        let fresh = next.to_string();
        next = next.saturating_add(1);
        let path = if single {
            "Objects.MeshInstance._id".to_string()
        } else {
            format!("Objects.MeshInstance[{}]._id", i + 1)
        };
        if let Some(n) = inst.get_mut("_id") {
            notes.push(Diagnostic::new(
                file,
                Some(n.loc),
                &path,
                format!(
                    "MeshInstance id {old} is also a Mesh id (the XML scenes numbered them apart); it is read as \
                     id {fresh}, so that baseMeshId=\"{old}\" names the Mesh"
                ),
            ));
            n.value = Value::Text(fresh);
        }
    }
}

/// For writing a JSON scene as XML: gives `_type: plain` to each untyped material that XML
/// reading would otherwise make a mirror or a dielectric; returns the paths of those changed.
pub fn mark_plain_for_xml(root: &mut Node) -> Vec<String> {
    let typed = file_has_types(root);
    let mut changed = Vec::new();
    for (m, path) in materials_mut(root) {
        if inferred(m, typed).is_some() {
            set_type(m, "plain");
            changed.push(path);
        }
    }
    changed
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::xml;

    fn types(root: &Node) -> Vec<Option<String>> {
        let ms = root.at_path("Scene.Materials.Material").unwrap();
        ms.items().iter().map(|m| m.get("_type").and_then(Node::text).map(str::to_string)).collect()
    }

    const UNTYPED: &str = r#"<Scene><Materials>
        <Material id="1"><MirrorReflectance>0.5 0.5 0.5</MirrorReflectance></Material>
        <Material id="2"><MirrorReflectance>0 0 0</MirrorReflectance></Material>
        <Material id="3"><Transparency>1 1 1</Transparency><RefractionIndex>1.5</RefractionIndex></Material>
        <Material id="4"><Transparency>0 0 0</Transparency><RefractionIndex>1.5</RefractionIndex></Material>
    </Materials></Scene>"#;

    #[test]
    fn untyped_years_infer_mirrors_and_dielectrics() {
        let mut root = xml::parse(UNTYPED).unwrap();
        let notes = normalize_xml(&mut root, Path::new("s.xml"));
        assert_eq!(types(&root), [Some("mirror".into()), None, Some("dielectric".into()), None]);
        assert_eq!(notes.len(), 2);
        assert!(
            notes[0].to_string().contains("s.xml:2:9: Materials.Material[1]: material without a type read as a mirror")
        );
        // The type goes right after the id, as a course file would write it.
        let m = root.at_path("Scene.Materials.Material[1]").unwrap();
        assert!(matches!(&m.value, Value::Map(e) if e[1].0 == "_type"));
    }

    #[test]
    fn typed_years_keep_untyped_materials_plain_with_a_warning() {
        let doc = UNTYPED.replace("<Material id=\"2\">", "<Material id=\"2\" type=\"mirror\">");
        let mut root = xml::parse(&doc).unwrap();
        let notes = normalize_xml(&mut root, Path::new("s.xml"));
        assert_eq!(types(&root), [None, Some("mirror".into()), Some("dielectric".into()), None]);
        assert!(
            notes[0]
                .to_string()
                .contains("Materials.Material[1].MirrorReflectance: a material without a type is plain")
        );
    }

    #[test]
    fn the_typed_years_texture_syntax_keeps_untyped_materials_plain() {
        // As hw4 galactica (2022): no material types, but Textures.Images and TextureMap.
        for textures in ["<Images><Image id=\"1\">a.jpg</Image></Images>", "<TextureMap id=\"1\"/>"] {
            let doc = UNTYPED.replace("<Materials>", &format!("<Textures>{textures}</Textures><Materials>"));
            let mut root = xml::parse(&doc).unwrap();
            let notes = normalize_xml(&mut root, Path::new("s.xml"));
            assert_eq!(types(&root), [None, None, Some("dielectric".into()), None]);
            assert!(notes[0].to_string().contains("a material without a type is plain"), "{}", notes[0]);
        }
    }

    #[test]
    fn instances_numbered_apart_from_meshes_get_fresh_ids() {
        let doc = r#"<Scene><Objects><Mesh id="1"/><Mesh id="2"/>
            <MeshInstance id="1" baseMeshId="2"/><MeshInstance id="3" baseMeshId="1"/><MeshInstance id="2" baseMeshId="1"/>
            </Objects></Scene>"#;
        let mut root = xml::parse(doc).unwrap();
        let notes = normalize_xml(&mut root, Path::new("s.xml"));
        let ids: Vec<&str> = (1..=3)
            .map(|i| root.at_path(&format!("Scene.Objects.MeshInstance[{i}]._id")).and_then(Node::text).unwrap())
            .collect();
        assert_eq!(ids, ["4", "3", "5"]);
        assert_eq!(notes.len(), 2);
        assert!(notes[0].to_string().contains("Objects.MeshInstance[1]._id: MeshInstance id 1 is also a Mesh id"));
    }

    #[test]
    fn writing_xml_marks_what_xml_would_read_otherwise() {
        let mut root = xml::parse(UNTYPED).unwrap();
        assert_eq!(mark_plain_for_xml(&mut root), ["Materials.Material[1]", "Materials.Material[3]"]);
        assert_eq!(types(&root), [Some("plain".into()), None, Some("plain".into()), None]);
        assert!(normalize_xml(&mut root, Path::new("s.xml")).iter().all(|d| !d.message.contains("read as")));
    }
}
