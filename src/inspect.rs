//! The commands that compare images with others: `glint compare` (two images), `glint report`
//! (a batch against the course references, as an HTML page) and `glint check` (a student's images
//! against the references and glint's render).

use crate::cli::{CheckArgs, CompareArgs, ReportArgs};
use crate::scene_files;
use anyhow::Context;
use glint::develop::DevelopOptions;
use glint::error::{escape_controls, shown};
use glint::image::{self, AnyImage, write_png};
use glint::scene::GeometryCache;
use std::io::Write;
use std::path::Path;
use std::process::ExitCode;

pub fn compare(args: &CompareArgs) -> anyhow::Result<ExitCode> {
    for (out, flag) in [(&args.diff, "--diff"), (&args.flip_map, "--flip-map")] {
        let Some(out) = out else { continue };
        for (input, which) in [(&args.a, "the image under test"), (&args.b, "the reference")] {
            if same_file(out, input) {
                eprintln!(
                    "error: {flag} {} is {which}; writing the heat map there would replace it: give {flag} another file",
                    out.display()
                );
                return Ok(ExitCode::from(2));
            }
        }
    }
    let a = image::read_image(&args.a)?;
    let b = image::read_image(&args.b)?;
    // Two float images are also compared in linear space; every pair is compared in 8 bits, a
    // float image developed as `glint render` develops a PNG (clamp to [0, 255], truncate).
    let linear = match (&a, &b) {
        (AnyImage::Float(fa), AnyImage::Float(fb)) => Some(image::compare_float(fa, fb)?),
        _ => None,
    };
    let develop = DevelopOptions::default();
    let (a, b) = (a.into_rgb8(&develop), b.into_rgb8(&develop));
    let c = image::compare(&a, &b, 8)?;
    let _ = writeln!(std::io::stdout(), "{}", c.summary());
    if let Some(linear) = linear {
        let _ = writeln!(std::io::stdout(), "{}", linear.summary());
        let _ = writeln!(std::io::stdout(), "{}", linear.agreement());
    }
    // FLIP last: the lines before it are what compare printed before it had FLIP.
    let flip = image::flip::flip(&a, &b)?;
    let _ = writeln!(std::io::stdout(), "FLIP {:.4} (mean; 0 for identical images)", flip.mean);
    if let Some(out) = &args.flip_map {
        write_png(out, &flip.heat_map())?;
    }
    if let Some(out) = &args.diff {
        write_png(out, &image::diff_image(&a, &b)?)?;
    }
    if let Some(min) = args.min_psnr
        && c.psnr_db < min
    {
        eprintln!("error: PSNR {:.2} dB is below the required {min} dB", c.psnr_db);
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}

/// Whether `a` and `b` name one existing file (through links, `..` or another spelling).
fn same_file(a: &Path, b: &Path) -> bool {
    let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b)) else { return false };
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        (ma.dev(), ma.ino()) == (mb.dev(), mb.ino())
    }
    #[cfg(not(unix))]
    {
        let _ = (ma, mb);
        matches!((a.canonicalize(), b.canonicalize()), (Ok(x), Ok(y)) if x == y)
    }
}

pub fn report(args: &ReportArgs) -> anyhow::Result<ExitCode> {
    use glint::report::{ReportOptions, build_report_with, collect::CollectOptions, collect::collect_entries};
    // A missing --images folder would otherwise mean: no image found, render them all.
    if let Some(dir) = &args.images
        && !dir.is_dir()
    {
        let why = if dir.exists() { "is not a directory" } else { "does not exist" };
        eprintln!("error: --images {}: {why} (the folder of images to take instead of rendering)", shown(dir));
        return Ok(ExitCode::from(2));
    }
    let scenes = scene_files(&args.scenes)?;
    let opts = CollectOptions {
        scenes_root: args.scenes_root.clone(),
        images_dir: args.images.clone(),
        out_dir: args.images_out.clone(),
        pipeline: args.flags.pipeline_options(),
    };
    let entries = collect_entries(&scenes, &opts, &GeometryCache::new(), &mut |e| {
        eprintln!("{}: {}", escape_controls(&e.image_name), escape_controls(e.error.as_deref().unwrap_or("ok")));
    });
    let page_opts = ReportOptions { title: None, scenes_root: args.scenes_root.clone() };
    let summary = build_report_with(&entries, &args.output, &page_opts)?;
    println!("{}", summary.table);
    println!("report: {}", args.output.display());
    Ok(ExitCode::from(u8::from(summary.failed > 0)))
}

/// `glint check`: every image of every scene, a text block each on stdout; exit status 1 when an
/// image could not be checked.
pub fn check(args: &CheckArgs) -> anyhow::Result<ExitCode> {
    if !args.theirs.is_dir() {
        eprintln!("error: --theirs {}: not a directory (the folder of the student's images)", shown(&args.theirs));
        return Ok(ExitCode::from(2));
    }
    let opts = glint::check::CheckOptions {
        theirs: args.theirs.clone(),
        scenes_root: args.scenes_root.clone(),
        pipeline: args.flags.pipeline_options(),
    };
    let cache = GeometryCache::new();
    let mut all = Vec::new();
    for file in scene_files(&args.scenes)? {
        eprintln!("checking {}", shown(&file));
        for c in glint::check::check_scene(&file, &opts, &cache) {
            for line in glint::check::output::to_text(&c).lines() {
                println!("{}", escape_controls(line));
            }
            all.push(c);
        }
    }
    if let Some(json) = &args.json {
        std::fs::write(json, glint::check::output::to_json(&all))
            .with_context(|| format!("{}: cannot write the JSON records", json.display()))?;
        eprintln!("check: {} record(s) written to {}", all.len(), json.display());
    }
    Ok(ExitCode::from(u8::from(all.iter().any(|c| c.error.is_some()))))
}
