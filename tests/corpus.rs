//! Renders the complete course scenes of `../shared/scenes` and compares each image with the
//! course's reference, against the per-scene thresholds of `tests/corpus.tsv`. An HDR camera
//! image is compared through the PNG its `Tonemap` develops (as `glint render` writes it).
//!
//! Skips (saying so) when the corpus is absent, as in a user's clone. `GLINT_SCENES` points at
//! another copy. On failure, the rendered image and a difference map are left under
//! `target/corpus/` and the PSNR and worst pixel are printed.

mod common;
#[path = "common/corpus_flags.rs"]
mod corpus_flags;
use common::corpus_root;
use corpus_flags::CorpusFlags;
use glint::develop::{DevelopOptions, develop, tonemapped_outputs};
use glint::image::{compare, diff_image, read_png, write_png};
use glint::pipeline;
use glint::scene::GeometryCache;
use std::collections::HashMap;
use std::path::Path;

struct Row {
    scene: String,
    image: String,
    reference: String,
    min_psnr: f64,
    max_share_percent: f64,
    flags: CorpusFlags,
}

/// The pixels of `region` (or all) of a `width` x `height` image, row-major.
fn region_mask(width: u32, height: u32, region: Option<[u32; 4]>) -> Vec<bool> {
    let [x0, y0, x1, y1] = region.unwrap_or([0, 0, width, height]);
    (0..height).flat_map(|y| (0..width).map(move |x| x >= x0 && x < x1 && y >= y0 && y < y1)).collect()
}

/// PSNR and the share of pixels differing by more than 8 levels, over the masked pixels.
fn masked_scores(ours: &glint::image::RgbImage, reference: &glint::image::RgbImage, mask: &[bool]) -> (f64, f64, f64) {
    let (mut sq, mut n, mut differing) = (0u64, 0u64, 0u64);
    for ((a, b), _) in ours.data.chunks_exact(3).zip(reference.data.chunks_exact(3)).zip(mask).filter(|(_, m)| **m) {
        let d: Vec<u64> = a.iter().zip(b).map(|(x, y)| u64::from(x.abs_diff(*y))).collect();
        sq += d.iter().map(|d| d * d).sum::<u64>();
        differing += u64::from(d.iter().any(|&d| d > 8));
        n += 1;
    }
    let mse = sq as f64 / (3 * n.max(1)) as f64;
    let psnr = if mse == 0.0 { f64::INFINITY } else { 10.0 * (255.0f64 * 255.0 / mse).log10() };
    (psnr, differing as f64 / n.max(1) as f64, n as f64 / mask.len().max(1) as f64)
}

fn table() -> Vec<Row> {
    let text = include_str!("corpus.tsv");
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split('\t').collect();
            assert!(f.len() == 5 || f.len() == 6, "corpus.tsv: bad row {l:?}");
            Row {
                scene: f[0].into(),
                image: f[1].into(),
                reference: f[2].into(),
                min_psnr: f[3].parse().expect("min PSNR"),
                max_share_percent: f[4].parse().expect("max share"),
                flags: CorpusFlags::parse(f.get(5).copied().unwrap_or("")),
            }
        })
        .collect()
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
            let opts = row.flags.pipeline_options();
            let p = pipeline::prepare(&root.join(&row.scene), &cache, &opts)
                .unwrap_or_else(|f| panic!("{}: {}", row.scene, f.summary()));
            let mut by_name = HashMap::new();
            for (i, cam) in p.scene.cameras.iter().enumerate() {
                let r = pipeline::render_camera(&p, i, &opts, &|_| {}).unwrap_or_else(|f| panic!("{}", f.summary()));
                // And the PNGs `glint render` tone-maps an HDR image into (HW5-HW6 `Tonemap`).
                for (name, tonemap) in tonemapped_outputs(&cam.image_name, &cam.tonemaps) {
                    by_name.insert(name, develop(&r.film, &DevelopOptions { tonemap, ..opts.develop }));
                }
                by_name.insert(cam.image_name.clone(), pipeline::develop_image(&r, &opts));
            }
            images.insert(row.scene.clone(), by_name);
        }
        let ours = images[&row.scene]
            .get(&row.image)
            .unwrap_or_else(|| panic!("{}: no camera writes {}", row.scene, row.image));
        let reference = read_png(&root.join(&row.reference)).unwrap();
        let c = compare(ours, &reference, 8).unwrap();
        let (psnr, share) = if row.flags.region.is_some() {
            let mask = region_mask(ours.width, ours.height, row.flags.region);
            let (psnr, share, kept) = masked_scores(ours, &reference, &mask);
            println!(
                "{:<34} (whole image {:.2} dB; {:.1}% of the pixels compared)",
                row.image,
                c.psnr_db,
                kept * 100.0
            );
            (psnr, share * 100.0)
        } else {
            (c.psnr_db, c.differing_share * 100.0)
        };
        println!("{:<34} {:>7.2} dB  {:>6.3}% > 8 levels", row.image, psnr, share);
        scores.push(psnr);
        if psnr < row.min_psnr || share > row.max_share_percent {
            let stem = row.image.trim_end_matches(".png");
            write_png(&out_dir.join(format!("{stem}.actual.png")), ours).unwrap();
            write_png(&out_dir.join(format!("{stem}.diff.png")), &diff_image(ours, &reference).unwrap()).unwrap();
            failures.push(format!(
                "{}: {:.2} dB, {:.3}% > 8 levels (whole image: {}) (needs >= {} dB and <= {}%; images in target/corpus/)",
                row.image,
                psnr,
                share,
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
