//! The whole way from a scene file to images, as one API for every caller (the `glint` binary's
//! `render` and `report`, the tests, later the Python package): **load** (read and check the
//! file) -> **build** (meshes, BVHs, lights) -> **render** (one camera into a linear film) ->
//! **develop** (the film as 8-bit pixels).
//!
//! Every stage reports its problems as located [`Diagnostic`]s (file, line, column, scene
//! path), including those found after loading (a PLY file that cannot be read, a build warning):
//! they are pointed at the place in the scene that caused them here, once, from the tree read
//! the first time one needs it. Every stage is timed. With [`Options::strict`], warnings are
//! errors and the stage that found them fails. Panics inside a stage (bugs) are caught and
//! reported as a failure of that scene, so that a batch goes on.

mod outputs;

pub use outputs::{Outputs, output_path};

use crate::aov::{AovFrame, ObjectTable, tag_objects};
use crate::camera::Aperture;
use crate::develop::{DevelopOptions, develop};
use crate::error::{Diagnostic, Error};
use crate::image::RgbImage;
use crate::integrator::RayStats;
use crate::region::Region;
use crate::render::{Budget, Film, Progressive, RenderOptions, Stopped, render_budgeted, render_region};
use crate::scene::desc::{SceneDesc, TextureSource};
use crate::scene::load::{self, film_bytes, format_bytes};
use crate::scene::tree::{Node, SourceLoc};
use crate::scene::{GeometryCache, Scene, build};
use crate::texture::Interpolation;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::Instant;

/// Everything about a run that is not in the scene files.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Options {
    pub render: RenderOptions,
    /// The lens shape of every thin-lens camera instead of the course's square.
    pub aperture: Option<Aperture>,
    /// The interpolation of every image texture instead of each texture map's own.
    pub texture_filter: Option<Interpolation>,
    /// How films become 8-bit images (tone map, quantization).
    pub develop: DevelopOptions,
    /// Warnings are errors: the stage that finds one fails and no image is made.
    pub strict: bool,
    /// When each image may stop before all its samples (`--time-limit`, Ctrl-C).
    pub budget: Budget,
    /// Give every object of the file a material of its own before building, so that hits name
    /// their object ([`crate::aov::tag_objects`]; the images are unchanged): for the object-id
    /// AOVs and `glint check`. The `objects` integrator implies it.
    pub object_ids: bool,
}

impl Options {
    /// Whether scenes are built with object ids.
    pub fn wants_object_ids(&self) -> bool {
        self.object_ids || self.render.integrator == Some(crate::integrator::Integrator::Objects)
    }
}

/// Why a scene (or one of its images) could not be made: the errors, and the warnings found
/// before them.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    pub file: PathBuf,
    pub errors: Vec<Diagnostic>,
    pub warnings: Vec<Diagnostic>,
}

impl Failure {
    fn new(file: &Path, errors: Vec<Diagnostic>, warnings: Vec<Diagnostic>) -> Failure {
        Failure { file: file.to_path_buf(), errors, warnings }
    }

    /// The errors on one line, `; `-separated (for records and report pages).
    pub fn summary(&self) -> String {
        self.errors
            .iter()
            .map(|d| d.to_string().replace("\n  = ", " (") + if d.help.is_some() { ")" } else { "" })
            .collect::<Vec<_>>()
            .join("; ")
    }
}

/// Finds where a scene path is in the scene file, reading the file's tree once, on first use.
#[derive(Debug)]
pub struct Locator {
    file: PathBuf,
    tree: OnceLock<Option<Node>>,
}

impl Locator {
    pub fn new(file: &Path) -> Locator {
        Locator { file: file.to_path_buf(), tree: OnceLock::new() }
    }

    /// The line and column of `path` (`Objects.Mesh[2].Faces._plyFile`), when it is there.
    pub fn locate(&self, path: &str) -> Option<SourceLoc> {
        let tree = self.tree.get_or_init(|| load::read_tree(&self.file)).as_ref()?;
        load::locate_in(tree, path)
    }

    /// A diagnostic for `path` at its place in the file.
    pub fn diagnostic(&self, path: &str, message: impl Into<String>) -> Diagnostic {
        Diagnostic::new(&self.file, self.locate(path), path, message)
    }

