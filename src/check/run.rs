//! One scene checked: its images found (theirs, the reference), glint's rendered with AOVs and
//! object ids, and each analysed, with the variants of glint's image the analysis asks for
//! rendered on demand (pixel centres moved, an object removed). Each render is announced to a
//! [`Progress`] (the command line shows a bar; the library prints nothing).

use super::analyse::{Analysis, Inputs, Probe, analyse};
use super::views::Views;
use crate::aov::ObjectTable;
use crate::develop::{DevelopOptions, develop, main_tonemap};
use crate::image::flip::Flip;
use crate::image::{self, RgbImage, output_file_name};
use crate::pipeline::{self, Loaded, Locator, Prepared};
use crate::report::{TheirTimes, find_reference, infer_scenes_root};
use crate::scene::GeometryCache;
use crate::scene::desc::{EmitterShape, SceneDesc};
use std::path::{Path, PathBuf};

/// What `glint check` is asked.
#[derive(Debug, Clone, Default)]
pub struct CheckOptions {
    /// The folder of the student's images (named as the cameras' `ImageName`s).
    pub theirs: PathBuf,
    /// The course corpus to find references in (default: inferred from the scene's path).
    pub scenes_root: Option<PathBuf>,
    pub pipeline: pipeline::Options,
    /// The student's render times (`--their-times`), looked up per scene.
    pub their_times: Option<TheirTimes>,
    /// Keep thumbnails of the images compared ([`ImageCheck::views`], for the HTML page).
    pub views: bool,
}

/// Told of each render a check makes, as it begins and as its pixels are done (so that a
/// command line can show progress). `()` is told nothing.
pub trait Progress: Sync {
    /// A render of `image` begins: `what` it renders, and how many pixels (0 when unknown).
    fn stage(&self, _image: &str, _what: &str, _pixels: u64) {}
    /// `n` more pixels of the current render are done.
    fn pixels(&self, _n: u64) {}
}

impl Progress for () {}

/// PSNR (8-bit RGB) and mean FLIP of one image against another.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scores {
    pub psnr: f64,
    pub flip: f32,
}

impl Scores {
    pub fn of(test: &RgbImage, reference: &RgbImage) -> Option<Scores> {
        Scores::with_flip(test, reference).map(|(s, _)| s)
    }

    /// The scores and FLIP's per-pixel errors.
    pub fn with_flip(test: &RgbImage, reference: &RgbImage) -> Option<(Scores, Flip)> {
        let psnr = image::compare(test, reference, 8).ok()?.psnr_db;
        let flip = image::flip::flip(test, reference).ok()?;
        Some((Scores { psnr, flip: flip.mean }, flip))
    }
}

/// What their image was compared with for the breakdown.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Against {
    #[default]
    Reference,
    Glint,
}

/// One image checked.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ImageCheck {
    pub scene: PathBuf,
    pub image_name: String,
    pub theirs: Option<PathBuf>,
    pub reference: Option<PathBuf>,
    /// What the findings compare theirs with: the reference when there is one (of the image's
    /// size), else glint's render.
    pub against: Against,
    pub vs_reference: Option<Scores>,
    pub vs_glint: Option<Scores>,
    /// How close glint itself is to the reference (where glint is off, so may theirs be).
    pub glint_vs_reference: Option<Scores>,
    pub render_s: f64,
    /// The student's render time of the scene ([`CheckOptions::their_times`]).
    pub their_render_s: Option<f64>,
    pub analysis: Analysis,
    /// Thumbnails of the images, when [`CheckOptions::views`] asks for them.
    pub views: Option<Views>,
    /// Why the image could not be checked.
    pub error: Option<String>,
}

/// Checks every camera of the scene `file`.
pub fn check_scene(file: &Path, opts: &CheckOptions, cache: &GeometryCache) -> Vec<ImageCheck> {
    check_scene_with(file, opts, cache, &())
}

