//! The `glint` command line: renders scenes and compares images. It owns the terminal: progress
//! bars, warnings and errors go to stderr, results to stdout. Exit codes: 0 success, 1 a scene
//! could not be rendered (or images differ more than allowed), 2 bad command line.

use anyhow::{Context, bail};
use clap::{Args, Parser, Subcommand};
use glint::image::{self, read_png, write_png};
use glint::integrator::whitted::Options;
use glint::render::Quantize;
use glint::scene::desc::SceneDesc;
use glint::scene::{GeometryCache, build, load};
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

const EXIT_HELP: &str = "Exit status: 0 success, 1 a scene could not be rendered (or compare found the images too different), 2 bad command line.";

#[derive(Parser)]
#[command(name = "glint", version, about = "A fast ray tracer for the CENG795 scene format (JSON)", after_help = EXIT_HELP)]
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
}

#[derive(Args)]
struct RenderArgs {
    /// Scene files (.json) or directories; a directory renders every .json file in it, in name order.
    #[arg(required = true, value_name = "SCENE")]
    scenes: Vec<PathBuf>,
    /// Directory the images are written to (created if missing).
    #[arg(short, long, value_name = "DIR", default_value = ".")]
    output_dir: PathBuf,
    /// Worker threads (default: one per core).
    #[arg(short = 'j', long, value_name = "N")]
    threads: Option<usize>,
    /// Also print scene statistics (objects, triangles, rays by kind).
    #[arg(long)]
    stats: bool,
    /// No progress bars and no per-image lines; errors and warnings are still shown.
    #[arg(short, long)]
    quiet: bool,
    /// Back-face culling for camera rays (never for shadow rays or inside dielectrics): faster on
    /// closed meshes; changes the image where open geometry is seen from behind.
    #[arg(long)]
    cull_backfaces: bool,
    /// How linear values become 8-bit levels after clamping to [0, 255]: `truncate` (drop the
    /// fraction; matches the course's reference images) or `round` (to nearest, as the assignment
    /// texts say).
    #[arg(long, value_enum, default_value_t = QuantizeArg::Truncate)]
    quantize: QuantizeArg,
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
    let result = match cli.command {
        Command::Render(args) => render(&args),
        Command::Compare(args) => compare(&args),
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
                .filter(|f| f.extension().is_some_and(|e| e.eq_ignore_ascii_case("json")))
                .collect();
            files.sort();
            if files.is_empty() {
                bail!("{}: the directory holds no .json scene files", p.display());
            }
            out.extend(files);
        } else {
            out.push(p.clone());
        }
    }
    Ok(out)
}

fn render(args: &RenderArgs) -> anyhow::Result<ExitCode> {
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = args.threads {
        if n == 0 {
            eprintln!("error: --threads must be at least 1");
            return Ok(ExitCode::from(2));
        }
        pool = pool.num_threads(n);
    }
    let pool = pool.build().context("cannot start the thread pool")?;
    let files = scene_files(&args.scenes)?;
    std::fs::create_dir_all(&args.output_dir)
        .with_context(|| format!("{}: cannot create the output directory", args.output_dir.display()))?;
    let cache = GeometryCache::new();
    let ui = Ui::new(args.quiet, files.len());
    let mut failed = 0;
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
        let (wtx, wrx) = std::sync::mpsc::sync_channel::<Finished>(2);
        let ui = &ui;
        let writer = s.spawn(move || {
            let mut failed = 0;
            for f in wrx {
                match write_png(&f.path, &f.image) {
                    Ok(()) => ui.result(&f.summary),
                    Err(e) => {
                        ui.println(&format!("error: {e:#}"));
                        failed += 1;
                    }
                }
            }
            failed
        });
        for loaded in rx {
            let file = loaded.file.clone();
            if let Err(e) = pool.install(|| render_scene(loaded, args, ui, &wtx)) {
                ui.println(&format!("error: {}: {e:#}", file.display()));
                failed += 1;
            }
            ui.scene_done();
        }
        drop(wtx);
        failed += writer.join().unwrap_or(1);
    });
    ui.finish();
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

    /// A result line on stdout, above the bars.
    fn result(&self, line: &str) {
        if !self.quiet {
            self.multi.suspend(|| println!("{line}"));
        }
    }

    fn warn_all(&self, warnings: &[glint::Diagnostic]) {
        for w in warnings {
            self.println(&format!("warning: {w}"));
        }
    }

    fn scene_done(&self) {
        self.overall.inc(1);
    }

    fn finish(&self) {
        self.overall.finish_and_clear();
    }
}

