//! The `glint` command line: renders scenes and compares images. It owns the terminal: progress
//! bars, warnings and errors go to stderr, results to stdout. Exit codes: 0 success, 1 a scene
//! could not be rendered (or images differ more than allowed), 2 bad command line.
//!
//! A scene writes its images only once every camera of it has rendered, each atomically (temporary
//! file, then rename), so a failure never leaves a partial or truncated image; with `--strict`
//! any warning fails the scene the same way. Should glint itself fail (a panic, i.e. a bug), the
//! scene is reported as failed and the others still render.

use anyhow::{Context, bail};
use clap::{Args, Parser, Subcommand};
use glint::camera::Aperture;
use glint::image::{self, output_file_name, read_png, write_png};
use glint::integrator::whitted::Options;
use glint::render::{Quantize, RenderOptions};
use glint::report::records::{ImageRecord, Measured, Timings};
use glint::sampling::SamplerKind;
use glint::sampling::filter::Filter;
use glint::scene::desc::SceneDesc;
use glint::scene::{GeometryCache, build, load};
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::Write;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

const EXIT_HELP: &str = "Exit status: 0 success, 1 a scene could not be rendered (or compare found the images too different), 2 bad command line.";

/// At most this many errors, and as many warnings, are printed per scene.
const MAX_SHOWN: usize = 50;

#[derive(Parser)]
#[command(name = "glint", version, about = "A fast ray tracer for the CENG795 scene format (JSON or XML)", after_help = EXIT_HELP)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render scene files: one PNG per camera, named by the camera's ImageName.
    #[command(after_help = EXIT_HELP)]
    Render(RenderArgs),
    /// Compare two PNG images: PSNR over 8-bit RGB and the share of pixels that differ by more than 8 levels.
    #[command(after_help = EXIT_HELP)]
    Compare(CompareArgs),
    /// Trace a ray dump (../shared/bench/README.md) through glint's BVH and print JSON lines:
    /// the build time, then Mrays/s per ray set (best of the repetitions).
    #[command(name = "bench-rays", after_help = EXIT_HELP)]
    BenchRays(BenchRaysArgs),
    /// Assemble frames (PNG files, or directories of them, in name order) into a video: MP4 with
    /// ffmpeg, else an animated PNG or GIF.
    #[command(after_help = EXIT_HELP)]
    Video(VideoArgs),
    /// Convert a scene file between XML and JSON (the formats are chosen by the extensions), so
    /// that the output renders as the input does.
    #[command(after_help = EXIT_HELP)]
    Convert(ConvertArgs),
    /// Render scenes (or take already rendered images) and write one HTML page comparing each
    /// image with the course reference: ours | reference | difference, PSNR, times, features.
    #[command(after_help = EXIT_HELP)]
    Report(ReportArgs),
}

/// A video name glint can write, checked before anything renders.
fn video_path(s: &str) -> Result<PathBuf, String> {
    let p = PathBuf::from(s);
    glint::video::format_of(&p).map(|_| p).map_err(|e| e.to_string())
}

/// A records file name glint can write, checked before anything renders.
fn report_path(s: &str) -> Result<PathBuf, String> {
    let p = PathBuf::from(s);
    glint::report::RecordFormat::from_path(&p)
        .map(|_| p)
        .ok_or_else(|| format!("{s}: the name must end in .json or .csv"))
}

#[derive(Args)]
struct VideoArgs {
    /// Frame images, or directories of them.
    #[arg(required = true, value_name = "FRAMES")]
    frames: Vec<PathBuf>,
    /// The video to write: .mp4 (needs ffmpeg; otherwise an animated PNG is written next to it),
    /// .png/.apng (animated PNG) or .gif.
    #[arg(short, long, value_name = "OUT", value_parser = video_path)]
    output: PathBuf,
    /// Frames per second.
    #[arg(long, value_name = "N", default_value_t = 30, value_parser = clap::value_parser!(u32).range(1..=240))]
    fps: u32,
}