/// [`check_scene`], telling `progress` of each render.
pub fn check_scene_with(
    file: &Path,
    opts: &CheckOptions,
    cache: &GeometryCache,
    progress: &dyn Progress,
) -> Vec<ImageCheck> {
    let name = file.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    progress.stage(&name, "loading and building the scene", 0);
    let popts = pipeline::Options { object_ids: true, ..opts.pipeline };
    let failed =
        |error: String| vec![ImageCheck { scene: file.to_path_buf(), error: Some(error), ..Default::default() }];
    let loaded = match pipeline::load(file, &popts) {
        Ok(l) => l,
        Err(f) => return failed(f.summary()),
    };
    let desc = loaded.desc.clone();
    let table = loaded.objects.clone().unwrap_or_default();
    let mut p = match pipeline::build_scene(loaded, cache, &popts) {
        Ok(p) => p,
        Err(f) => return failed(f.summary()),
    };
    let cameras = p.scene.cameras.len();
    let variants = Variants { desc: &desc, table: &table, cache, popts: &popts, progress };
    (0..cameras).map(|c| check_camera(&mut p, c, &variants, opts)).collect()
}

/// What rendering a variant of the scene needs.
struct Variants<'a> {
    desc: &'a SceneDesc,
    table: &'a ObjectTable,
    cache: &'a GeometryCache,
    popts: &'a pipeline::Options,
    progress: &'a dyn Progress,
}

fn check_camera(p: &mut Prepared, c: usize, v: &Variants, opts: &CheckOptions) -> ImageCheck {
    let cam = p.scene.cameras[c].clone();
    let mut out = ImageCheck {
        scene: p.file.clone(),
        image_name: cam.image_name.clone(),
        their_render_s: opts.their_times.as_ref().and_then(|t| t.lookup(&p.file)),
        ..Default::default()
    };
    let pixels = u64::from(cam.width) * u64::from(cam.height);
    let file_name = match output_file_name(&cam.image_name) {
        Ok(n) => n.file_name,
        Err(why) => {
            out.error = Some(format!("ImageName \"{}\" {why}", cam.image_name));
            return out;
        }
    };
    let dev = DevelopOptions { tonemap: main_tonemap(&file_name, &cam.tonemaps), ..v.popts.develop };
    out.theirs = find_theirs(&opts.theirs, &file_name);
    let Some(theirs_path) = out.theirs.clone() else {
        out.error = Some(format!("no image {file_name} in {}", opts.theirs.display()));
        return out;
    };
    let theirs = match image::read_image(&theirs_path) {
        Ok(i) => i.into_rgb8(&dev),
        Err(e) => {
            out.error = Some(pipeline::error_chain(&e));
            return out;
        }
    };
    v.progress.stage(&cam.image_name, "glint's image", pixels);
    let glint = match pipeline::render_camera(p, c, v.popts, &|n| v.progress.pixels(n)) {
        Ok(r) => {
            out.render_s = r.render_s;
            develop(&r.film, &dev)
        }
        Err(f) => {
            out.error = Some(f.summary());
            return out;
        }
    };
    if (theirs.width, theirs.height) != (glint.width, glint.height) {
        out.error = Some(format!(
            "{} is {}x{}; the camera renders {}x{}",
            theirs_path.display(),
            theirs.width,
            theirs.height,
            glint.width,
            glint.height
        ));
        return out;
    }
    let root = opts.scenes_root.clone().or_else(|| infer_scenes_root(&p.file));
    out.reference = root.and_then(|r| find_reference(&p.file, &cam.image_name, &r)).or_else(|| {
        let beside = p.file.parent()?.join(&file_name);
        (beside.is_file() && !same_file(&beside, &theirs_path)).then_some(beside)
    });
    let reference = out.reference.as_ref().and_then(|r| image::read_image(r).ok()).map(|i| i.into_rgb8(&dev));
    let reference = reference.filter(|r| (r.width, r.height) == (glint.width, glint.height));
    let vs_glint = Scores::with_flip(&theirs, &glint);
    out.vs_glint = vs_glint.as_ref().map(|s| s.0);
    // FLIP's map of theirs against what the findings compare it with.
    let mut target_flip = vs_glint.map(|s| s.1);
    if let Some(r) = &reference {
        let vs_reference = Scores::with_flip(&theirs, r);
        out.vs_reference = vs_reference.as_ref().map(|s| s.0);
        target_flip = vs_reference.map(|s| s.1);
        out.glint_vs_reference = Scores::of(&glint, r);
    }
    out.against = if reference.is_some() { Against::Reference } else { Against::Glint };
    v.progress.stage(&cam.image_name, "the AOVs (object ids, masks)", 0);
    let frame = match pipeline::render_aovs(p, c, v.popts) {
        Ok(f) => f,
        Err(f) => {
            out.error = Some(f.summary());
            return out;
        }
    };
    let target = reference.as_ref().unwrap_or(&glint);
    let inputs = Inputs { theirs: &theirs, target, glint: &glint, frame: &frame, objects: v.table };
    out.analysis = analyse(&inputs, &mut |probe| render_variant(p, c, v, probe, &dev));
    if opts.views {
        out.views = Some(Views::new(&theirs, reference.as_ref(), &glint, target_flip.as_ref()));
    }
    out
}

