//! The course's XML scenes (`../shared/scenes/hw4..hw6`, 2022): every one loads into a
//! `SceneDesc` through the same loader as the JSON scenes, and every feature glint does not render
//! yet is named in a warning (which element, which feature). The expected features per file are
//! in `tests/xml.tsv`; a file whose warnings change fails with the new list, to update it on
//! purpose.
//!
//! Skips (saying so) when the corpus is absent. `GLINT_SCENES` points at another copy.

use glint::scene::{GeometryCache, build, load};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn corpus_root() -> Option<PathBuf> {
    let root = std::env::var_os("GLINT_SCENES")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/scenes"));
    root.is_dir().then_some(root)
}

/// Every `.xml` file under `dir`, sorted.
fn xml_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            xml_files(&p, out);
        } else if p.extension().is_some_and(|x| x.eq_ignore_ascii_case("xml")) {
            out.push(p);
        }
    }
    out.sort();
}

/// A warning reduced to what it is about: the scene path with element numbers dropped, and
/// the first words of its message (`Textures: textures is not supported yet`).
fn gist(w: &glint::Diagnostic) -> String {
    let mut path = String::new();
    let mut in_index = false;
    for c in w.path.chars() {
        match c {
            '[' => in_index = true,
            ']' => in_index = false,
            _ if !in_index => path.push(c),
            _ => {}
        }
    }
    let message = w.message.split(';').next().unwrap_or("");
    format!("{path}: {message}")
}

/// `tests/xml.tsv`: file (relative to the corpus) -> its warnings' gists, sorted and unique.
fn expected() -> BTreeMap<String, Vec<String>> {
    let mut out: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for line in include_str!("xml.tsv").lines().filter(|l| !l.starts_with('#') && !l.trim().is_empty()) {
        let (file, gist) = line.split_once('\t').unwrap_or_else(|| panic!("xml.tsv: bad row {line:?}"));
        out.entry(file.to_string()).or_default().push(gist.to_string());
    }
    out
}

#[test]
fn every_course_xml_scene_loads_and_names_what_it_does_not_render() {
    let Some(root) = corpus_root() else {
        eprintln!("SKIPPED: course corpus not found at ../shared/scenes (set GLINT_SCENES to its path)");
        return;
    };
    let mut files = Vec::new();
    for hw in ["hw4", "hw5", "hw6"] {
        xml_files(&root.join(hw), &mut files);
    }
    assert!(files.len() >= 48, "only {} XML scenes found under {}", files.len(), root.display());
    let expected = expected();
    let cache = GeometryCache::new();
    let mut problems = Vec::new();
    let mut table = String::new();
    let mut total = 0;
    for file in &files {
        let rel = file.strip_prefix(&root).unwrap().to_string_lossy().replace('\\', "/");
        let desc = match load::load_file(file) {
            Ok(d) => d,
            Err(e) => {
                problems.push(format!("{rel}: does not load: {e}"));
                continue;
            }
        };
        let mut gists: Vec<String> = desc.warnings.iter().map(gist).collect();
        gists.sort();
        gists.dedup();
        total += desc.warnings.len();
        println!("{rel}: {} warnings", desc.warnings.len());
        for g in &gists {
            println!("    {g}");
            table.push_str(&format!("{rel}\t{g}\n"));
        }
        let want = expected.get(&rel).cloned().unwrap_or_default();
        if gists != want {
            problems.push(format!("{rel}: warnings differ from tests/xml.tsv"));
        }
        // Files that use textures, BRDFs, tone mapping, new lights or path tracing say so.
        let text = std::fs::read_to_string(file).unwrap();
        for (element, feature) in [
            ("<Textures>", "textures"),
            ("<BRDFs>", "BRDFs"),
            ("<Tonemap>", "tone mapping"),
            ("<Renderer>", "path tracing"),
            ("<SpotLight", "SpotLight"),
            ("<DirectionalLight", "DirectionalLight"),
            ("<SphericalDirectionalLight", "SphericalDirectionalLight"),
            ("<LightMesh", "LightMesh"),
            ("<LightSphere", "LightSphere"),
        ] {
            if text.contains(element) && !gists.iter().any(|g| g.contains(feature)) {
                problems.push(format!("{rel}: uses {element} but no warning names {feature}"));
            }
        }
        // Building reads the PLY files: it may fail only for files the MANIFEST lists as absent
        // (none of the XML scenes' meshes are). Big scenes are skipped to keep the test quick.
        if std::fs::metadata(file).map(|m| m.len()).unwrap_or(0) < 200_000
            && let Err(e) = build(&desc, &cache)
        {
            problems.push(format!("{rel}: does not build: {e}"));
        }
    }
    println!("{} XML scenes, {total} warnings", files.len());
    if !problems.is_empty() {
        let out = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/xml.tsv.new");
        std::fs::write(&out, &table).unwrap();
        panic!("{}\n(the warnings found are in {})", problems.join("\n"), out.display());
    }
}
