//! One scene checked: its images found (theirs, the reference), glint's rendered with AOVs and
//! object ids, and each analysed, with the variants of glint's image the analysis asks for
//! rendered on demand (pixel centres moved, an object removed).

use super::analyse::{Analysis, Inputs, Probe, analyse};
use crate::aov::ObjectTable;
use crate::develop::{DevelopOptions, develop, main_tonemap};
use crate::image::{self, RgbImage, output_file_name};
use crate::pipeline::{self, Loaded, Locator, Prepared};
use crate::report::{find_reference, infer_scenes_root};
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
}

/// PSNR (8-bit RGB) and mean FLIP of one image against another.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scores {
    pub psnr: f64,
    pub flip: f32,
}

impl Scores {
    pub fn of(test: &RgbImage, reference: &RgbImage) -> Option<Scores> {
        let psnr = image::compare(test, reference, 8).ok()?.psnr_db;
        let flip = image::flip::flip(test, reference).ok()?.mean;
        Some(Scores { psnr, flip })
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
    pub analysis: Analysis,
    /// Why the image could not be checked.
    pub error: Option<String>,
}

/// Checks every camera of the scene `file`.
pub fn check_scene(file: &Path, opts: &CheckOptions, cache: &GeometryCache) -> Vec<ImageCheck> {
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
    let variants = Variants { desc: &desc, table: &table, cache, popts: &popts };
    (0..cameras).map(|c| check_camera(&mut p, c, &variants, opts)).collect()
}

/// What rendering a variant of the scene needs.
struct Variants<'a> {
    desc: &'a SceneDesc,
    table: &'a ObjectTable,
    cache: &'a GeometryCache,
    popts: &'a pipeline::Options,
}

fn check_camera(p: &mut Prepared, c: usize, v: &Variants, opts: &CheckOptions) -> ImageCheck {
    let cam = p.scene.cameras[c].clone();
    let mut out = ImageCheck { scene: p.file.clone(), image_name: cam.image_name.clone(), ..Default::default() };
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
    let glint = match pipeline::render_camera(p, c, v.popts, &|_| {}) {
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
    out.vs_glint = Scores::of(&theirs, &glint);
    if let Some(r) = &reference {
        out.vs_reference = Scores::of(&theirs, r);
        out.glint_vs_reference = Scores::of(&glint, r);
    }
    out.against = if reference.is_some() { Against::Reference } else { Against::Glint };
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
    out
}

/// Glint's image of camera `c` for a probe of the analysis.
fn render_variant(p: &mut Prepared, c: usize, v: &Variants, probe: Probe, dev: &DevelopOptions) -> Option<RgbImage> {
    match probe {
        Probe::Shifted { dx, dy } => {
            let original = p.scene.cameras[c].clone();
            let cam = &mut p.scene.cameras[c];
            let [l, r, b, t] = cam.near_plane;
            let (sx, sy) = ((r - l) * dx / cam.width as f32, (t - b) * dy / cam.height as f32);
            cam.near_plane = [l + sx, r + sx, b - sy, t - sy];
            let r = pipeline::render_camera(p, c, v.popts, &|_| {});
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
            let r = pipeline::render_camera(&q, c, v.popts, &|_| {}).ok()?;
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