#[derive(Args)]
struct ConvertArgs {
    /// The scene to read (.json or .xml).
    #[arg(value_name = "IN")]
    input: PathBuf,
    /// The scene to write: .json or .xml.
    #[arg(short, long, value_name = "OUT")]
    output: PathBuf,
}

#[derive(Args)]
struct ReportArgs {
    /// Scene files or directories of them.
    #[arg(required = true, value_name = "SCENE")]
    scenes: Vec<PathBuf>,
    /// The page to write.
    #[arg(short = 'o', long, value_name = "OUT.html", default_value = "report.html")]
    output: PathBuf,
    /// Where the rendered images go.
    #[arg(long, value_name = "DIR", default_value = "report-images")]
    images_out: PathBuf,
    /// Take images from DIR (DIR/<ImageName>) instead of rendering, where they exist.
    #[arg(long, value_name = "DIR")]
    images: Option<PathBuf>,
    /// The course corpus (with hwN/reference folders) to find references in; default: inferred
    /// from the scene paths (.../hwN/inputs/...).
    #[arg(long, value_name = "DIR")]
    scenes_root: Option<PathBuf>,
    /// Samples per pixel instead of each camera's own.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=65536))]
    spp: Option<u32>,
    /// Back-face culling for camera rays.
    #[arg(long)]
    cull_backfaces: bool,
}

#[derive(Args)]
struct BenchRaysArgs {
    /// A dump directory: mesh.ply and one <set>.bin per ray set.
    dump: PathBuf,
    /// Worker threads (default: one per core).
    #[arg(short = 'j', long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..=1024))]
    threads: Option<u16>,
    /// Repetitions of each ray set; the best time is reported.
    #[arg(long, value_name = "N", default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=1000))]
    reps: u32,
    /// Also trace every set in packets of eight consecutive rays, as the renderer traces camera
    /// and shadow rays (lines with "mode": "packet8", after each set's "single" line)
    #[arg(long)]
    packets: bool,
}

