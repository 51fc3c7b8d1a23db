//! `glint convert` between JSON and XML: over the whole JSON corpus (`../shared/scenes/hw1..hw3`),
//! a scene written as XML and read back loads into the same `SceneDesc` as the JSON (locations and
//! the scene paths kept for messages aside), and so does that XML written as JSON again; a few
//! small scenes render byte-identical images from either file, and so does a course XML scene and
//! its JSON conversion. Through the binary: `glint convert` writes both directions by extension.
//!
//! Skips (saying so) when the corpus is absent. `GLINT_SCENES` points at another copy.

mod common;
use common::corpus_root;
use glint::image::RgbImage;
use glint::render::{Quantize, render_with};
use glint::scene::desc::{GeometryDesc, SceneDesc};
use glint::scene::{GeometryCache, build, convert, dialect, load, source};
use std::path::{Path, PathBuf};
use std::process::Command;

fn files(dir: &Path, ext: &str, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            files(&p, ext, out);
        } else if p.extension().is_some_and(|x| x.eq_ignore_ascii_case(ext)) {
            out.push(p);
        }
    }
    out.sort();
}

/// What the loader made of a scene, without what only messages use (file, origins, warnings).
fn meaning(d: &SceneDesc) -> String {
    let geometries: Vec<_> = d.geometries.iter().map(|g| GeometryDesc { origin: String::new(), ..g.clone() }).collect();
    format!(
        "{:?}\n{:?}\n{:?}\n{:?}\n{:?}\n{:?}\n{:?}\n{:?}\n{:?}",
        d.settings, d.cameras, d.ambient, d.lights, d.materials, geometries, d.meshes, d.spheres, d.planes
    )
}

/// The scene paths and messages of a load's errors.
fn problems(e: &glint::Error) -> Vec<(String, String)> {
    match e {
        glint::Error::Scene(ds) => ds.iter().map(|d| (d.path.clone(), d.message.clone())).collect(),
        other => vec![(String::new(), other.to_string())],
    }
}

/// The JSON scene at `file` written as XML (as `glint convert` does), and that XML written as JSON.
fn round_trip(file: &Path) -> (Vec<u8>, Vec<u8>) {
    let bytes = std::fs::read(file).unwrap();
    let (mut tree, _) = source::parse(&bytes, file).unwrap();
    dialect::mark_plain_for_xml(&mut tree);
    let (xml, _) = convert::to_xml(&tree).unwrap_or_else(|e| panic!("{}: {e:?}", file.display()));
    let xml_path = file.with_extension("xml");
    let (mut back, _) = source::parse(xml.as_bytes(), &xml_path).unwrap();
    dialect::normalize_xml(&mut back, &xml_path);
    (xml.into_bytes(), convert::to_json(&back).into_bytes())
}

#[test]
fn every_json_scene_means_the_same_written_as_xml_and_back() {
    let Some(root) = corpus_root() else {
        eprintln!("SKIPPED: course corpus not found at ../shared/scenes (set GLINT_SCENES to its path)");
        return;
    };
    let mut scenes = Vec::new();
    for hw in ["hw1", "hw2", "hw3"] {
        files(&root.join(hw), "json", &mut scenes);
    }
    assert!(scenes.len() > 1000, "only {} JSON scenes under {}", scenes.len(), root.display());
    let mut failures = Vec::new();
    let mut refused = 0;
    for file in &scenes {
        // Scenes whose PLY files are absent (MANIFEST.md) must fail the same way from either file.
        let json = load::load_file(file).map(|d| meaning(&d)).map_err(|e| problems(&e));
        refused += usize::from(json.is_err());
        let (xml, json_again) = round_trip(file);
        for (bytes, name) in [(&xml, file.with_extension("xml")), (&json_again, file.with_extension("again.json"))] {
            let other = load::load_bytes(bytes, &name).map(|d| meaning(&d)).map_err(|e| problems(&e));
            if other != json {
                failures.push(format!("{}: loads differently from the JSON: {:?}", name.display(), other.err()));
            }
        }
    }
    println!("{refused} of them refused alike for absent PLY files");
    println!("{} JSON scenes written as XML and back", scenes.len());
    assert!(failures.is_empty(), "{} failure(s):\n{}", failures.len(), failures.join("\n"));
}

