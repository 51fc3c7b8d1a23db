//! Reports on a batch of renders: per-image records for `--report FILE.json|.csv`
//! ([`records`]) and a visual HTML report against the course's references ([`build_report`]).
//!
//! The HTML report takes [`ReportEntry`]s (scene, image name, our image, the reference if any,
//! times, features), compares each pair ([`row`]), and writes one self-contained page
//! ([`html`]): ours | reference | difference map per image, sortable, worst PSNR first. It returns
//! a [`Summary`] with a text table for the caller to print. [`collect_entries`] makes the entries
//! for a list of scene files, rendering them or taking images rendered before.

pub(crate) mod atomic;
pub mod collect;
pub mod features;
pub mod html;
pub mod records;
pub mod reference;
pub mod row;
pub mod summary;
pub mod their_times;
pub mod thumbnail;

pub use collect::{CollectOptions, collect_entries};
pub use features::scene_features;
pub use records::{ImageRecord, Measured, RecordFormat, Timings, peak_memory_mib, write_records};
pub use reference::{find_reference, infer_scenes_root};
pub use summary::Summary;
pub use their_times::TheirTimes;

use crate::error::{Error, Result};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// One image of the report.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReportEntry {
    pub scene: PathBuf,
    /// The camera's `ImageName` (or the scene's file name when the scene failed to load).
    pub image_name: String,
    /// Our rendered image (`None` when it could not be rendered).
    pub ours: Option<PathBuf>,
    /// The course's reference image, if there is one.
    pub reference: Option<PathBuf>,
    /// `None` for images rendered earlier and only read now.
    pub timings: Option<Timings>,
    /// A few words on what the scene uses ([`scene_features`]).
    pub features: Vec<String>,
    /// Why there is no image.
    pub error: Option<String>,
}

/// Page title, path shortening and the student's times for [`build_report_with`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReportOptions {
    /// Page title (default `glint report`).
    pub title: Option<String>,
    /// Scene paths are shown relative to this folder when they lie under it (default: the root
    /// inferred from the course layout, [`infer_scenes_root`]).
    pub scenes_root: Option<PathBuf>,
    /// The student's render times (`--their-times`), shown in a column beside glint's.
    pub their_times: Option<TheirTimes>,
}

/// Writes the HTML report of `entries` to `out_html` (atomically, creating its folder) and
/// summarises it.
pub fn build_report(entries: &[ReportEntry], out_html: &Path) -> Result<Summary> {
    build_report_with(entries, out_html, &ReportOptions::default())
}

/// [`build_report`] with a title and a root for shorter scene paths.
pub fn build_report_with(entries: &[ReportEntry], out_html: &Path, opts: &ReportOptions) -> Result<Summary> {
    let mut rows: Vec<row::Row> = entries.par_iter().map(row::analyse).collect();
    rows.sort_by(|a, b| {
        let (ka, kb) = (a.order_key(), b.order_key());
        (ka.0.cmp(&kb.0)).then(ka.1.total_cmp(&kb.1)).then_with(|| a.entry.image_name.cmp(&b.entry.image_name))
    });
    let root = opts.scenes_root.as_ref().and_then(|r| std::fs::canonicalize(r).ok());
    let label = |r: &row::Row| scene_label(&r.entry.scene, root.as_deref());
    let summary = summary::summarise(&rows, &label);
    let title = opts.title.as_deref().unwrap_or("glint report");
    let page = html::page(title, &rows, &summary, &label, opts.their_times.as_ref());
    let io_err = |cause| Error::Io { path: out_html.to_path_buf(), cause };
    if let Some(dir) = out_html.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io_err)?;
    }
    atomic::write_atomic(out_html, page.as_bytes()).map_err(io_err)?;
    Ok(summary)
}

/// `scene` relative to `root` (or, without one, to the root inferred from the course layout)
/// when it lies under it, else as given.
pub(crate) fn scene_label(scene: &Path, root: Option<&Path>) -> String {
    let relative = (root.map(Path::to_path_buf).or_else(|| infer_scenes_root(scene))).and_then(|root| {
        let scene = std::fs::canonicalize(scene).ok()?;
        scene.strip_prefix(root).ok().map(Path::to_path_buf)
    });
    relative.as_deref().unwrap_or(scene).to_string_lossy().into_owned()
}

pub(crate) use crate::pipeline::error_chain;