#[derive(Args)]
struct RenderArgs {
    /// Scene files (.json or .xml), directories (every .json and .xml file in it, in name order)
    /// or quoted globs ('dir/frame_*.json', in name order).
    #[arg(required = true, value_name = "SCENE")]
    scenes: Vec<PathBuf>,
    /// Directory the images are written to (created if missing). Only the file name of a camera's
    /// ImageName is used, so no scene writes outside it.
    #[arg(short, long, value_name = "DIR", default_value = ".")]
    output_dir: PathBuf,
    /// Worker threads, 1 to 1024 (default: one per core).
    #[arg(short = 'j', long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..=1024))]
    threads: Option<u16>,
    /// Also print scene statistics (objects, triangles, rays by kind).
    #[arg(long)]
    stats: bool,
    /// No progress bars and no per-image lines; errors and warnings are still shown.
    #[arg(short, long)]
    quiet: bool,
    /// Treat every warning (unknown keys, ignored features, suspicious values, NaN samples) as an
    /// error: the scene fails (exit status 1) and writes no image.
    #[arg(long)]
    strict: bool,
    /// Back-face culling for camera rays (never for shadow rays or inside dielectrics): faster on
    /// closed meshes; changes the image where open geometry is seen from behind.
    #[arg(long)]
    cull_backfaces: bool,
    /// How linear values become 8-bit levels after clamping to [0, 255]: `truncate` (drop the
    /// fraction; matches the course's reference images) or `round` (to nearest, as the assignment
    /// texts say).
    #[arg(long, value_enum, default_value_t = QuantizeArg::Truncate)]
    quantize: QuantizeArg,
    /// Samples per pixel, instead of each camera's NumSamples. One sample goes through the
    /// pixel centre; more are placed by the sampler.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=65536))]
    spp: Option<u32>,
    /// Sampling pattern for pixel, lens, time, light and glossy samples. The default, sobol
    /// (Owen-scrambled, shuffled Sobol), has the lowest error at equal sample counts of the six.
    #[arg(long, value_enum, default_value_t = SamplerArg::Sobol)]
    sampler: SamplerArg,
    /// Seed of every random choice; the same scene, seed and flags give the same bytes whatever
    /// the thread count.
    #[arg(long, value_name = "N", default_value_t = 0)]
    seed: u32,
    /// Pixel reconstruction filter: box (radius 0.5: a sample counts only in its own pixel),
    /// gaussian (sigma 0.5, radius 1.5), tent (radius 1) or mitchell (B = C = 1/3, radius 2).
    #[arg(long, value_enum, default_value_t = FilterArg::Box)]
    filter: FilterArg,
    /// Shape of the lens of cameras with an ApertureSize: square (edge ApertureSize, as the
    /// course describes) or disk (diameter ApertureSize).
    #[arg(long, value_enum, default_value_t = ApertureArg::Square)]
    aperture: ApertureArg,
    /// Also assemble the rendered images, in name order, into a video: MP4 when the name ends in
    /// .mp4 and ffmpeg is installed, else an animated PNG (.png/.apng) or a GIF (.gif).
    #[arg(long, value_name = "OUT", value_parser = video_path)]
    video: Option<PathBuf>,
    /// Frames per second of --video.
    #[arg(long, value_name = "N", default_value_t = 30, value_parser = clap::value_parser!(u32).range(1..=240))]
    fps: u32,
    /// Write one record per image (scene, camera, resolution, spp, parse/build/render seconds,
    /// rays, Mrays/s, peak memory; or the error) to FILE: JSON if it ends in .json, CSV if .csv.
    #[arg(long, value_name = "FILE", value_parser = report_path)]
    report: Option<PathBuf>,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum SamplerArg {
    Uniform,
    Random,
    Jittered,
    #[value(name = "n-rooks")]
    NRooks,
    #[value(name = "multi-jittered")]
    MultiJittered,
    Sobol,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum FilterArg {
    Box,
    Gaussian,
    Tent,
    Mitchell,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum ApertureArg {
    Square,
    Disk,
}

impl RenderArgs {
    fn render_options(&self) -> RenderOptions {
        let sampler = match self.sampler {
            SamplerArg::Uniform => SamplerKind::Uniform,
            SamplerArg::Random => SamplerKind::Random,
            SamplerArg::Jittered => SamplerKind::Jittered,
            SamplerArg::NRooks => SamplerKind::NRooks,
            SamplerArg::MultiJittered => SamplerKind::MultiJittered,
            SamplerArg::Sobol => SamplerKind::Sobol,
        };
        let name = match self.filter {
            FilterArg::Box => "box",
            FilterArg::Gaussian => "gaussian",
            FilterArg::Tent => "tent",
            FilterArg::Mitchell => "mitchell",
        };
        RenderOptions {
            integrator: Options { cull_backfaces: self.cull_backfaces },
            sampler,
            spp: self.spp,
            seed: self.seed,
            filter: Filter::by_name(name).unwrap_or_default(),
        }
    }
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum QuantizeArg {
    Truncate,
    Round,
}

#[derive(Args)]
struct CompareArgs {
    /// The image under test.
    a: PathBuf,
    /// The reference image.
    b: PathBuf,
    /// Write a difference heat map here (black: equal; blue: 8 levels; green, yellow, red: 64 or more).
    #[arg(long, value_name = "OUT.png")]
    diff: Option<PathBuf>,
    /// Exit with status 1 when the PSNR is below this many dB.
    #[arg(long, value_name = "DB")]
    min_psnr: Option<f64>,
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    std::panic::set_hook(Box::new(|info| {
        eprintln!("error: internal error in glint (a bug; please report it with the scene): {info}");
    }));
    let result = match cli.command {
        Command::Render(args) => render(&args),
        Command::Compare(args) => compare(&args),
        Command::BenchRays(args) => bench_rays(&args),
        Command::Video(args) => video(&args),
        Command::Report(args) => report(&args),
        Command::Convert(args) => convert(&args),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}

/// Expands directories into their scene files, in name order.
fn scene_files(inputs: &[PathBuf]) -> anyhow::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in inputs {
        if p.is_dir() {
            let mut files: Vec<PathBuf> = std::fs::read_dir(p)
                .with_context(|| format!("{}: cannot list the directory", p.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.is_file() && glint::scene::source::Format::from_extension(f).is_some())
                .collect();
            files.sort();
            if files.is_empty() {
                bail!("{}: the directory holds no .json or .xml scene files", p.display());
            }
            out.extend(files);
        } else if !p.exists() && p.file_name().is_some_and(|n| n.to_string_lossy().contains(['*', '?'])) {
            // A quoted glob such as 'frames/windmill_*.json': expanded here, in name order.
            let dir = p.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
            let pattern = p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
                .with_context(|| format!("{}: cannot list the directory", dir.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.file_name().is_some_and(|n| glob_match(&pattern, &n.to_string_lossy())))
                .collect();
            files.sort();
            if files.is_empty() {
                bail!("{}: no file matches", p.display());
            }
            out.extend(files);
        } else {
            out.push(p.clone());
        }
    }
    Ok(out)
}

/// `*` (any run of characters) and `?` (one character) against a file name.
fn glob_match(pattern: &str, name: &str) -> bool {
    let (p, n): (Vec<char>, Vec<char>) = (pattern.chars().collect(), name.chars().collect());
    // Classic two-pointer match with backtracking to the last `*`.
    let (mut i, mut j, mut star, mut mark) = (0, 0, None, 0);
    while j < n.len() {
        if i < p.len() && (p[i] == '?' || p[i] == n[j]) {
            i += 1;
            j += 1;
        } else if i < p.len() && p[i] == '*' {
            star = Some(i);
            mark = j;
            i += 1;
        } else if let Some(s) = star {
            i = s + 1;
            mark += 1;
            j = mark;
        } else {
            return false;
        }
    }
    p[i..].iter().all(|&c| c == '*')
}

fn render(args: &RenderArgs) -> anyhow::Result<ExitCode> {
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = args.threads {
        pool = pool.num_threads(usize::from(n));
    }
    let pool = pool.build().context("cannot start the thread pool")?;
    let files = scene_files(&args.scenes)?;
    std::fs::create_dir_all(&args.output_dir)
        .with_context(|| format!("{}: cannot create the output directory", args.output_dir.display()))?;
    let cache = GeometryCache::new();
    let ui = Ui::new(args.quiet, files.len());
    let started = Instant::now();
    let mut failed = 0;
    let records = std::sync::Mutex::new(Vec::<ImageRecord>::new());
    // Scenes are loaded and built one ahead on a second thread (its parallel parts join the same
    // pool), so the cores never wait between frames of an animation.
    std::thread::scope(|s| {
        let (tx, rx) = std::sync::mpsc::sync_channel::<Loaded>(1);
        let (pool, cache, files) = (&pool, &cache, &files);
        s.spawn(move || {
            for file in files {
                let loaded = pool.install(|| load_scene(file, cache));
                if tx.send(loaded).is_err() {
                    return;
                }
            }
        });
        // Images are encoded and written on a third thread, off the render's critical path.
        let (wtx, wrx) = std::sync::mpsc::sync_channel::<Vec<Finished>>(2);
        let ui = &ui;
        let records = &records;
        let writer = s.spawn(move || {
            let mut failed = 0;
            for scene in wrx {
                let mut ok = true;
                for f in scene {
                    let record = match write_png(&f.path, &f.image) {
                        Ok(()) => {
                            ui.result(&f.summary);
                            f.record
                        }
                        Err(e) => {
                            let message = error_chain(&e);
                            ui.println(&format!("error: {message}"));
                            ok = false;
                            ImageRecord::failed(&f.record.scene, f.record.image.as_deref(), message)
                        }
                    };
                    records.lock().unwrap_or_else(|p| p.into_inner()).push(record);
                }
                failed += usize::from(!ok);
            }
            failed
        });
        for loaded in rx {
            let file = loaded.file.clone();
            let r = catch_unwind(AssertUnwindSafe(|| pool.install(|| render_scene(loaded, args, ui, &wtx))));
            let r = r.unwrap_or_else(|_| Err(vec![format!("{}: stopped by the internal error above", file.display())]));
            if let Err(lines) = r {
                ui.errors(&lines);
                records.lock().unwrap_or_else(|p| p.into_inner()).push(ImageRecord::failed(
                    &file,
                    None,
                    lines.join("; "),
                ));
                failed += 1;
            }
            ui.scene_done();
        }
        drop(wtx);
        failed += writer.join().unwrap_or(1);
    });
    ui.finish();
    let mut records = records.into_inner().unwrap_or_else(|p| p.into_inner());
    // In scene order (the writer thread lags the renders); a scene's cameras keep their order.
    records.sort_by_key(|r| files.iter().position(|f| *f == r.scene));
    if let Some(report) = &args.report {
        glint::report::records::write_records(report, &records)?;
        eprintln!("report: {} record(s) written to {}", records.len(), report.display());
    }
    if let Some(video) = &args.video {
        let mut frames: Vec<PathBuf> =
            records.iter().filter(|r| r.error.is_none()).filter_map(|r| r.output.clone()).collect();
        glint::video::sort_frames(&mut frames);
        frames.dedup(); // two scenes may write the same ImageName
        if frames.is_empty() {
            eprintln!("error: no frame was rendered, so there is no video");
            return Ok(ExitCode::from(1));
        }
        let made = glint::video::assemble(&frames, video, args.fps)?;
        eprintln!("video: {} ({:.1} s in all)", made.summary(), started.elapsed().as_secs_f64());
    }
    if failed > 0 {
        if files.len() > 1 {
            eprintln!("error: {failed} of {} scene(s) failed", files.len());
        }
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}

/// The terminal side of a render run: an overall bar over the scenes, a bar per image, and
/// messages printed above them.
struct Ui {
    multi: MultiProgress,
    overall: ProgressBar,
    quiet: bool,
}

impl Ui {
    fn new(quiet: bool, scenes: usize) -> Ui {
        let target = if quiet { ProgressDrawTarget::hidden() } else { ProgressDrawTarget::stderr() };
        let multi = MultiProgress::with_draw_target(target);
        let overall = if scenes > 1 { multi.add(ProgressBar::new(scenes as u64)) } else { ProgressBar::hidden() };
        overall.set_style(
            ProgressStyle::with_template("scenes {pos}/{len} [{bar:30}] {elapsed_precise} eta {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        Ui { multi, overall, quiet }
    }

    fn image_bar(&self, name: &str, pixels: u64) -> ProgressBar {
        let bar = self.multi.add(ProgressBar::new(pixels));
        bar.set_style(
            ProgressStyle::with_template("{prefix} [{bar:30}] {percent:>3}% {elapsed_precise} eta {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        bar.set_prefix(name.to_string());
        bar
    }

    /// A warning or error line on stderr, above the bars.
    fn println(&self, line: &str) {
        self.multi.suspend(|| eprintln!("{line}"));
    }

    /// A result line on stdout, above the bars (a closed stdout is not an error).
    fn result(&self, line: &str) {
        if !self.quiet {
            self.multi.suspend(|| {
                let _ = writeln!(std::io::stdout(), "{line}");
            });
        }
    }

    /// Lines prefixed with `kind: `, at most [`MAX_SHOWN`] of them.
    fn report(&self, kind: &str, lines: &[String]) {
        for l in lines.iter().take(MAX_SHOWN) {
            self.println(&format!("{kind}: {l}"));
        }
        if lines.len() > MAX_SHOWN {
            self.println(&format!("{kind}: ... and {} more {kind}s", lines.len() - MAX_SHOWN));
        }
    }

    fn errors(&self, lines: &[String]) {
        self.report("error", lines);
    }

    fn warnings(&self, warnings: &[glint::Diagnostic]) {
        self.report("warning", &warnings.iter().map(ToString::to_string).collect::<Vec<_>>());
    }

    fn scene_done(&self) {
        self.overall.inc(1);
    }

    fn finish(&self) {
        self.overall.finish_and_clear();
    }
}

/// An error and its causes on one line.
fn error_chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        s += &format!(": {c}");
        cause = c.source();
    }
    s
}

/// The lines that say why `file` could not be rendered; each names the file.
fn error_lines(file: &Path, e: &glint::Error) -> Vec<String> {
    match e {
        glint::Error::Scene(diagnostics) => diagnostics.iter().map(ToString::to_string).collect(),
        glint::Error::Io { .. } => vec![e.to_string()],
        glint::Error::Image(e) => vec![error_chain(e)],
        glint::Error::Ply { path, context, cause } => {
            let at = load::locate(file, context).map(|loc| format!(":{loc}")).unwrap_or_default();
            vec![format!("{}{at}: {context}: {}: {cause}", file.display(), path.display())]
        }
        glint::Error::Render(message) => vec![format!("{}: {message}", file.display())],
    }
}

/// A scene read and built (or the lines saying why it could not be), the warnings found on the
/// way, and the time each stage took.
struct Loaded {
    file: PathBuf,
    warnings: Vec<glint::Diagnostic>,
    scene: Result<glint::scene::Scene, Vec<String>>,
    parse_s: f64,
    build_s: f64,
}

fn load_scene(file: &Path, cache: &GeometryCache) -> Loaded {
    let internal = |stage: &str| vec![format!("{}: {stage} stopped by the internal error above", file.display())];
    let t0 = Instant::now();
    let desc = catch_unwind(|| load::load_file(file));
    let parse_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let mut warnings = Vec::new();
    let scene = match desc {
        Err(_) => Err(internal("loading")),
        Ok(Err(e)) => Err(error_lines(file, &e)),
        Ok(Ok(mut desc)) => {
            warnings = std::mem::take(&mut desc.warnings);
            match check_memory(file, &desc) {
                Err(lines) => Err(lines),
                Ok(()) => match catch_unwind(AssertUnwindSafe(|| build(&desc, cache))) {
                    Err(_) => Err(internal("building")),
                    Ok(Err(e)) => Err(error_lines(file, &e)),
                    Ok(Ok((scene, more))) => {
                        // Build's warnings name a scene path; point them at their line too.
                        warnings.extend(more.into_iter().map(|mut w| {
                            if w.loc.is_none() && !w.path.is_empty() {
                                w.loc = load::locate(file, &w.path);
                            }
                            w
                        }));
                        Ok(scene)
                    }
                },
            }
        }
    };
    Loaded { file: file.to_path_buf(), warnings, scene, parse_s, build_s: t1.elapsed().as_secs_f64() }
}

/// Refuses cameras whose image buffers would take more than half of this machine's memory (the
/// loader already refuses more than [`load::MAX_FILM_BYTES`] anywhere).
fn check_memory(file: &Path, desc: &SceneDesc) -> Result<(), Vec<String>> {
    let Some(total) = physical_memory() else { return Ok(()) };
    let lines: Vec<String> = (desc.cameras.iter().enumerate())
        .filter(|(_, c)| load::film_bytes(c.width, c.height) > total / 2)
        .map(|(i, c)| {
            let path = format!("Cameras.Camera[{}].ImageResolution", i + 1);
            let at = load::locate(file, &path).map(|loc| format!(":{loc}")).unwrap_or_default();
            format!(
                "{}{at}: {path}: a {} x {} image needs {} of memory for its buffers, more than half of this machine's {}",
                file.display(),
                c.width,
                c.height,
                load::format_bytes(load::film_bytes(c.width, c.height)),
                load::format_bytes(total)
            )
        })
        .collect();
    if lines.is_empty() { Ok(()) } else { Err(lines) }
}

/// Physical memory in bytes, where the system says (Linux: `/proc/meminfo`).
fn physical_memory() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

/// A rendered image on its way to the disk, and the line to print once it is there.
struct Finished {
    path: PathBuf,
    image: glint::image::RgbImage,
    summary: String,
    record: ImageRecord,
}

/// Renders every camera of a scene and hands the images to the writer, all of them or none.
fn render_scene(
    loaded: Loaded,
    args: &RenderArgs,
    ui: &Ui,
    writer: &std::sync::mpsc::SyncSender<Vec<Finished>>,
) -> Result<(), Vec<String>> {
    let file = &loaded.file;
    let warnings = &loaded.warnings;
    let scene = if args.strict && !warnings.is_empty() {
        let mut lines: Vec<String> = warnings.iter().map(ToString::to_string).collect();
        lines.extend(loaded.scene.err().unwrap_or_default());
        lines.push(format!("{}: --strict: the warnings above are errors; no image written", file.display()));
        return Err(lines);
    } else {
        ui.warnings(warnings);
        loaded.scene?
    };
    if args.stats {
        ui.result(&format!(
            "{}: {} object(s) ({} in the top-level BVH), {} plane(s), {} triangle(s) placed, {} light(s), {} camera(s)",
            file.display(),
            scene.file_objects,
            scene.objects.len(),
            scene.planes.len(),
            scene.triangle_count,
            scene.lights.len(),
            scene.cameras.len()
        ));
    }
    let outputs = (scene.cameras.iter())
        .map(|cam| output_path(&args.output_dir, &cam.image_name).map_err(|e| vec![format!("{}: {e}", file.display())]))
        .collect::<Result<Vec<_>, _>>()?;
    let opts = args.render_options();
    let mut scene = scene;
    if let ApertureArg::Disk = args.aperture {
        for cam in &mut scene.cameras {
            cam.aperture = Aperture::Disk;
        }
    }
    let q = match args.quantize {
        QuantizeArg::Truncate => Quantize::Truncate,
        QuantizeArg::Round => Quantize::Round,
    };
    let mut images = Vec::with_capacity(outputs.len());
    for (ci, (cam, out)) in scene.cameras.iter().zip(outputs).enumerate() {
        let bar = ui.image_bar(&cam.image_name, cam.width as u64 * cam.height as u64);
        let t = Instant::now();
        let (film, stats) = glint::render::render_with(&scene, ci, &opts, &|n| bar.inc(n));
        let render_s = t.elapsed().as_secs_f64();
        bar.finish_and_clear();
        ui.multi.remove(&bar);
        if stats.bad_samples > 0 {
            let line = format!(
                "{}: {}: {} sample(s) were NaN or infinite and were set to black",
                file.display(),
                cam.image_name,
                stats.bad_samples
            );
            if args.strict {
                return Err(vec![line, format!("{}: --strict: no image written", file.display())]);
            }
            ui.println(&format!("warning: {line}"));
        }
        let mut summary = format!(
            "{}: {}x{}, parse {:.3} s, build {:.3} s, render {:.3} s, {:.1} Mrays/s",
            out.display(),
            cam.width,
            cam.height,
            loaded.parse_s,
            loaded.build_s,
            render_s,
            stats.total() as f64 / render_s.max(1e-9) / 1e6
        );
        if args.stats {
            summary += &format!("\n  rays: {} camera/secondary, {} shadow", stats.rays, stats.shadow_rays);
        }
        let measured = Measured {
            width: cam.width,
            height: cam.height,
            spp: args.spp.unwrap_or(cam.samples).max(1),
            timings: Timings { parse_s: loaded.parse_s, build_s: loaded.build_s, render_s },
            rays: stats.total(),
        };
        let record = ImageRecord::rendered(file, &cam.image_name, &out, measured);
        images.push(Finished { path: out, image: film.to_rgb8(q), summary, record });
    }
    writer.send(images).map_err(|_| vec![format!("{}: the image writer stopped", file.display())])
}

/// Where an image goes: only the file name of `ImageName` (as a .png) inside the output directory,
/// so no scene can write outside it. (The loader has already warned about dropped parts.)
fn output_path(dir: &Path, image_name: &str) -> anyhow::Result<PathBuf> {
    let name = output_file_name(image_name).map_err(|why| anyhow::anyhow!("ImageName \"{image_name}\" {why}"))?;
    Ok(dir.join(name.file_name))
}

fn compare(args: &CompareArgs) -> anyhow::Result<ExitCode> {
    let a = read_png(&args.a)?;
    let b = read_png(&args.b)?;
    let c = image::compare(&a, &b, 8)?;
    let _ = writeln!(std::io::stdout(), "{}", c.summary());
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

fn bench_rays(args: &BenchRaysArgs) -> anyhow::Result<ExitCode> {
    let threads = args.threads.map_or(0, usize::from);
    use glint::bench::Mode;
    let modes: &[Mode] = if args.packets { &[Mode::Single, Mode::Packet8] } else { &[Mode::Single] };
    let lines = glint::bench::run_dump(&args.dump, threads, args.reps as usize, modes)?;
    for line in lines {
        println!("{line}");
    }
    Ok(ExitCode::SUCCESS)
}

fn video(args: &VideoArgs) -> anyhow::Result<ExitCode> {
    let mut frames = Vec::new();
    for p in &args.frames {
        if p.is_dir() {
            let dir = std::fs::read_dir(p).with_context(|| format!("{}: cannot list the directory", p.display()))?;
            frames.extend(
                dir.filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|f| f.extension().is_some_and(|e| e.eq_ignore_ascii_case("png"))),
            );
        } else {
            frames.push(p.clone());
        }
    }
    glint::video::sort_frames(&mut frames);
    if frames.is_empty() {
        bail!("no PNG frames given");
    }
    let made = glint::video::assemble(&frames, &args.output, args.fps)?;
    println!("{}", made.summary());
    Ok(ExitCode::SUCCESS)
}

fn convert(args: &ConvertArgs) -> anyhow::Result<ExitCode> {
    match glint::scene::convert::convert_file(&args.input, &args.output) {
        Ok(notes) => {
            for n in &notes {
                eprintln!("warning: {n}");
            }
            println!("wrote {}", args.output.display());
            Ok(ExitCode::SUCCESS)
        }
        Err(e) => {
            for line in error_lines(&args.input, &e) {
                eprintln!("error: {line}");
            }
            Ok(ExitCode::from(1))
        }
    }
}

fn report(args: &ReportArgs) -> anyhow::Result<ExitCode> {
    use glint::report::{ReportOptions, build_report_with, collect::CollectOptions, collect::collect_entries};
    let scenes = scene_files(&args.scenes)?;
    let opts = CollectOptions {
        scenes_root: args.scenes_root.clone(),
        images_dir: args.images.clone(),
        out_dir: args.images_out.clone(),
        integrator: Options { cull_backfaces: args.cull_backfaces },
        spp: args.spp,
        quantize: Quantize::default(),
    };
    let entries = collect_entries(&scenes, &opts, &GeometryCache::new(), &mut |e| {
        eprintln!("{}: {}", e.image_name, e.error.as_deref().unwrap_or("ok"));
    });
    let page_opts = ReportOptions { title: None, scenes_root: args.scenes_root.clone() };
    let summary = build_report_with(&entries, &args.output, &page_opts)?;
    println!("{}", summary.table);
    println!("report: {}", args.output.display());
    Ok(ExitCode::from(u8::from(summary.failed > 0)))
}

#[cfg(test)]
mod tests {
    use super::glob_match;

    #[test]
    fn globs_match_names() {
        assert!(glob_match("windmill_*.json", "windmill_000.json"));
        assert!(glob_match("*", "a"));
        assert!(glob_match("a?c*", "abcdef"));
        assert!(!glob_match("windmill_*.json", "windmill_000.png"));
        assert!(!glob_match("a?c", "ac"));
        assert!(glob_match("*.json", ".json"));
    }
}
