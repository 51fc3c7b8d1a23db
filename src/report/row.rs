//! One line of the report: an entry's images read, compared with the reference
//! ([`crate::image::compare()`], threshold 8 levels, and FLIP, [`crate::image::flip`]), its
//! difference and FLIP maps made, and thumbnails of all four ready to embed.

use super::thumbnail::{THUMB_WIDTH, box_downscale, data_uri, factor, max_downscale};
use super::{ReportEntry, error_chain};
use crate::develop::DevelopOptions;
use crate::image::flip::flip;
use crate::image::{RgbImage, compare, diff_image, read_rgb8};

/// Levels beyond which a pixel counts as differing.
pub const THRESHOLD: u8 = 8;

/// How an entry fared.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Compared with its reference.
    Compared { psnr_db: f64, differing_share: f64, max_diff: u8 },
    /// Rendered (or found), but there is no reference to compare with.
    NoReference,
    /// Not rendered, unreadable, or not comparable; says why.
    Failed(String),
}

/// An analysed entry.
#[derive(Debug, Clone)]
pub struct Row {
    pub entry: ReportEntry,
    pub outcome: Outcome,
    /// Size of our image, when it could be read.
    pub size: Option<(u32, u32)>,
    /// Something worth a word that did not stop the comparison.
    pub note: Option<String>,
    pub ours_uri: Option<String>,
    pub reference_uri: Option<String>,
    pub diff_uri: Option<String>,
    /// Mean FLIP of ours against the reference, when compared.
    pub flip: Option<f32>,
    /// FLIP's error map (magma; each block of a shrunk map shows its largest error).
    pub flip_uri: Option<String>,
}

impl Row {
    /// The PSNR, when compared.
    pub fn psnr(&self) -> Option<f64> {
        match self.outcome {
            Outcome::Compared { psnr_db, .. } => Some(psnr_db),
            _ => None,
        }
    }

    /// Sort key, worst first: failures, then compared rows by rising PSNR, then rows without a
    /// reference; ties by image name.
    pub fn order_key(&self) -> (u8, f64) {
        match self.outcome {
            Outcome::Failed(_) => (0, 0.0),
            Outcome::Compared { psnr_db, .. } => (1, psnr_db),
            Outcome::NoReference => (2, 0.0),
        }
    }
}

/// A thumbnail URI, or a note saying why there is none.
fn thumb(img: &RgbImage, notes: &mut Vec<String>) -> Option<String> {
    let small = box_downscale(img, factor(img.width, THUMB_WIDTH));
    data_uri(&small).map_err(|e| notes.push(format!("thumbnail: {e}"))).ok()
}

/// Reads, compares and shrinks the images of `entry`. Never fails: problems become
/// [`Outcome::Failed`] or a note.
pub fn analyse(entry: &ReportEntry) -> Row {
    let mut row = Row {
        entry: entry.clone(),
        outcome: Outcome::NoReference,
        size: None,
        note: None,
        ours_uri: None,
        reference_uri: None,
        diff_uri: None,
        flip: None,
        flip_uri: None,
    };
    let mut notes = Vec::new();
    // Float images (EXR, HDR, PFM) are developed as `glint render` develops its PNGs.
    let read = |p: &std::path::Path| read_rgb8(p, &DevelopOptions::default()).map_err(|e| error_chain(&e));
    let reference = entry.reference.as_deref().map(read);
    if let Some(Ok(r)) = &reference {
        row.reference_uri = thumb(r, &mut notes);
    }
    let ours = match (&entry.error, &entry.ours) {
        (Some(e), _) => Err(e.clone()),
        (None, None) => Err("no image".to_string()),
        (None, Some(p)) => read(p),
    };
    let ours = match ours {
        Ok(img) => img,
        Err(why) => {
            row.outcome = Outcome::Failed(why);
            return finish(row, notes);
        }
    };
    row.size = Some((ours.width, ours.height));
    row.ours_uri = thumb(&ours, &mut notes);
    row.outcome = match reference {
        None => Outcome::NoReference,
        Some(Err(why)) => Outcome::Failed(format!("reference: {why}")),
        Some(Ok(r)) => match compare(&ours, &r, THRESHOLD) {
            Err(_) => Outcome::Failed(format!(
                "our image is {}x{}, the reference {}x{}",
                ours.width, ours.height, r.width, r.height
            )),
            Ok(c) => {
                if let Ok(diff) = diff_image(&ours, &r) {
                    let small = max_downscale(&diff, &ours, &r, factor(diff.width, THUMB_WIDTH));
                    row.diff_uri = data_uri(&small).map_err(|e| notes.push(format!("thumbnail: {e}"))).ok();
                }
                if let Ok(f) = flip(&ours, &r) {
                    row.flip = Some(f.mean);
                    let small = f.shrink_max(factor(f.width, THUMB_WIDTH)).heat_map();
                    row.flip_uri = data_uri(&small).map_err(|e| notes.push(format!("thumbnail: {e}"))).ok();
                }
                Outcome::Compared { psnr_db: c.psnr_db, differing_share: c.differing_share, max_diff: c.max_diff }
            }
        },
    };
    finish(row, notes)
}

fn finish(mut row: Row, notes: Vec<String>) -> Row {
    if !notes.is_empty() {
        row.note = Some(notes.join("; "));
    }
    row
}
