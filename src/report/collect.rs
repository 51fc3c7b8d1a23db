//! Report entries for a list of scene files: each scene is loaded (for its cameras and
//! features), each camera's image is taken from an earlier run (`--images DIR`: `DIR/<ImageName>`
//! when it exists) or rendered now (the scene is built only if some image needs rendering) and
//! written to the output folder (as `<stem>-2.png`, ... when an earlier scene of the same run
//! wrote that name), and its reference is looked up under the scenes root. The page shows 8-bit
//! images, so images rendered here are PNGs, also for a float `ImageName` (`a.exr` is rendered as
//! `a.png`); an earlier run's float image is developed when the page reads it.
//!
//! A scene that fails gives an entry with its error and the others go on; a panic inside the
//! renderer (a bug) is caught and reported the same way.

use super::records::Timings;
use super::reference::{find_reference, infer_scenes_root};
use super::{ReportEntry, error_chain, scene_features};
use crate::image::{ImageFormat, output_file_name, write_png};
use crate::pipeline::{self, Failure, Loaded, Prepared};
use crate::scene::GeometryCache;
use std::collections::HashSet;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

/// Where images come from and go to.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CollectOptions {
    /// Where references are looked up ([`find_reference`]); `None`: inferred per scene from the
    /// course's layout ([`infer_scenes_root`]), no references for scenes outside it.
    pub scenes_root: Option<PathBuf>,
    /// Images already rendered: `DIR/<ImageName>` is used instead of rendering when it exists.
    pub images_dir: Option<PathBuf>,
    /// Where rendered images are written (created when needed).
    pub out_dir: PathBuf,
    /// How scenes are loaded, rendered and developed (every flag of `glint render`).
    pub pipeline: pipeline::Options,
}

/// The entries of `scenes`, in order (one per camera, or one for a scene that failed to load).
/// `on_entry` is called as each is made, e.g. for a progress line.
pub fn collect_entries(
    scenes: &[PathBuf],
    opts: &CollectOptions,
    cache: &GeometryCache,
    on_entry: &mut dyn FnMut(&ReportEntry),
) -> Vec<ReportEntry> {
    let mut entries = Vec::new();
    let mut written = HashSet::new();
    for scene in scenes {
        let made = catch_unwind(AssertUnwindSafe(|| scene_entries(scene, opts, cache, &mut written, on_entry)));
        entries.extend(made.unwrap_or_else(|_| {
            let e = failed(scene, "internal error in glint while rendering this scene (a bug)".into());
            on_entry(&e);
            vec![e]
        }));
    }
    entries
}

fn failed(scene: &Path, error: String) -> ReportEntry {
    let name = scene.file_name().map_or_else(|| scene.to_string_lossy(), |n| n.to_string_lossy());
    ReportEntry { scene: scene.to_path_buf(), image_name: name.into_owned(), error: Some(error), ..Default::default() }
}

/// The scene, built on first use.
enum Built<'a> {
    Loaded(Loaded, &'a GeometryCache, &'a pipeline::Options),
    Prepared(Prepared),
    Failed(String),
    /// Only while it is being built.
    Taken,
}

impl Built<'_> {
    fn get(&mut self) -> Result<&Prepared, String> {
        if let Built::Loaded(..) = self {
            let Built::Loaded(loaded, cache, opts) = std::mem::replace(self, Built::Taken) else { unreachable!() };
            *self = match pipeline::build_scene(loaded, cache, opts) {
                Ok(p) => Built::Prepared(p),
                Err(f) => Built::Failed(f.summary()),
            };
        }
        match self {
            Built::Prepared(p) => Ok(p),
            Built::Failed(why) => Err(why.clone()),
            Built::Loaded(..) | Built::Taken => unreachable!("built above"),
        }
    }
}

/// `dir/name`, or `dir/<stem>-2.png`, `-3`, ... when an earlier scene of this run wrote that
/// name (hw1 and hw2 both have a `spheres.png`); the path is added to `written`.
/// `name` with the extension `.png` (the page shows 8-bit images), kept as it is if it has it.
fn png_name(name: &str) -> String {
    match ImageFormat::from_path(Path::new(name)) {
        Some(ImageFormat::Png) => name.to_string(),
        _ => Path::new(name).with_extension("png").to_string_lossy().into_owned(),
    }
}

fn unique_output(dir: &Path, name: &str, written: &mut HashSet<PathBuf>) -> PathBuf {
    let mut path = dir.join(name);
    let stem = Path::new(name).file_stem().map_or_else(|| name.into(), |s| s.to_string_lossy());
    let mut n = 2;
    while written.contains(&path) {
        path = dir.join(format!("{stem}-{n}.png"));
        n += 1;
    }
    written.insert(path.clone());
    path
}

fn scene_entries(
    scene_path: &Path,
    opts: &CollectOptions,
    cache: &GeometryCache,
    written: &mut HashSet<PathBuf>,
    on_entry: &mut dyn FnMut(&ReportEntry),
) -> Vec<ReportEntry> {
    let loaded = match pipeline::load(scene_path, &opts.pipeline) {
        Ok(l) => l,
        Err(f) => {
            let e = failed(scene_path, Failure::summary(&f));
            on_entry(&e);
            return vec![e];
        }
    };
    let parse_s = loaded.parse_s;
    let features = scene_features(&loaded.desc);
    let cameras = loaded.desc.cameras.clone();
    let root = opts.scenes_root.clone().or_else(|| infer_scenes_root(scene_path));
    let mut built = Built::Loaded(loaded, cache, &opts.pipeline);
    let mut entries = Vec::new();
    for (index, cam) in cameras.iter().enumerate() {
        let mut entry = ReportEntry {
            scene: scene_path.to_path_buf(),
            image_name: cam.image_name.clone(),
            reference: root.as_deref().and_then(|r| find_reference(scene_path, &cam.image_name, r)),
            features: features.clone(),
            ..Default::default()
        };
        match output_file_name(&cam.image_name) {
            Err(why) => entry.error = Some(format!("ImageName \"{}\" {why}", cam.image_name)),
            Ok(name) => {
                let earlier = opts.images_dir.as_ref().map(|d| d.join(&name.file_name)).filter(|p| p.is_file());
                match earlier {
                    Some(p) => entry.ours = Some(p),
                    None => match render_one(
                        &mut built,
                        index,
                        &unique_output(&opts.out_dir, &png_name(&name.file_name), written),
                        opts,
                    ) {
                        Ok((path, timings)) => {
                            entry.ours = Some(path);
                            entry.timings = Some(Timings { parse_s, ..timings });
                        }
                        Err(why) => entry.error = Some(why),
                    },
                }
            }
        }
        on_entry(&entry);
        entries.push(entry);
    }
    if entries.is_empty() {
        let e = failed(scene_path, "the scene has no cameras".into());
        on_entry(&e);
        entries.push(e);
    }
    entries
}

/// Renders camera `index` into `out`; the timings lack the parse time.
fn render_one(
    built: &mut Built,
    index: usize,
    out: &Path,
    opts: &CollectOptions,
) -> Result<(PathBuf, Timings), String> {
    let p = built.get()?;
    let r = pipeline::render_camera(p, index, &opts.pipeline, &|_| {}).map_err(|f| f.summary())?;
    std::fs::create_dir_all(&opts.out_dir).map_err(|e| format!("{}: {e}", opts.out_dir.display()))?;
    write_png(out, &pipeline::develop_image(&r, &opts.pipeline)).map_err(|e| error_chain(&e))?;
    Ok((out.to_path_buf(), Timings { parse_s: 0.0, build_s: p.build_s, render_s: r.render_s }))
}
