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
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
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
    let mut failed = 0;
    for file in &files {
        if let Err(e) = pool.install(|| render_one(file, args, &cache)) {
            eprintln!("error: {e:#}");
            failed += 1;
        }
    }
    if failed > 0 {
        if files.len() > 1 {
            eprintln!("error: {failed} of {} scene(s) failed", files.len());
        }
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}

fn warn_all(desc_warnings: &[glint::Diagnostic]) {
    for w in desc_warnings {
        eprintln!("warning: {w}");
    }
}

fn render_one(file: &Path, args: &RenderArgs, cache: &GeometryCache) -> anyhow::Result<()> {
    let t0 = Instant::now();
    let desc: SceneDesc = load::load_file(file)?;
    warn_all(&desc.warnings);
    let t1 = Instant::now();
    let (scene, warnings) = build(&desc, cache)?;
    warn_all(&warnings);
    let t2 = Instant::now();
    let (parse_s, build_s) = ((t1 - t0).as_secs_f64(), (t2 - t1).as_secs_f64());
    if args.stats && !args.quiet {
        eprintln!(
            "{}: {} object(s), {} plane(s), {} triangle(s) placed, {} light(s), {} camera(s)",
            file.display(),
            scene.objects.len(),
            scene.planes.len(),
            scene.triangle_count,
            scene.lights.len(),
            scene.cameras.len()
        );
    }
    for (ci, cam) in scene.cameras.iter().enumerate() {
        let out = output_path(&args.output_dir, &cam.image_name)?;
        let pixels = cam.width as u64 * cam.height as u64;
        let bar = if args.quiet {
            ProgressBar::hidden()
        } else {
            ProgressBar::with_draw_target(Some(pixels), ProgressDrawTarget::stderr())
        };
        bar.set_style(
            ProgressStyle::with_template("{prefix} [{bar:30}] {percent:>3}% {elapsed_precise} eta {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        bar.set_prefix(cam.image_name.clone());
        let t3 = Instant::now();
        let opts = Options { cull_backfaces: args.cull_backfaces };
        let (film, stats) = glint::render::render(&scene, ci, &opts, &|n| bar.inc(n));
        let render_s = t3.elapsed().as_secs_f64();
        bar.finish_and_clear();
        let q = match args.quantize {
            QuantizeArg::Truncate => Quantize::Truncate,
            QuantizeArg::Round => Quantize::Round,
        };
        write_png(&out, &film.to_rgb8(q))?;
        if stats.bad_samples > 0 {
            eprintln!(
                "warning: {}: {} sample(s) were NaN or infinite and were set to black",
                cam.image_name, stats.bad_samples
            );
        }
        if !args.quiet {
            println!(
                "{}: {}x{}, parse {:.3} s, build {:.3} s, render {:.3} s, {:.1} Mrays/s",
                out.display(),
                cam.width,
                cam.height,
                parse_s,
                build_s,
                render_s,
                stats.total() as f64 / render_s.max(1e-9) / 1e6
            );
            if args.stats {
                println!("  rays: {} camera/secondary, {} shadow", stats.rays, stats.shadow_rays);
            }
        }
    }
    Ok(())
}

/// Where an image goes: only the file name of `ImageName` is used, so no scene can write outside
/// the output directory.
fn output_path(dir: &Path, image_name: &str) -> anyhow::Result<PathBuf> {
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
        eprintln!("warning: ImageName \"{image_name}\" is not a .png; writing {}", path.display());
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