/// Glint's image of camera `c` for a probe of the analysis.
fn render_variant(p: &mut Prepared, c: usize, v: &Variants, probe: Probe, dev: &DevelopOptions) -> Option<RgbImage> {
    let cam = &p.scene.cameras[c];
    let what = match probe {
        Probe::Shifted { dx, dy } => format!("glint's image shifted by ({dx}, {dy}) pixels"),
        Probe::Without(k) => format!("glint's image without object {}", k + 1),
    };
    v.progress.stage(&cam.image_name, &what, u64::from(cam.width) * u64::from(cam.height));
    let pixels = |n| v.progress.pixels(n);
    match probe {
        Probe::Shifted { dx, dy } => {
            let original = p.scene.cameras[c].clone();
            let cam = &mut p.scene.cameras[c];
            let [l, r, b, t] = cam.near_plane;
            let (sx, sy) = ((r - l) * dx / cam.width as f32, (t - b) * dy / cam.height as f32);
            cam.near_plane = [l + sx, r + sx, b - sy, t - sy];
            let r = pipeline::render_camera(p, c, v.popts, &pixels);
            p.scene.cameras[c] = original;
            r.ok().map(|r| develop(&r.film, dev))
        }
        Probe::Without(k) => {
            let desc = without_object(v.desc, k)?;
            let loaded = Loaded {
                desc,
                objects: Some(v.table.clone()),
                warnings: Vec::new(),
                locator: Locator::new(&p.file),
                parse_s: 0.0,
            };
            let q = pipeline::build_scene(loaded, v.cache, v.popts).ok()?;
            let r = pipeline::render_camera(&q, c, v.popts, &pixels).ok()?;
            Some(develop(&r.film, dev))
        }
    }
}

/// `desc` without object `k` (ids as [`crate::aov::ids`] numbers them); `None` for an emitter
/// (its light would stay) or an id out of range.
pub fn without_object(desc: &SceneDesc, k: u32) -> Option<SceneDesc> {
    let mut d = desc.clone();
    let (nm, ns, np) = (d.meshes.len(), d.spheres.len(), d.planes.len());
    let k = k as usize;
    let removed = if k < nm {
        EmitterShape::Mesh(k)
    } else if k < nm + ns {
        EmitterShape::Sphere(k - nm)
    } else if k < nm + ns + np {
        d.planes.remove(k - nm - ns);
        d.plane_origins.remove(k - nm - ns);
        return Some(d);
    } else {
        return None;
    };
    if d.emitters.iter().any(|e| e.shape == removed) {
        return None;
    }
    match removed {
        EmitterShape::Mesh(i) => drop(d.meshes.remove(i)),
        EmitterShape::Sphere(i) => drop(d.spheres.remove(i)),
    }
    // Emitters name their shapes by index: those after the removed one move down.
    for e in &mut d.emitters {
        e.shape = match (e.shape, removed) {
            (EmitterShape::Mesh(i), EmitterShape::Mesh(r)) if i > r => EmitterShape::Mesh(i - 1),
            (EmitterShape::Sphere(i), EmitterShape::Sphere(r)) if i > r => EmitterShape::Sphere(i - 1),
            (shape, _) => shape,
        };
    }
    Some(d)
}

/// Their image named `file_name` in `dir`: that name, else one that differs only in case, else a
/// PNG of the same stem.
fn find_theirs(dir: &Path, file_name: &str) -> Option<PathBuf> {
    let exact = dir.join(file_name);
    if exact.is_file() {
        return Some(exact);
    }
    let png = Path::new(file_name).with_extension("png").to_string_lossy().into_owned();
    let mut names: Vec<PathBuf> = std::fs::read_dir(dir)
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .filter(|p| {
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            name.eq_ignore_ascii_case(file_name) || name.eq_ignore_ascii_case(&png)
        })
        .collect();
    names.sort();
    names.into_iter().next()
}

fn same_file(a: &Path, b: &Path) -> bool {
    matches!((a.canonicalize(), b.canonicalize()), (Ok(x), Ok(y)) if x == y)
}
