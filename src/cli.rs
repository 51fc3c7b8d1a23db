//! The `glint` command line's arguments: every subcommand and flag, with the help text `--help`
//! prints, and how flags become the library's options.

use clap::{Args, Parser, Subcommand};
use glint::camera::Aperture;
use glint::develop::{DevelopOptions, Photographic, Tonemap};
use glint::integrator::path::MAX_SPLITTING;
use glint::integrator::{Integrator, Options, PathParams};
use glint::pipeline;
use glint::render::{Quantize, RenderOptions};
use glint::sampling::SamplerKind;
use glint::sampling::filter::Filter;
use glint::texture::Interpolation;
use std::path::PathBuf;

mod inspect;
pub use inspect::{CheckArgs, CompareArgs, ReportArgs};

pub const EXIT_HELP: &str = "Exit status: 0 success, 1 a scene could not be rendered (or compare found the images too different), 2 bad command line.";

#[derive(Parser)]
#[command(name = "glint", version, about = "A fast ray tracer for the CENG795 scene format (JSON or XML)", after_help = EXIT_HELP)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Render scene files: one image per camera, named by the camera's ImageName: a PNG, or the
    /// linear, unclamped film as OpenEXR, Radiance HDR or PFM when the name ends in .exr, .hdr, .pfm.
    #[command(after_help = EXIT_HELP)]
    Render(RenderArgs),
    /// Compare two images (PNG, EXR, HDR, PFM): PSNR over 8-bit RGB, the share of pixels that differ
    /// by more than 8 levels and the mean FLIP error (NVIDIA's perceptual difference, 0 for
    /// identical images), a float image developed as render develops a PNG; for two float
    /// images also the relative RMSE in linear space, the ratio of mean luminances and the PSNR of
    /// 8x8- and 16x16-pixel block averages (for sampled renders: agreement in expectation).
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
    /// Write scenes for another renderer (Mitsuba 3): for each scene DIR/<scene stem>/scene.xml
    /// (scene_K.xml for its camera K >= 1) and its meshes as binary PLY files in world space, so
    /// that the same scene can be rendered in a trusted renderer and the images compared. What
    /// the other renderer cannot express is named in a warning.
    #[command(after_help = EXIT_HELP)]
    Export(ExportArgs),
    /// Render scenes (or take already rendered images) and write one HTML page comparing each
    /// image with the course reference: ours | reference | difference, PSNR, times, features.
    #[command(after_help = EXIT_HELP)]
    Report(ReportArgs),
    /// Develop a linear image (EXR, HDR, PFM) into a PNG with a tone map, as render does for a
    /// camera's Tonemap entry: by default the photographic operator with the course's settings.
    #[command(after_help = EXIT_HELP)]
    Tonemap(TonemapArgs),
    /// Check a student's images against the course reference and glint's render: for each
    /// camera, their image of the same name in --theirs DIR, PSNR and FLIP, and what explains the
    /// difference: the objects, materials, lit or shadowed parts, mirror or glass views and the
    /// background that hold most of the error, and patterns (speckles / shadow acne, a global
    /// tone curve or gamma, rounding, a sub-pixel shift, a flipped image, a missing object).
    /// Per camera it renders glint's image and its AOVs (one ray per pixel), and where a pattern
    /// is suspected glint's image again with pixel centres moved, or without one object; a
    /// progress bar on stderr names each render.
    #[command(after_help = EXIT_HELP)]
    Check(CheckArgs),
}

/// Tone-map operators `glint tonemap` offers.
#[derive(Clone, Copy, PartialEq, Eq, Debug, clap::ValueEnum)]
pub enum Tmo {
    /// Reinhard's global operator with key, burn, saturation and gamma (the course's TMO Photographic).
    Photographic,
    /// Hable's filmic curve on the same key-scaled luminance, normalised by the burn's white point
    /// (the 2025 course's TMO Filmic).
    Filmic,
    /// Narkowicz's ACES fit, used as Filmic is (the 2025 course's TMO ACES).
    Aces,
    /// No tone map: values are 8-bit levels, clamped to [0, 255] (as render writes HW1-HW3 PNGs).
    Clamp,
}

fn positive(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v > 0.0 && v.is_finite() => Ok(v),
        _ => Err(format!("{s}: expected a positive number")),
    }
}

fn percentage(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if (0.0..=100.0).contains(&v) => Ok(v),
        _ => Err(format!("{s}: expected a percentage from 0 to 100")),
    }
}