    /// The located diagnostics that say why a stage failed with `e`.
    pub fn diagnostics(&self, e: &Error) -> Vec<Diagnostic> {
        match e {
            Error::Scene(diagnostics) => diagnostics.clone(),
            Error::Ply { path, context, cause } => {
                vec![self.diagnostic(context, format!("{}: {cause}", path.display()))]
            }
            Error::Io { .. } | Error::Image(_) => vec![Diagnostic::new(&self.file, None, "", error_chain(e))],
            Error::Render(message) => vec![Diagnostic::new(&self.file, None, "", message.clone())],
        }
    }

    /// `d` pointed at its line, when it names a scene path but no place yet.
    pub fn place(&self, mut d: Diagnostic) -> Diagnostic {
        if d.loc.is_none() && !d.path.is_empty() {
            d.loc = self.locate(&d.path);
        }
        d
    }
}

/// An error and its causes on one line (`a: b: c`; a cause already in the text is not repeated).
pub fn error_chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let c_text = c.to_string();
        if !s.contains(&c_text) {
            s += &format!(": {c_text}");
        }
        cause = c.source();
    }
    s
}

/// A scene file read and checked.
#[derive(Debug)]
pub struct Loaded {
    pub desc: SceneDesc,
    /// The objects by id, when [`Options::object_ids`] tagged them.
    pub objects: Option<ObjectTable>,
    pub warnings: Vec<Diagnostic>,
    pub locator: Locator,
    pub parse_s: f64,
}

/// A scene built and ready to render.
pub struct Prepared {
    pub file: PathBuf,
    pub scene: Scene,
    /// The objects by id, when [`Options::object_ids`] tagged them.
    pub objects: Option<ObjectTable>,
    /// Every warning of loading and building, located.
    pub warnings: Vec<Diagnostic>,
    pub locator: Locator,
    pub parse_s: f64,
    pub build_s: f64,
}

/// One camera rendered.
pub struct Rendered {
    pub camera: usize,
    pub film: Film,
    pub stats: RayStats,
    pub render_s: f64,
    /// Problems of this image (samples that came out NaN and were zeroed).
    pub warnings: Vec<Diagnostic>,
    /// Samples per pixel rendered, of those asked, and why the render stopped early if it did
    /// (see [`Options::budget`]).
    pub samples: u32,
    pub asked: u32,
    pub stopped: Option<Stopped>,
}

fn internal(file: &Path, stage: &str) -> Diagnostic {
    Diagnostic::new(
        file,
        None,
        "",
        format!("{stage} stopped by an internal error in glint (a bug; please report it with the scene)"),
    )
}

fn strict_failure(file: &Path, warnings: Vec<Diagnostic>) -> Failure {
    let mut errors = warnings;
    errors.push(Diagnostic::new(file, None, "", "--strict: the warnings above are errors; no image written"));
    Failure::new(file, errors, Vec::new())
}

/// Reads and checks a scene file.
pub fn load(file: &Path, opts: &Options) -> Result<Loaded, Failure> {
    let t = Instant::now();
    let locator = Locator::new(file);
    let mut desc = match catch_unwind(|| load::load_file(file)) {
        Err(_) => return Err(Failure::new(file, vec![internal(file, "loading")], Vec::new())),
        Ok(Err(e)) => return Err(Failure::new(file, locator.diagnostics(&e), Vec::new())),
        Ok(Ok(desc)) => desc,
    };
    let warnings = std::mem::take(&mut desc.warnings);
    if opts.strict && !warnings.is_empty() {
        return Err(strict_failure(file, warnings));
    }
    if let Err(e) = check_memory(&desc, &locator, memory_limit()) {
        return Err(Failure::new(file, vec![e], warnings));
    }
    let objects = opts.wants_object_ids().then(|| tag_objects(&mut desc));
    Ok(Loaded { desc, objects, warnings, locator, parse_s: t.elapsed().as_secs_f64() })
}

