//! The visual report over the course corpus: every scene of `tests/corpus.tsv` (with its flags:
//! `cull`, `spp=N`), compared with the course's references, in one HTML page.
//!
//! ```sh
//! cargo run --release --example report_corpus -- [--images DIR] [--out DIR] [--only hw1,hw2]
//! ```
//!
//! `--images DIR` takes images rendered before from `DIR/<the scene's folder under the scenes
//! root>/<ImageName>` (e.g. by `glint render ../shared/scenes/hw1/inputs/bunny.json -o
//! DIR/hw1/inputs`); the others are rendered here into `--out` (default `target/report`), where
//! `report.html` is written. `GLINT_SCENES` points at another copy of the scenes. Until the CLI
//! has `glint report`, this is its driver.

use glint::report::{CollectOptions, ReportEntry, ReportOptions, build_report_with, collect_entries};
use glint::scene::GeometryCache;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

struct Args {
    images: Option<PathBuf>,
    out: PathBuf,
    only: Vec<String>,
}

fn parse_args() -> Result<Args, String> {
    let mut args = Args { images: None, out: PathBuf::from("target/report"), only: Vec::new() };
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut value = || it.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--images" => args.images = Some(value()?.into()),
            "--out" => args.out = value()?.into(),
            "--only" => args.only = value()?.split(',').map(str::to_string).collect(),
            _ => return Err(format!("unknown argument {a:?} (use --images DIR, --out DIR, --only hw1,hw2)")),
        }
    }
    Ok(args)
}

/// A corpus scene and how tests/corpus.tsv's flags render it.
struct CorpusScene {
    scene: String,
    cull: bool,
    spp: Option<u32>,
    bilinear: bool,
}

/// The corpus table's scenes, each once, with its flags.
fn corpus_scenes(only: &[String]) -> Vec<CorpusScene> {
    let text = include_str!("../tests/corpus.tsv");
    let mut scenes: Vec<CorpusScene> = Vec::new();
    for line in text.lines().filter(|l| !l.starts_with('#') && !l.trim().is_empty()) {
        let f: Vec<&str> = line.split('\t').collect();
        let flags: Vec<&str> = f.get(5).map_or(Vec::new(), |s| s.split(',').collect());
        let scene = f[0].to_string();
        let hw = scene.split('/').next().unwrap_or("");
        if (!only.is_empty() && !only.iter().any(|o| o == hw)) || scenes.iter().any(|s| s.scene == scene) {
            continue;
        }
        let spp = flags.iter().find_map(|f| f.strip_prefix("spp=")).and_then(|n| n.parse().ok());
        scenes.push(CorpusScene { scene, cull: flags.contains(&"cull"), spp, bilinear: flags.contains(&"bilinear") });
    }
    scenes
}

fn main() -> ExitCode {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let root = std::env::var_os("GLINT_SCENES")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/scenes"));
    if !root.is_dir() {
        eprintln!("error: {}: no course scenes there (set GLINT_SCENES)", root.display());
        return ExitCode::from(1);
    }
    let cache = GeometryCache::new();
    let mut entries: Vec<ReportEntry> = Vec::new();
    for CorpusScene { scene, cull, spp, bilinear } in corpus_scenes(&args.only) {
        let folder = Path::new(&scene).parent().unwrap_or(Path::new("")).to_path_buf();
        let opts = CollectOptions {
            scenes_root: Some(root.clone()),
            images_dir: args.images.as_ref().map(|d| d.join(&folder)),
            out_dir: args.out.join("images").join(&folder),
            pipeline: glint::pipeline::Options {
                render: glint::render::RenderOptions {
                    trace: glint::integrator::Options { cull_backfaces: cull, ..Default::default() },
                    spp,
                    ..Default::default()
                },
                texture_filter: bilinear.then_some(glint::texture::Interpolation::Bilinear),
                ..Default::default()
            },
        };
        entries.extend(collect_entries(&[root.join(&scene)], &opts, &cache, &mut |e| {
            let how = if e.error.is_some() {
                "failed"
            } else if e.timings.is_some() {
                "rendered"
            } else {
                "taken"
            };
            eprintln!("{how}: {} ({scene})", e.image_name);
        }));
    }
    let page = args.out.join("report.html");
    let opts = ReportOptions { title: Some("glint: course corpus".into()), scenes_root: Some(root), their_times: None };
    match build_report_with(&entries, &page, &opts) {
        Ok(summary) => {
            println!("{}\n{}", summary.line(), summary.table);
            println!("report: {}", page.display());
            if summary.failed > 0 { ExitCode::from(1) } else { ExitCode::SUCCESS }
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}