fn png_path(s: &str) -> Result<PathBuf, String> {
    let p = PathBuf::from(s);
    if p.extension().is_some_and(|e| e.eq_ignore_ascii_case("png")) {
        Ok(p)
    } else {
        Err(format!("{s}: the output must be a .png"))
    }
}

#[derive(Args)]
pub struct TonemapArgs {
    /// The linear image to read (.exr, .hdr or .pfm; a PNG is read as linear levels).
    #[arg(value_name = "IN")]
    pub input: PathBuf,
    /// The PNG to write.
    #[arg(short, long, value_name = "OUT.png", value_parser = png_path)]
    pub output: PathBuf,
    /// The operator.
    #[arg(long, value_enum, default_value_t = Tmo::Photographic)]
    pub tmo: Tmo,
    /// The key: the display value the image's log-average luminance is mapped to.
    #[arg(long, value_name = "K", default_value_t = 0.18, value_parser = positive)]
    pub key: f32,
    /// The percentage of the brightest pixels that burn out to white (0: Reinhard's simple operator).
    #[arg(long, value_name = "B", default_value_t = 1.0, value_parser = percentage)]
    pub burn: f32,
    /// The saturation exponent of each channel's ratio to the luminance.
    #[arg(long, value_name = "S", default_value_t = 1.0)]
    pub saturation: f32,
    /// The display gamma (a plain power, 1/G).
    #[arg(long, value_name = "G", default_value_t = 2.2, value_parser = positive)]
    pub gamma: f32,
    /// Round to the nearest level instead of truncating (the course's references truncate).
    #[arg(long)]
    pub round: bool,
}

impl TonemapArgs {
    /// The key, burn, saturation and gamma every global operator takes.
    fn parameters(&self) -> Photographic {
        Photographic { key: self.key, burn: self.burn, saturation: self.saturation, gamma: self.gamma }
    }

    pub fn develop_options(&self) -> DevelopOptions {
        let tonemap = match self.tmo {
            Tmo::Clamp => Tonemap::Clamp,
            Tmo::Photographic => Tonemap::Photographic(self.parameters()),
            Tmo::Filmic => Tonemap::Filmic(self.parameters()),
            Tmo::Aces => Tonemap::Aces(self.parameters()),
        };
        let quantize = if self.round { Quantize::Round } else { Quantize::Truncate };
        DevelopOptions { tonemap, quantize }
    }
}

/// A video name glint can write, checked before anything renders.
pub fn video_path(s: &str) -> Result<PathBuf, String> {
    let p = PathBuf::from(s);
    glint::video::format_of(&p).map(|_| p).map_err(|e| e.to_string())
}

/// A records file name glint can write, checked before anything renders.
pub fn report_path(s: &str) -> Result<PathBuf, String> {
    let p = PathBuf::from(s);
    glint::report::RecordFormat::from_path(&p)
        .map(|_| p)
        .ok_or_else(|| format!("{s}: the name must end in .json or .csv"))
}

#[derive(Args)]
pub struct VideoArgs {
    /// Frame images, or directories of them.
    #[arg(required = true, value_name = "FRAMES")]
    pub frames: Vec<PathBuf>,
    /// The video to write: .mp4 (needs ffmpeg; otherwise an animated PNG is written next to it),
    /// .png/.apng (animated PNG) or .gif.
    #[arg(short, long, value_name = "OUT", value_parser = video_path)]
    pub output: PathBuf,
    /// Frames per second.
    #[arg(long, value_name = "N", default_value_t = 30, value_parser = clap::value_parser!(u32).range(1..=240))]
    pub fps: u32,
}

#[derive(Args)]
pub struct ConvertArgs {
    /// The scene to read (.json or .xml).
    #[arg(value_name = "IN")]
    pub input: PathBuf,
    /// The scene to write: .json or .xml.
    #[arg(short, long, value_name = "OUT")]
    pub output: PathBuf,
}

/// Renderers `glint export` writes for.
#[derive(Clone, Copy, PartialEq, Eq, Debug, clap::ValueEnum)]
pub enum ExportTarget {
    /// Mitsuba 3's XML scene format (render with `mitsuba -D spp=N DIR/<scene>/scene.xml`).
    Mitsuba,
}

