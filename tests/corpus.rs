//! Renders the complete course scenes of `../shared/scenes` and compares each image with the
//! course's reference, against the per-scene thresholds of `tests/corpus.tsv`.
//!
//! Skips (saying so) when the corpus is absent, as in a user's clone. `GLINT_SCENES` points at
//! another copy. On failure, the rendered image and a difference map are left under
//! `target/corpus/` and the PSNR and worst pixel are printed.

use glint::image::{compare, diff_image, read_png, write_png};
use glint::integrator::Options;
use glint::pipeline;
use glint::render::RenderOptions;
use glint::scene::GeometryCache;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

struct Row {
    scene: String,
    image: String,
    reference: String,
    min_psnr: f64,
    max_share_percent: f64,
    cull: bool,
    /// Samples per pixel instead of the file's (`spp=N`), to keep the sampled scenes quick.
    spp: Option<u32>,
}

fn table() -> Vec<Row> {
    let text = include_str!("corpus.tsv");
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split('\t').collect();
            assert!(f.len() == 5 || f.len() == 6, "corpus.tsv: bad row {l:?}");
            let flags: Vec<&str> = f.get(5).copied().unwrap_or("").split(',').filter(|s| !s.is_empty()).collect();
            let spp = flags.iter().find_map(|f| f.strip_prefix("spp=")).map(|n| n.parse().expect("spp=N"));
            for flag in &flags {
                assert!(*flag == "cull" || flag.starts_with("spp="), "corpus.tsv: unknown flag {flag:?}");
            }
            Row {
                scene: f[0].into(),
                image: f[1].into(),
                reference: f[2].into(),
                min_psnr: f[3].parse().expect("min PSNR"),
                max_share_percent: f[4].parse().expect("max share"),
                cull: flags.contains(&"cull"),
                spp,
            }
        })
        .collect()
}

fn corpus_root() -> Option<PathBuf> {
    let root = std::env::var_os("GLINT_SCENES")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/scenes"));
    root.is_dir().then_some(root)
}

#[test]
fn course_scenes_match_their_references() {
    let Some(root) = corpus_root() else {
        eprintln!("SKIPPED: course corpus not found at ../shared/scenes (set GLINT_SCENES to its path)");
        return;
    };
    let rows = table();
    let out_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/corpus");
    std::fs::create_dir_all(&out_dir).unwrap();
    // Render each scene file once, keeping every camera's image.
    let cache = GeometryCache::new();
    let mut images = HashMap::new();
    let mut failures = Vec::new();
    let mut scores = Vec::new();
    for row in &rows {
        if !images.contains_key(&row.scene) {
            // The same pipeline as `glint render` (with the row's flags).
            let render =
                RenderOptions { trace: Options { cull_backfaces: row.cull }, spp: row.spp, ..Default::default() };
            let opts = pipeline::Options { render, ..Default::default() };
            let p = pipeline::prepare(&root.join(&row.scene), &cache, &opts)
                .unwrap_or_else(|f| panic!("{}: {}", row.scene, f.summary()));
            let mut by_name = HashMap::new();
            for (i, cam) in p.scene.cameras.iter().enumerate() {
                let r = pipeline::render_camera(&p, i, &opts, &|_| {}).unwrap_or_else(|f| panic!("{}", f.summary()));
                by_name.insert(cam.image_name.clone(), pipeline::develop_image(&r, &opts));
            }
            images.insert(row.scene.clone(), by_name);
        }
        let ours = images[&row.scene]
            .get(&row.image)
            .unwrap_or_else(|| panic!("{}: no camera writes {}", row.scene, row.image));
        let reference = read_png(&root.join(&row.reference)).unwrap();
        let c = compare(ours, &reference, 8).unwrap();
        let share = c.differing_share * 100.0;
        println!("{:<34} {:>7.2} dB  {:>6.3}% > 8 levels", row.image, c.psnr_db, share);
        scores.push(c.psnr_db);
        if c.psnr_db < row.min_psnr || share > row.max_share_percent {
            let stem = row.image.trim_end_matches(".png");
            write_png(&out_dir.join(format!("{stem}.actual.png")), ours).unwrap();
            write_png(&out_dir.join(format!("{stem}.diff.png")), &diff_image(ours, &reference).unwrap()).unwrap();
            failures.push(format!(
                "{}: {} (needs >= {} dB and <= {}%; images in target/corpus/)",
                row.image,
                c.summary(),
                row.min_psnr,
                row.max_share_percent
            ));
        }
    }
    scores.sort_by(f64::total_cmp);
    println!("{} images, median PSNR {:.2} dB", scores.len(), scores[scores.len() / 2]);
    assert!(failures.is_empty(), "{} image(s) below their bar:\n{}", failures.len(), failures.join("\n"));
}
