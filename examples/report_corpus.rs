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

// The table's flags column, read as the corpus test reads it (`region` is the test's alone).
#[allow(dead_code)]
#[path = "../tests/common/corpus_flags.rs"]
mod corpus_flags;
use corpus_flags::CorpusFlags;

/// The corpus table's scenes, each once, with its flags.
fn corpus_scenes(only: &[String]) -> Vec<(String, CorpusFlags)> {
    let text = include_str!("../tests/corpus.tsv");
    let mut scenes: Vec<(String, CorpusFlags)> = Vec::new();
    for line in text.lines().filter(|l| !l.starts_with('#') && !l.trim().is_empty()) {
        let f: Vec<&str> = line.split('\t').collect();
        let scene = f[0].to_string();
        let hw = scene.split('/').next().unwrap_or("");
        if (!only.is_empty() && !only.iter().any(|o| o == hw)) || scenes.iter().any(|s| s.0 == scene) {
            continue;
        }
        scenes.push((scene, CorpusFlags::parse(f.get(5).copied().unwrap_or(""))));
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
    for (scene, flags) in corpus_scenes(&args.only) {
        let folder = Path::new(&scene).parent().unwrap_or(Path::new("")).to_path_buf();
        let opts = CollectOptions {
            scenes_root: Some(root.clone()),
            images_dir: args.images.as_ref().map(|d| d.join(&folder)),
            out_dir: args.out.join("images").join(&folder),
            pipeline: flags.pipeline_options(),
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