#[derive(Args)]
pub struct ExportArgs {
    /// Scene files (.json or .xml), directories of them, or quoted patterns.
    #[arg(required = true, value_name = "SCENE")]
    pub scenes: Vec<PathBuf>,
    /// The renderer to write for.
    #[arg(long, value_enum, value_name = "RENDERER")]
    pub to: ExportTarget,
    /// The directory to write into: one subdirectory per scene, named by its file stem
    /// (created when missing; files already there are replaced).
    #[arg(short, long, value_name = "DIR")]
    pub output: PathBuf,
    /// Treat every warning (of loading, or of what the export cannot express) as an error: that
    /// scene is not written.
    #[arg(long)]
    pub strict: bool,
}

#[derive(Args)]
pub struct BenchRaysArgs {
    /// A dump directory: mesh.ply and one <set>.bin per ray set.
    pub dump: PathBuf,
    /// Worker threads (default: one per core).
    #[arg(short = 'j', long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
    /// Repetitions of each ray set; the best time is reported.
    #[arg(long, value_name = "N", default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub reps: u32,
    /// Also trace every set in packets of eight consecutive rays, as the renderer traces camera
    /// and shadow rays (lines with "mode": "packet8", after each set's "single" line)
    #[arg(long)]
    pub packets: bool,
}

#[derive(Args)]
pub struct RenderArgs {
    /// Scene files (.json or .xml), directories (every .json and .xml file in it, in name order)
    /// or quoted globs ('dir/frame_*.json', 'frame_00[0-4].json', in name order).
    #[arg(required = true, value_name = "SCENE")]
    pub scenes: Vec<PathBuf>,
    /// Directory the images are written to (created if missing). Only the file name of a camera's
    /// ImageName is used, so no scene writes outside it.
    #[arg(short, long, value_name = "DIR", default_value = ".")]
    pub output_dir: PathBuf,
    /// Worker threads, 1 to 1024 (default: one per core).
    #[arg(short = 'j', long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
    /// Also print scene statistics (objects, triangles, rays by kind).
    #[arg(long)]
    pub stats: bool,
    /// No progress bars and no per-image lines; errors and warnings are still shown.
    #[arg(short, long)]
    pub quiet: bool,
    #[command(flatten)]
    pub flags: RenderFlags,
    /// Also assemble the rendered images, in name order, into a video: MP4 when the name ends in
    /// .mp4 and ffmpeg is installed, else an animated PNG (.png/.apng) or a GIF (.gif).
    #[arg(long, value_name = "OUT", value_parser = video_path)]
    pub video: Option<PathBuf>,
    /// Frames per second of --video.
    #[arg(long, value_name = "N", default_value_t = 30, value_parser = clap::value_parser!(u32).range(1..=240))]
    pub fps: u32,
    /// Write one record per image (scene, camera, resolution, spp, parse/build/render seconds,
    /// rays, Mrays/s, peak memory; or the error) to FILE: JSON if it ends in .json, CSV if .csv.
    #[arg(long, value_name = "FILE", value_parser = report_path)]
    pub report: Option<PathBuf>,
    /// Stop each image after about this many seconds of rendering, with the samples done so far:
    /// images render in passes of 1, 1, 2, 4, ... samples per pixel, and a pass that would not
    /// fit in the time left is not started, so every pixel has the same count (the summary line
    /// says how many). Without it, Ctrl-C still stops after the current pass and writes what
    /// is done as NAME.interrupted-Nspp.EXT.
    #[arg(long, value_name = "SECONDS", value_parser = seconds)]
    pub time_limit: Option<f64>,
    /// Also write auxiliary outputs of every camera, comma-separated: normal, depth, albedo, uv,
    /// object, material, path, visibility (one per light), or all. One OpenEXR file per AOV
    /// (NAME.normal.exr: the values as they are; ids as numbers, -1 for none) and a PNG view
    /// beside it (NAME.normal.png), from one ray through each pixel's centre.
    #[arg(long, value_name = "LIST", value_delimiter = ',', value_parser = aov_name)]
    pub aov: Vec<AovArg>,
}

/// One `--aov` word: an AOV, or `all`.
#[derive(Clone, Copy, Debug)]
pub enum AovArg {
    One(glint::aov::Aov),
    All,
}

fn aov_name(s: &str) -> Result<AovArg, String> {
    if s == "all" {
        return Ok(AovArg::All);
    }
    glint::aov::Aov::by_name(s).map(AovArg::One).ok_or_else(|| {
        let names: Vec<&str> = glint::aov::Aov::ALL.iter().map(|a| a.name()).collect();
        format!("unknown AOV \"{s}\"; accepted: {}, all", names.join(", "))
    })
}

