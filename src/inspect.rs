//! The commands that compare images with others: `glint compare` (two images), `glint report`
//! (a batch against the course references, as an HTML page) and `glint check` (a student's images
//! against the references and glint's render).

use crate::cli::{CheckArgs, CompareArgs, ReportArgs};
use crate::scene_files;
use crate::ui::Ui;
use anyhow::Context;
use glint::develop::DevelopOptions;
use glint::error::{escape_controls, shown};
use glint::image::{self, AnyImage, write_png};
use glint::report::TheirTimes;
use glint::scene::GeometryCache;
use indicatif::{ProgressBar, ProgressStyle};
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
    let their_times = match read_their_times(args.course.their_times.as_deref()) {
        Ok(t) => t,
        Err(code) => return Ok(code),
    };
    let scenes = scene_files(&args.scenes)?;
    let opts = CollectOptions {
        scenes_root: args.course.scenes_root.clone(),
        images_dir: args.images.clone(),
        out_dir: args.images_out.clone(),
        pipeline: args.flags.pipeline_options(),
    };
    let entries = collect_entries(&scenes, &opts, &GeometryCache::new(), &mut |e| {
        eprintln!("{}: {}", escape_controls(&e.image_name), escape_controls(e.error.as_deref().unwrap_or("ok")));
    });
    let page_opts = ReportOptions { title: None, scenes_root: args.course.scenes_root.clone(), their_times };
    let summary = build_report_with(&entries, &args.output, &page_opts)?;
    println!("{}", summary.table);
    println!("report: {}", args.output.display());
    Ok(ExitCode::from(u8::from(summary.failed > 0)))
}

/// `--their-times FILE`, read, its warnings (`FILE:LINE: ...`) printed; a file that cannot be
/// read is a bad command line (exit status 2).
fn read_their_times(path: Option<&Path>) -> Result<Option<TheirTimes>, ExitCode> {
    let Some(path) = path else { return Ok(None) };
    match TheirTimes::read(path) {
        Ok((times, warnings)) => {
            for w in &warnings {
                eprintln!("warning: {}", escape_controls(w));
            }
            if times.is_empty() {
                eprintln!("warning: --their-times {}: no scene,seconds line", shown(path));
            }
            Ok(Some(times))
        }
        Err(e) => {
            eprintln!("error: --their-times: {}", escape_controls(&glint::pipeline::error_chain(&e)));
            Err(ExitCode::from(2))
        }
    }
}

/// `glint check`'s progress on stderr: a bar over the scenes and one naming the current render.
struct CheckProgress {
    bar: ProgressBar,
}

impl glint::check::Progress for CheckProgress {
    fn stage(&self, image: &str, what: &str, pixels: u64) {
        let template = if pixels > 0 {
            "{prefix}: {msg} [{bar:30}] {percent:>3}% {elapsed_precise}"
        } else {
            "{prefix}: {msg} {spinner} {elapsed_precise}"
        };
        self.bar.set_style(
            ProgressStyle::with_template(template)
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        self.bar.set_prefix(escape_controls(image).into_owned());
        self.bar.set_message(format!("rendering {what}"));
        self.bar.set_length(pixels);
        self.bar.reset();
    }

    fn pixels(&self, n: u64) {
        self.bar.inc(n);
    }
}

/// `glint check`: every image of every scene, a text block each on stdout; exit status 1 when an
/// image could not be checked.
pub fn check(args: &CheckArgs) -> anyhow::Result<ExitCode> {
    if !args.theirs.is_dir() {
        eprintln!("error: --theirs {}: not a directory (the folder of the student's images)", shown(&args.theirs));
        return Ok(ExitCode::from(2));
    }
    let their_times = match read_their_times(args.course.their_times.as_deref()) {
        Ok(t) => t,
        Err(code) => return Ok(code),
    };
    let opts = glint::check::CheckOptions {
        theirs: args.theirs.clone(),
        scenes_root: args.course.scenes_root.clone(),
        pipeline: args.flags.pipeline_options(),
        their_times,
        views: args.html.is_some(),
    };
    let cache = GeometryCache::new();
    let files = scene_files(&args.scenes)?;
    let ui = Ui::new(false, files.len());
    let progress = CheckProgress { bar: ui.multi.add(ProgressBar::new(0)) };
    progress.bar.enable_steady_tick(std::time::Duration::from_millis(200));
    let mut all = Vec::new();
    for file in &files {
        ui.println(&format!("checking {}", shown(file)));
        for c in glint::check::check_scene_with(file, &opts, &cache, &progress) {
            for line in glint::check::output::to_text(&c).lines() {
                ui.result(&escape_controls(line));
            }
            all.push(c);
        }
        ui.scene_done();
    }
    progress.bar.finish_and_clear();
    ui.finish();
    if let Some(json) = &args.json {
        std::fs::write(json, glint::check::output::to_json(&all))
            .with_context(|| format!("{}: cannot write the JSON records", json.display()))?;
        eprintln!("check: {} record(s) written to {}", all.len(), json.display());
    }
    if let Some(html) = &args.html {
        glint::check::html::write_page(html, &all, args.course.scenes_root.as_deref())?;
        eprintln!("check: page written to {}", html.display());
    }
    Ok(ExitCode::from(u8::from(all.iter().any(|c| c.error.is_some()))))
}