/// A scene read and built (or the reason it could not be), with the time each stage took.
struct Loaded {
    file: PathBuf,
    scene: glint::Result<(SceneDesc, glint::scene::Scene, Vec<glint::Diagnostic>)>,
    parse_s: f64,
    build_s: f64,
}

fn load_scene(file: &Path, cache: &GeometryCache) -> Loaded {
    let t0 = Instant::now();
    let desc = load::load_file(file);
    let parse_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let scene = desc.and_then(|desc| build(&desc, cache).map(|(scene, warnings)| (desc, scene, warnings)));
    Loaded { file: file.to_path_buf(), scene, parse_s, build_s: t1.elapsed().as_secs_f64() }
}

/// A rendered image on its way to the disk, and the line to print once it is there.
struct Finished {
    path: PathBuf,
    image: glint::image::RgbImage,
    summary: String,
}

fn render_scene(
    loaded: Loaded,
    args: &RenderArgs,
    ui: &Ui,
    writer: &std::sync::mpsc::SyncSender<Finished>,
) -> anyhow::Result<()> {
    let (desc, scene, warnings) = loaded.scene?;
    ui.warn_all(&desc.warnings);
    ui.warn_all(&warnings);
    let file = &loaded.file;
    if args.stats {
        ui.result(&format!(
            "{}: {} object(s), {} plane(s), {} triangle(s) placed, {} light(s), {} camera(s)",
            file.display(),
            scene.objects.len(),
            scene.planes.len(),
            scene.triangle_count,
            scene.lights.len(),
            scene.cameras.len()
        ));
    }
    let opts = Options { cull_backfaces: args.cull_backfaces };
    let q = match args.quantize {
        QuantizeArg::Truncate => Quantize::Truncate,
        QuantizeArg::Round => Quantize::Round,
    };
    for (ci, cam) in scene.cameras.iter().enumerate() {
        let out = output_path(&args.output_dir, &cam.image_name, ui)?;
        let bar = ui.image_bar(&cam.image_name, cam.width as u64 * cam.height as u64);
        let t = Instant::now();
        let (film, stats) = glint::render::render(&scene, ci, &opts, &|n| bar.inc(n));
        let render_s = t.elapsed().as_secs_f64();
        bar.finish_and_clear();
        ui.multi.remove(&bar);
        if stats.bad_samples > 0 {
            ui.println(&format!(
                "warning: {}: {} sample(s) were NaN or infinite and were set to black",
                cam.image_name, stats.bad_samples
            ));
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
        let image = film.to_rgb8(q);
        writer.send(Finished { path: out, image, summary }).context("the image writer stopped")?;
    }
    Ok(())
}

/// Where an image goes: only the file name of `ImageName` is used, so no scene can write outside
/// the output directory.
fn output_path(dir: &Path, image_name: &str, ui: &Ui) -> anyhow::Result<PathBuf> {
    let name = Path::new(image_name)
        .file_name()
        .filter(|n| *n != "..")
        .with_context(|| format!("ImageName \"{image_name}\" has no file name"))?;
    if name != image_name {
        eprintln!(
            "warning: ImageName \"{image_name}\" has directory parts; writing {} in the output directory",
            name.to_string_lossy()
        );
    }
    let mut path = dir.join(name);
    if path.extension().is_none_or(|e| !e.eq_ignore_ascii_case("png")) {
        path.set_extension("png");
        ui.println(&format!("warning: ImageName \"{image_name}\" is not a .png; writing {}", path.display()));
    }
    Ok(path)
}

fn compare(args: &CompareArgs) -> anyhow::Result<ExitCode> {
    let a = read_png(&args.a)?;
    let b = read_png(&args.b)?;
    let c = image::compare(&a, &b, 8)?;
    println!("{}", c.summary());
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