fn render_all(desc: &SceneDesc) -> Vec<RgbImage> {
    let (scene, _) = build(desc, &GeometryCache::new()).unwrap();
    (0..scene.cameras.len())
        .map(|i| render_with(&scene, i, &Default::default(), &|_| {}).0.to_rgb8(Quantize::default()))
        .collect()
}

#[test]
fn small_scenes_render_the_same_images_from_either_format() {
    let Some(root) = corpus_root() else {
        eprintln!("SKIPPED: course corpus not found at ../shared/scenes (set GLINT_SCENES to its path)");
        return;
    };
    for rel in ["hw1/inputs/spheres_mirror.json", "hw1/inputs/simple.json", "hw2/inputs/simple_transform.json"] {
        let file = root.join(rel);
        let (xml, _) = round_trip(&file);
        let a = render_all(&load::load_file(&file).unwrap());
        let b = render_all(&load::load_bytes(&xml, &file.with_extension("xml")).unwrap());
        assert!(a == b, "{rel}: the XML renders differently");
    }
    // Course XML scenes (PLY meshes, transformations; HW6 BRDFs with their attributes) and their
    // JSON conversions (made in memory and read as if beside them: the corpus is read-only).
    for (rel, keys) in [
        ("hw5/inputs/cube_point.xml", &[][..]),
        ("hw6/inputs/brdf/brdf_torrancesparrow.xml", &["\"BRDFs\"", "\"_BRDF\"", "\"_kdfresnel\"", "\"Exponent\""][..]),
        ("hw6/inputs/brdf/brdf_phong_modified_normalized.xml", &["\"_BRDF\"", "\"_normalized\""][..]),
    ] {
        let file = root.join(rel);
        let (mut tree, _) = source::parse(&std::fs::read(&file).unwrap(), &file).unwrap();
        assert!(dialect::normalize_xml(&mut tree, &file).is_empty());
        let json = convert::to_json(&tree);
        for key in keys {
            assert!(json.contains(key), "{rel}: the JSON has no {key}");
        }
        let a = render_all(&load::load_file(&file).unwrap());
        let b = render_all(&load::load_bytes(json.as_bytes(), &file.with_extension("json")).unwrap());
        assert!(a == b, "{rel} and its JSON render differently");
    }
}

#[test]
fn the_command_converts_both_ways_and_refuses_unknown_outputs() {
    let dir = std::env::temp_dir().join(format!("glint-convert-cli-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let glint = |args: &[&Path]| Command::new(env!("CARGO_BIN_EXE_glint")).arg("convert").args(args).output().unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes/two_spheres_small.json");
    let (xml, json) = (dir.join("s.xml"), dir.join("s.json"));
    let r = glint(&[&scene, Path::new("-o"), &xml]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let r = glint(&[&xml, Path::new("-o"), &json]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let a = load::load_file(&scene).unwrap();
    assert_eq!(meaning(&load::load_file(&xml).unwrap()), meaning(&a));
    assert_eq!(meaning(&load::load_file(&json).unwrap()), meaning(&a));
    let r = glint(&[&scene, Path::new("-o"), &dir.join("s.yaml")]);
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("must be named .json or .xml"));
    std::fs::write(dir.join("bad.xml"), "<Scene>\n  <Cameras>\n</Scene>\n").unwrap();
    let r = glint(&[&dir.join("bad.xml"), Path::new("-o"), &dir.join("bad.json")]);
    assert_eq!(r.status.code(), Some(1));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("bad.xml:3:1: malformed XML: expected the closing tag </Cameras>"), "{err}");
    assert!(!dir.join("bad.json").exists());
}
