//! The course's Perlin scenes (hw4) against their references *in character*: their references
//! used a random permutation of the gradients (a new one per run), so no renderer can match them
//! pixel for pixel, but the noise's brightness and scale must be the same. On the pixels where a
//! textured object is seen first (the object-id AOV), both images must have:
//! - the same mean luminance, within 5% (issue 20);
//! - the same dominant spatial frequency, measured as its inverse, the correlation length: the
//!   lag in pixels at which the luminance's autocorrelation along rows and columns (over runs of
//!   at least 32 masked pixels, each run's mean removed) first falls below one half; within 20%.
//!
//! Skips (saying so) when the course corpus is absent.

mod common;
use common::corpus_root;
use glint::image::{RgbImage, read_png};
use glint::pipeline;
use glint::scene::GeometryCache;

/// Scene (relative to the corpus root) and its reference.
const SCENES: [(&str, &str); 5] = [
    ("hw4/inputs/cube_perlin.xml", "hw4/reference/cube_perlin.png"),
    ("hw4/inputs/cube_perlin_bump.xml", "hw4/reference/cube_perlin_bump.png"),
    ("hw4/inputs/sphere_perlin.xml", "hw4/reference/sphere_perlin.png"),
    ("hw4/inputs/sphere_perlin_bump.xml", "hw4/reference/sphere_perlin_bump.png"),
    ("hw4/inputs/sphere_perlin_scale.xml", "hw4/reference/sphere_perlin_scale.png"),
];

fn luminance(img: &RgbImage) -> Vec<f64> {
    img.data
        .chunks_exact(3)
        .map(|c| 0.2126 * f64::from(c[0]) + 0.7152 * f64::from(c[1]) + 0.0722 * f64::from(c[2]))
        .collect()
}

fn masked_mean(lum: &[f64], mask: &[bool]) -> f64 {
    let (sum, n) = lum.iter().zip(mask).filter(|(_, m)| **m).fold((0.0, 0usize), |(s, n), (l, _)| (s + l, n + 1));
    sum / n.max(1) as f64
}

/// The runs of at least `MIN_RUN` consecutive masked pixels along rows and along columns, each
/// with its mean removed.
fn runs(lum: &[f64], mask: &[bool], w: usize, h: usize) -> Vec<Vec<f64>> {
    const MIN_RUN: usize = 32;
    let mut out = Vec::new();
    let lines = (0..h)
        .map(|y| (0..w).map(|x| y * w + x).collect::<Vec<_>>())
        .chain((0..w).map(|x| (0..h).map(|y| y * w + x).collect()));
    for line in lines {
        let mut run: Vec<f64> = Vec::new();
        for i in line.into_iter().chain(std::iter::once(usize::MAX)) {
            if i != usize::MAX && mask[i] {
                run.push(lum[i]);
                continue;
            }
            if run.len() >= MIN_RUN {
                let mean = run.iter().sum::<f64>() / run.len() as f64;
                out.push(run.iter().map(|v| v - mean).collect());
            }
            run.clear();
        }
    }
    out
}

/// The lag at which the autocorrelation over all runs first falls below one half (linearly
/// interpolated between lags).
fn correlation_length(runs: &[Vec<f64>]) -> f64 {
    let corr = |lag: usize| -> f64 {
        let (mut num, mut den) = (0.0, 0.0);
        for r in runs.iter().filter(|r| r.len() > lag) {
            num += r.iter().zip(&r[lag..]).map(|(a, b)| a * b).sum::<f64>();
            den += r.iter().map(|a| a * a).sum::<f64>();
        }
        if den > 0.0 { num / den } else { 0.0 }
    };
    let mut prev = 1.0;
    for lag in 1..32 {
        let c = corr(lag);
        if c < 0.5 {
            return (lag - 1) as f64 + (prev - 0.5) / (prev - c);
        }
        prev = c;
    }
    32.0
}

#[test]
fn perlin_scenes_match_their_references_in_brightness_and_scale() {
    let Some(root) = corpus_root() else {
        eprintln!("SKIPPED: course corpus not found at ../shared/scenes (set GLINT_SCENES to its path)");
        return;
    };
    let cache = GeometryCache::new();
    let opts = pipeline::Options { object_ids: true, ..Default::default() };
    let mut failures = Vec::new();
    println!("{:<26} {:>9} {:>9} {:>7} {:>9} {:>9} {:>7}", "scene", "mean", "ref", "ratio", "corr px", "ref", "ratio");
    for (scene, reference) in SCENES {
        let p =
            pipeline::prepare(&root.join(scene), &cache, &opts).unwrap_or_else(|f| panic!("{scene}: {}", f.summary()));
        let r = pipeline::render_camera(&p, 0, &opts, &|_| {}).unwrap_or_else(|f| panic!("{}", f.summary()));
        let ours = pipeline::develop_image(&r, &opts);
        let theirs = read_png(&root.join(reference)).unwrap();
        assert_eq!((ours.width, ours.height), (theirs.width, theirs.height), "{scene}");
        let aovs = pipeline::render_aovs(&p, 0, &opts).unwrap_or_else(|f| panic!("{}", f.summary()));
        let table = p.objects.as_ref().expect("object ids asked for");
        let textured: Vec<bool> = table.objects.iter().map(|o| o.material_kind.contains("textured")).collect();
        let mask: Vec<bool> = aovs.object.iter().map(|o| o.is_some_and(|id| textured[id as usize])).collect();
        assert!(mask.iter().filter(|m| **m).count() > 1000, "{scene}: the textured objects are hardly seen");
        let (w, h) = (ours.width as usize, ours.height as usize);
        let (lo, lt) = (luminance(&ours), luminance(&theirs));
        let (mo, mt) = (masked_mean(&lo, &mask), masked_mean(&lt, &mask));
        let (co, ct) = (correlation_length(&runs(&lo, &mask, w, h)), correlation_length(&runs(&lt, &mask, w, h)));
        let name = scene.rsplit('/').next().unwrap();
        println!("{name:<26} {mo:>9.2} {mt:>9.2} {:>7.3} {co:>9.2} {ct:>9.2} {:>7.3}", mo / mt, co / ct);
        if (mo / mt - 1.0).abs() > 0.05 {
            failures.push(format!("{name}: mean luminance {mo:.2} against the reference's {mt:.2}"));
        }
        if (co / ct - 1.0).abs() > 0.20 {
            failures.push(format!("{name}: correlation length {co:.2} px against the reference's {ct:.2}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