/// Builds a loaded scene (reading its PLY files through `cache`).
pub fn build_scene(loaded: Loaded, cache: &GeometryCache, opts: &Options) -> Result<Prepared, Failure> {
    let Loaded { mut desc, objects, mut warnings, locator, parse_s } = loaded;
    if let Some(filter) = opts.texture_filter {
        for t in &mut desc.textures {
            if let TextureSource::Image { interpolation, .. } = &mut t.source {
                *interpolation = filter;
            }
        }
    }
    let file = desc.file.clone();
    let t = Instant::now();
    let mut scene = match catch_unwind(AssertUnwindSafe(|| build(&desc, cache))) {
        Err(_) => return Err(Failure::new(&file, vec![internal(&file, "building")], warnings)),
        Ok(Err(e)) => return Err(Failure::new(&file, locator.diagnostics(&e), warnings)),
        Ok(Ok((scene, more))) => {
            warnings.extend(more.into_iter().map(|w| locator.place(w)));
            scene
        }
    };
    if opts.strict && !warnings.is_empty() {
        return Err(strict_failure(&file, warnings));
    }
    if let Some(aperture) = opts.aperture {
        for cam in &mut scene.cameras {
            cam.aperture = aperture;
        }
    }
    Ok(Prepared { file, scene, objects, warnings, locator, parse_s, build_s: t.elapsed().as_secs_f64() })
}

/// Loads and builds a scene file.
pub fn prepare(file: &Path, cache: &GeometryCache, opts: &Options) -> Result<Prepared, Failure> {
    build_scene(load(file, opts)?, cache, opts)
}

