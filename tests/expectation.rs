//! Sampled course references (HW6 direct lighting and path tracing) matched in expectation:
//! each scene of `tests/expectation.tsv` is rendered with the row's renderer options and sample
//! count and compared with its reference EXR by mean luminance and by the PSNR of block averages
//! (`glint compare` prints the same numbers), since two unbiased renders agree only up to their
//! noise. Skips (saying so) when the course corpus is absent.

mod common;
use common::corpus_root;
use glint::image::compare::{block_psnr, mean_luminance};
use glint::image::read_exr;
use glint::integrator::{Integrator, PathParams};
use glint::pipeline;
use glint::render::RenderOptions;
use glint::scene::GeometryCache;

struct Row {
    scene: String,
    image: String,
    reference: String,
    spp: u32,
    /// `-` keeps the camera's renderer; otherwise path tracing with these RendererParams.
    params: Option<String>,
    max_mean_off_percent: f64,
    block: u32,
    min_block_psnr: f64,
    /// `OLD=>NEW`, one a column: text edits of the scene file (`\n` for a line break) that make
    /// it the scene its reference shows (the corpus's copies are a student's edited files).
    edits: Vec<(String, String)>,
}

fn table() -> Vec<Row> {
    include_str!("expectation.tsv")
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split('\t').collect();
            assert!(f.len() >= 8, "expectation.tsv: bad row {l:?}");
            Row {
                scene: f[0].into(),
                image: f[1].into(),
                reference: f[2].into(),
                spp: f[3].parse().expect("spp"),
                params: (f[4] != "-").then(|| f[4].trim_matches('"').to_string()),
                max_mean_off_percent: f[5].parse().expect("mean"),
                block: f[6].parse().expect("block"),
                min_block_psnr: f[7].parse().expect("block PSNR"),
                edits: f[8..]
                    .iter()
                    .map(|e| {
                        let (old, new) = e.split_once("=>").expect("edit OLD=>NEW");
                        (old.replace("\\n", "\n"), new.replace("\\n", "\n"))
                    })
                    .collect(),
            }
        })
        .collect()
}

#[test]
fn sampled_references_are_matched_in_expectation() {
    let Some(root) = corpus_root() else {
        eprintln!("SKIPPED: course corpus not found at ../shared/scenes (set GLINT_SCENES to its path)");
        return;
    };
    let cache = GeometryCache::new();
    let mut failures = Vec::new();
    for row in table() {
        let path_params = row.params.as_deref().map(|words| {
            let mut p = PathParams::default();
            assert!(p.parse_flags(words).is_empty(), "expectation.tsv: unknown words in {words:?}");
            p
        });
        let render = RenderOptions {
            spp: Some(row.spp),
            integrator: path_params.map(Integrator::Path),
            path_params,
            ..Default::default()
        };
        let opts = pipeline::Options { render, ..Default::default() };
        let mut scene = root.join(&row.scene);
        if !row.edits.is_empty() {
            // The edited copy goes beside the test's other outputs (the scenes it edits name no
            // other files).
            let mut text = std::fs::read_to_string(&scene).unwrap();
            for (old, new) in &row.edits {
                assert_eq!(text.matches(old.as_str()).count(), 1, "{}: the edit {old:?} must match once", row.scene);
                text = text.replace(old.as_str(), new);
            }
            let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/expectation");
            std::fs::create_dir_all(&dir).unwrap();
            scene = dir.join(format!("{}.{}", row.image, scene.extension().unwrap().to_string_lossy()));
            std::fs::write(&scene, text).unwrap();
        }
        let p = pipeline::prepare(&scene, &cache, &opts).unwrap_or_else(|f| panic!("{}: {}", row.scene, f.summary()));
        let camera = p.scene.cameras.iter().position(|c| c.image_name == row.image).expect("camera writes the image");
        let ours = pipeline::render_camera(&p, camera, &opts, &|_| {}).unwrap_or_else(|f| panic!("{}", f.summary()));
        let reference = read_exr(&root.join(&row.reference)).unwrap();
        let ratio = mean_luminance(&ours.film) / mean_luminance(&reference);
        let psnr = block_psnr(&ours.film, &reference, row.block);
        let label = format!("{} {}", row.reference, row.params.as_deref().unwrap_or(""));
        println!("{label:<75} mean ratio {ratio:.4}  block PSNR {psnr:.2} dB ({0}x{0})", row.block);
        if (ratio - 1.0).abs() * 100.0 > row.max_mean_off_percent || psnr < row.min_block_psnr {
            failures.push(format!(
                "{label}: mean ratio {ratio:.4}, block PSNR {psnr:.2} dB (needs within {}% and >= {} dB)",
                row.max_mean_off_percent, row.min_block_psnr
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