impl RenderArgs {
    /// The AOVs asked for, each once, in the order of [`glint::aov::Aov::ALL`].
    pub fn aovs(&self) -> Vec<glint::aov::Aov> {
        let all = self.aov.iter().any(|a| matches!(a, AovArg::All));
        glint::aov::Aov::ALL
            .into_iter()
            .filter(|a| all || self.aov.iter().any(|b| matches!(b, AovArg::One(x) if x == a)))
            .collect()
    }
}

/// A positive, finite number of seconds.
fn seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("expected a positive number of seconds, found \"{s}\"")),
    }
}

/// The flags that decide what a scene's images look like, shared by `render` and `report`.
#[derive(Args)]
pub struct RenderFlags {
    /// Treat every warning (unknown keys, ignored features, suspicious values, NaN samples) as an
    /// error: the scene fails (exit status 1) and writes no image.
    #[arg(long)]
    pub strict: bool,
    /// Back-face culling for camera rays (never for shadow rays or inside dielectrics): faster on
    /// closed meshes; changes the image where open geometry is seen from behind.
    #[arg(long)]
    pub cull_backfaces: bool,
    /// How linear values become 8-bit levels after clamping to [0, 255]: `truncate` (drop the
    /// fraction; matches the course's reference images) or `round` (to nearest, as the assignment
    /// texts say).
    #[arg(long, value_enum, default_value_t = QuantizeArg::Truncate)]
    pub quantize: QuantizeArg,
    /// Samples per pixel, instead of each camera's NumSamples. One sample goes through the
    /// pixel centre; more are placed by the sampler.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=65536))]
    pub spp: Option<u32>,
    /// Sampling pattern for pixel, lens, time, light and glossy samples. The default, sobol
    /// (Owen-scrambled, shuffled Sobol), has the lowest error at equal sample counts of the six.
    #[arg(long, value_enum, default_value_t = SamplerArg::Sobol)]
    pub sampler: SamplerArg,
    /// Seed of every random choice; the same scene, seed and flags give the same bytes whatever
    /// the thread count.
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub seed: u32,
    /// Pixel reconstruction filter: box (radius 0.5: a sample counts only in its own pixel),
    /// gaussian (sigma 0.5, radius 1.5), tent (radius 1) or mitchell (B = C = 1/3, radius 2).
    #[arg(long, value_enum, default_value_t = FilterArg::Box)]
    pub filter: FilterArg,
    /// What each pixel shows, for every camera instead of each camera's own renderer: whitted
    /// (the course's recursive ray tracing; the default), path (the path tracer of HW6), or a
    /// debug view of the first surface each camera ray meets: normal (shading normal as RGB),
    /// albedo (diffuse reflectance), ao (ambient occlusion within a tenth of the scene's size),
    /// depth (white near to black a scene diagonal away), uv (texture coordinates as red and
    /// green) or objects (a colour per object of the scene file).
    #[arg(long, value_enum, value_name = "NAME")]
    pub integrator: Option<IntegratorArg>,
    /// The renderer of every camera, as the course's Renderer names it: whitted or path (the
    /// same as --integrator whitted|path). A path-traced camera keeps its own RendererParams;
    /// others get NextEventEstimation ImportanceSampling RussianRoulette MIS.
    #[arg(long, value_enum, value_name = "NAME", conflicts_with = "integrator")]
    pub renderer: Option<RendererArg>,
    /// The path tracer's options for every path-traced camera, as the course's RendererParams:
    /// any of NextEventEstimation, ImportanceSampling, RussianRoulette, MIS_BALANCE, MIS (the power
    /// heuristic), SampleOneLight (NEE samples one light per vertex, chosen uniformly, as Mitsuba
    /// 3 does, instead of every light: cheaper samples but noisier ones; sampling every light
    /// gave the lower error at equal time on the course scenes measured, BENCH.md), and
    /// SplittingFactor=N, MinRecursionDepth=N; "" is the course's default (uniform sampling, no
    /// NEE, no Russian roulette).
    #[arg(long, value_name = "WORDS", value_parser = path_params)]
    pub renderer_params: Option<PathParams>,
    /// Shape of the lens of cameras with an ApertureSize: square (edge ApertureSize, as the
    /// course describes) or disk (diameter ApertureSize).
    #[arg(long, value_enum, default_value_t = ApertureArg::Square)]
    pub aperture: ApertureArg,
    /// Firefly clamp: a camera sample brighter than MAX in some channel (the scene's radiance
    /// units: 0-255 for the course's LDR scenes) is scaled down to MAX, keeping its hue. Biased
    /// (darker where light is concentrated) but far less speckled; off by default. The course's
    /// `_clamping` path-tracing scenes ask for one; their file syntax was not seen.
    #[arg(long, value_name = "MAX", value_parser = positive)]
    pub clamp: Option<f32>,
    /// The interpolation of every image texture instead of each texture map's own: nearest,
    /// bilinear or trilinear (mipmapped; for seeing what a map's filter does; some course
    /// references were made with another filter than their file names).
    #[arg(long, value_enum, value_name = "NAME")]
    pub texture_filter: Option<TextureFilterArg>,
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum TextureFilterArg {
    Nearest,
    Bilinear,
    Trilinear,
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum SamplerArg {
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
pub enum FilterArg {
    Box,
    Gaussian,
    Tent,
    Mitchell,
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum IntegratorArg {
    Whitted,
    Path,
    Normal,
    Albedo,
    Ao,
    Depth,
    Uv,
    Objects,
}

impl IntegratorArg {
    pub fn integrator(self) -> Integrator {
        match self {
            IntegratorArg::Whitted => Integrator::Whitted,
            IntegratorArg::Path => Integrator::Path(PathParams::RECOMMENDED),
            IntegratorArg::Normal => Integrator::Normal,
            IntegratorArg::Albedo => Integrator::Albedo,
            IntegratorArg::Ao => Integrator::AmbientOcclusion,
            IntegratorArg::Depth => Integrator::Depth,
            IntegratorArg::Uv => Integrator::Uv,
            IntegratorArg::Objects => Integrator::Objects,
        }
    }
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum RendererArg {
    Whitted,
    Path,
}

/// `--renderer-params`: the course's words, plus `SplittingFactor=N` and `MinRecursionDepth=N`.
fn path_params(s: &str) -> Result<PathParams, String> {
    let mut p = PathParams::default();
    let unknown = p.parse_flags(s);
    for word in unknown {
        let (key, value) = word.split_once('=').ok_or_else(|| unknown_word(&word))?;
        let n: u32 = value.parse().map_err(|_| format!("{key}={value}: expected a whole number"))?;
        match key.to_ascii_lowercase().as_str() {
            "splittingfactor" if (1..=MAX_SPLITTING).contains(&n) => p.splitting = n,
            "splittingfactor" => return Err(format!("SplittingFactor must be 1 to {MAX_SPLITTING}, found {n}")),
            "minrecursiondepth" => p.min_depth = n,
            _ => return Err(unknown_word(&word)),
        }
    }
    Ok(p)
}

fn unknown_word(word: &str) -> String {
    format!(
        "unknown word \"{word}\"; accepted: {}, SplittingFactor=N, MinRecursionDepth=N",
        glint::integrator::path::PARAM_WORDS.join(", ")
    )
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum ApertureArg {
    Square,
    Disk,
}

impl RenderFlags {
    pub fn pipeline_options(&self) -> pipeline::Options {
        let quantize = match self.quantize {
            QuantizeArg::Truncate => Quantize::Truncate,
            QuantizeArg::Round => Quantize::Round,
        };
        let aperture = match self.aperture {
            ApertureArg::Square => None,
            ApertureArg::Disk => Some(Aperture::Disk),
        };
        let develop = DevelopOptions { quantize, ..Default::default() };
        pipeline::Options {
            render: self.render_options(),
            aperture,
            texture_filter: self.texture_filter.map(|f| match f {
                TextureFilterArg::Nearest => Interpolation::Nearest,
                TextureFilterArg::Bilinear => Interpolation::Bilinear,
                TextureFilterArg::Trilinear => Interpolation::Trilinear,
            }),
            develop,
            strict: self.strict,
            budget: Default::default(),
            object_ids: false,
        }
    }

    pub fn render_options(&self) -> RenderOptions {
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
            trace: Options { cull_backfaces: self.cull_backfaces, clamp: self.clamp, ..Default::default() },
            integrator: match self.renderer {
                Some(RendererArg::Whitted) => Some(Integrator::Whitted),
                Some(RendererArg::Path) => Some(Integrator::Path(PathParams::RECOMMENDED)),
                None => self.integrator.map(IntegratorArg::integrator),
            },
            path_params: self.renderer_params,
            sampler,
            spp: self.spp,
            seed: self.seed,
            filter: Filter::by_name(name).unwrap_or_default(),
        }
    }
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum QuantizeArg {
    Truncate,
    Round,
}