/// Renders camera `camera` of a prepared scene; `progress(pixels)` is called as tiles finish.
pub fn render_camera(
    p: &Prepared,
    camera: usize,
    opts: &Options,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Rendered, Failure> {
    let t = Instant::now();
    let rendered =
        catch_unwind(AssertUnwindSafe(|| render_budgeted(&p.scene, camera, &opts.render, &opts.budget, progress)));
    let Ok(progressive) = rendered else {
        return Err(Failure::new(&p.file, vec![internal(&p.file, "rendering")], Vec::new()));
    };
    finish(p, camera, opts, progressive, t)
}

/// Renders the pixels of `region` of camera `camera` (see [`render_region`]): a film of the
/// region's size, those pixels of [`render_camera`]'s film bit for bit. All samples are rendered
/// ([`Options::budget`] does not apply). A region outside the camera's image is an error that
/// points at the camera's `ImageResolution`.
pub fn render_camera_region(
    p: &Prepared,
    camera: usize,
    region: Region,
    opts: &Options,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Rendered, Failure> {
    let cam = &p.scene.cameras[camera];
    if !region.is_within(cam.width, cam.height) {
        let path = format!("Cameras.Camera[{}].ImageResolution", camera + 1);
        let message = format!(
            "the region x {}..{}, y {}..{} is not a non-empty part of the {} x {} image",
            region.x0, region.x1, region.y0, region.y1, cam.width, cam.height
        );
        return Err(Failure::new(&p.file, vec![p.locator.diagnostic(&path, message)], Vec::new()));
    }
    let t = Instant::now();
    let rendered = catch_unwind(AssertUnwindSafe(|| render_region(&p.scene, camera, &opts.render, region, progress)));
    let Ok((film, stats)) = rendered else {
        return Err(Failure::new(&p.file, vec![internal(&p.file, "rendering")], Vec::new()));
    };
    let asked = opts.render.spp.unwrap_or(cam.samples).max(1);
    finish(p, camera, opts, Progressive { film, stats, samples: asked, asked, stopped: None }, t)
}

/// A camera's render with its warnings (samples that came out NaN), which `--strict` makes errors.
fn finish(p: &Prepared, camera: usize, opts: &Options, r: Progressive, t: Instant) -> Result<Rendered, Failure> {
    let Progressive { film, stats, samples, asked, stopped } = r;
    let render_s = t.elapsed().as_secs_f64();
    let mut warnings = Vec::new();
    if stats.bad_samples > 0 {
        let cam = &p.scene.cameras[camera];
        let path = format!("Cameras.Camera[{}]", camera + 1);
        let message =
            format!("{}: {} sample(s) were NaN or infinite and were set to black", cam.image_name, stats.bad_samples);
        warnings.push(Diagnostic::new(&p.file, None, &path, message));
    }
    if opts.strict && !warnings.is_empty() {
        return Err(strict_failure(&p.file, warnings));
    }
    Ok(Rendered { camera, film, stats, render_s, warnings, samples, asked, stopped })
}

/// The auxiliary outputs of camera `camera` ([`crate::aov`]): object ids where the scene was
/// prepared with [`Options::object_ids`].
pub fn render_aovs(p: &Prepared, camera: usize, opts: &Options) -> Result<AovFrame, Failure> {
    let cull = opts.render.trace.cull_backfaces;
    catch_unwind(AssertUnwindSafe(|| crate::aov::render_aovs(&p.scene, camera, p.objects.as_ref(), cull)))
        .map_err(|_| Failure::new(&p.file, vec![internal(&p.file, "rendering the AOVs")], Vec::new()))
}

/// A rendered film as an 8-bit image (what a PNG holds).
pub fn develop_image(r: &Rendered, opts: &Options) -> RgbImage {
    develop(&r.film, &opts.develop)
}

/// Memory a render may use: the least of the machine's memory, this process's address-space
/// limit (`ulimit -v`) and its control group's limit (`memory.max`), where the system says.
pub fn memory_limit() -> Option<u64> {
    let total = physical_memory();
    let limits = [total, address_space_limit(), cgroup_limit()];
    limits.into_iter().flatten().min()
}

/// Refuses scenes whose image buffers, all cameras together (a scene keeps its images until the
/// last one is done), would take more than half of `limit` bytes (the loader already refuses
/// one image over [`load::MAX_FILM_BYTES`]).
pub fn check_memory(desc: &SceneDesc, locator: &Locator, limit: Option<u64>) -> Result<(), Diagnostic> {
    let Some(limit) = limit else { return Ok(()) };
    let need: u64 = desc.cameras.iter().map(|c| film_bytes(c.width, c.height)).sum();
    if need <= limit / 2 {
        return Ok(());
    }
    let (i, c) =
        (desc.cameras.iter().enumerate()).max_by_key(|(_, c)| film_bytes(c.width, c.height)).expect("need > 0");
    let path = format!("Cameras.Camera[{}].ImageResolution", i + 1);
    let what = if desc.cameras.len() == 1 {
        format!("a {} x {} image needs {}", c.width, c.height, format_bytes(need))
    } else {
        format!(
            "the {} cameras' images (the largest {} x {}) need {}",
            desc.cameras.len(),
            c.width,
            c.height,
            format_bytes(need)
        )
    };
    Err(locator.diagnostic(
        &path,
        format!(
            "{what} of memory for their buffers, more than half of the {} this process may use",
            format_bytes(limit)
        ),
    ))
}

/// Physical memory in bytes (Linux: `/proc/meminfo`).
fn physical_memory() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

/// The soft address-space limit of this process (Linux: `/proc/self/limits`).
fn address_space_limit() -> Option<u64> {
    let limits = std::fs::read_to_string("/proc/self/limits").ok()?;
    let line = limits.lines().find(|l| l.starts_with("Max address space"))?;
    line.trim_start_matches("Max address space").split_whitespace().next()?.parse().ok()
}

/// The memory limit of this process's control group (cgroup v2 `memory.max`, or v1
/// `memory.limit_in_bytes`).
fn cgroup_limit() -> Option<u64> {
    let cgroup = std::fs::read_to_string("/proc/self/cgroup").ok()?;
    for line in cgroup.lines() {
        let mut parts = line.splitn(3, ':');
        let (_, controllers, path) = (parts.next()?, parts.next()?, parts.next()?);
        let file = if controllers.is_empty() {
            format!("/sys/fs/cgroup{path}/memory.max")
        } else if controllers.split(',').any(|c| c == "memory") {
            format!("/sys/fs/cgroup/memory{path}/memory.limit_in_bytes")
        } else {
            continue;
        };
        if let Some(v) = std::fs::read_to_string(file).ok().and_then(|s| s.trim().parse().ok()) {
            return Some(v);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene_file(dir: &Path, name: &str, text: &str) -> PathBuf {
        std::fs::create_dir_all(dir).unwrap();
        let f = dir.join(name);
        std::fs::write(&f, text).unwrap();
        f
    }

    const SCENE: &str = r#"{"Scene": {
  "Cameras": {"Camera": [
    {"_id": "1", "Position": "0 0 0", "Gaze": "0 0 -1", "Up": "0 1 0", "NearPlane": "-1 1 -1 1",
     "NearDistance": "1", "ImageResolution": "8 8", "ImageName": "a.png"},
    {"_id": "2", "Position": "0 0 0", "Gaze": "0 0 -1", "Up": "0 1 0", "NearPlane": "-1 1 -1 1",
     "NearDistance": "1", "ImageResolution": "8 8", "ImageName": "b.png"}]},
  "Lights": {"AmbientLight": "25 25 25"},
  "Materials": {"Material": {"_id": "1", "AmbientReflectance": "1 1 1"}},
  "VertexData": {"_data": "-1 -1 -2  1 -1 -2  0 1 -2"},
  "Objects": {"Mesh": {"_id": "1", "Material": "1", "Faces": {"_data": "1 2 3"}}}
}}"#;

    #[test]
    fn a_scene_goes_all_the_way_to_its_films() {
        let dir = std::env::temp_dir().join(format!("glint-pipeline-{}", std::process::id()));
        let file = scene_file(&dir, "ok.json", SCENE);
        let opts = Options::default();
        let p = prepare(&file, &GeometryCache::new(), &opts).unwrap();
        assert!(p.warnings.is_empty(), "{:?}", p.warnings);
        for camera in 0..2 {
            let r = render_camera(&p, camera, &opts, &|_| {}).unwrap();
            assert_eq!((r.film.width, r.film.height), (8, 8));
            // The triangle covers the centre, lit by the ambient light only.
            assert_eq!(r.film.pixels[4 * 8 + 4], glam::Vec3::splat(25.0));
        }
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_region_is_its_part_of_the_film_and_one_outside_is_located() {
        let dir = std::env::temp_dir().join(format!("glint-pipeline-region-{}", std::process::id()));
        let file = scene_file(&dir, "region.json", SCENE);
        let opts = Options::default();
        let p = prepare(&file, &GeometryCache::new(), &opts).unwrap();
        let full = render_camera(&p, 1, &opts, &|_| {}).unwrap();
        let region = Region { x0: 2, y0: 3, x1: 7, y1: 8 };
        let part = render_camera_region(&p, 1, region, &opts, &|_| {}).unwrap();
        assert_eq!((part.film.width, part.film.height, part.camera), (5, 5, 1));
        assert_eq!(part.film.get(2, 1), full.film.get(4, 4));
        let outside = Region { x0: 0, y0: 0, x1: 9, y1: 8 };
        let e = render_camera_region(&p, 1, outside, &opts, &|_| {}).err().expect("the region is too wide");
        assert_eq!(e.errors[0].path, "Cameras.Camera[2].ImageResolution");
        assert!(e.errors[0].loc.is_some(), "{}", e.errors[0]);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn ply_errors_found_while_building_point_at_their_line() {
        let dir = std::env::temp_dir().join(format!("glint-pipeline-ply-{}", std::process::id()));
        let text = SCENE.replace(r#""Faces": {"_data": "1 2 3"}"#, "\"Faces\": {\"_plyFile\": \"missing.ply\"}");
        let file = scene_file(&dir, "ply.json", &text);
        let err = prepare(&file, &GeometryCache::new(), &Options::default()).err().expect("the PLY file is missing");
        let d = &err.errors[0];
        assert_eq!(d.path, "Objects.Mesh.Faces._plyFile");
        assert_eq!(d.loc.map(|l| l.line), Some(10), "{d}");
        assert!(d.message.contains("missing.ply"), "{d}");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn strict_makes_warnings_errors() {
        let dir = std::env::temp_dir().join(format!("glint-pipeline-strict-{}", std::process::id()));
        let text = SCENE.replace(r#""Lights": {"#, r#""Unheard": "1", "Lights": {"#);
        let file = scene_file(&dir, "strict.json", &text);
        let lenient = load(&file, &Options::default()).unwrap();
        assert_eq!(lenient.warnings.len(), 1, "{:?}", lenient.warnings);
        let strict = load(&file, &Options { strict: true, ..Default::default() }).unwrap_err();
        assert_eq!(strict.errors.len(), 2);
        assert!(strict.errors[1].message.contains("--strict"));
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn every_camera_counts_against_the_memory_limit() {
        let dir = std::env::temp_dir().join(format!("glint-pipeline-mem-{}", std::process::id()));
        let file = scene_file(&dir, "mem.json", SCENE);
        let loaded = load(&file, &Options::default()).unwrap();
        let one = film_bytes(8, 8);
        // Room for one image but not two.
        assert!(check_memory(&loaded.desc, &loaded.locator, Some(3 * one)).is_err());
        assert!(check_memory(&loaded.desc, &loaded.locator, Some(4 * one)).is_ok());
        let e = check_memory(&loaded.desc, &loaded.locator, Some(one)).unwrap_err();
        assert!(e.message.contains("2 cameras"), "{e}");
        assert!(e.loc.is_some(), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
