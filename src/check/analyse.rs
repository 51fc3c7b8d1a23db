//! From two images and the AOVs to findings: the patterns the images show ([`super::patterns`]),
//! the two that need glint to render a variant of the scene (a sub-pixel shift; a missing
//! object), and the regions that hold most of the error ([`super::regions`]), all sorted by how
//! much of the difference each explains.

use super::patterns::{self, Pattern};
use super::regions::{Region, RegionKind, regions};
use super::{ErrorMap, sse};
use crate::aov::{AovFrame, ObjectTable};
use crate::image::RgbImage;

/// A variant of glint's image that a finding needs: the camera's pixel centres moved by
/// `(dx, dy)` pixels, or the scene without one object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Probe {
    Shifted { dx: f32, dy: f32 },
    Without(u32),
}

/// One thing that explains part of the difference.
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    /// `region`, `missing-object`, `shift`, `speckles`, `tone-curve`, `rounding`, `flipped`.
    pub word: &'static str,
    /// Share of the difference it explains (a pattern: how much applying it removes; a region:
    /// its score, [`Region::score`]).
    pub explains: f64,
    pub text: String,
    /// The object it is about, if any.
    pub object: Option<u32>,
}

/// What the analysis found: findings by how much they explain, highest first, and every region.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Analysis {
    pub findings: Vec<Finding>,
    pub regions: Vec<Region>,
}

/// What an analysis compares.
pub struct Inputs<'a> {
    pub theirs: &'a RgbImage,
    /// What theirs should be: the course reference, else glint's image.
    pub target: &'a RgbImage,
    pub glint: &'a RgbImage,
    pub frame: &'a AovFrame,
    pub objects: &'a ObjectTable,
}

/// Findings explaining less than this are left out.
const MIN_EXPLAINED: f64 = 0.1;
/// Regions reported as findings, at most.
const REGION_FINDINGS: usize = 3;

/// Analyses the difference of `inputs.theirs` from `inputs.target`; `probe` renders the variants
/// of glint's image the shift and missing-object tests need (`None` where it cannot).
pub fn analyse(inputs: &Inputs, probe: &mut dyn FnMut(Probe) -> Option<RgbImage>) -> Analysis {
    let (theirs, target) = (inputs.theirs, inputs.target);
    let err = ErrorMap::new(theirs, target);
    if err.total == 0.0 {
        return Analysis::default();
    }
    let regions = regions(&err, inputs.frame, inputs.objects);
    let mut findings: Vec<Finding> = Vec::new();
    let mut pattern =
        |p: Pattern| findings.push(Finding { word: p.word, explains: p.explains, text: p.text, object: None });
    let before = err.total;
    match patterns::rounding(theirs, target) {
        Some(p) => pattern(p),
        None => {
            if let Some(p) = patterns::tone_curve(theirs, target, before) {
                pattern(p);
            }
        }
    }
    if let Some(p) = patterns::flipped(theirs, target, before) {
        pattern(p);
    }
    if let Some(s) = patterns::speckles(theirs, target, &err) {
        let mut p = s.pattern;
        if let Some(k) = most_common_object(&s.pixels, inputs.frame) {
            p.text += &format!(", mostly on {}", inputs.objects.name(k));
        }
        pattern(p);
    }
    if let Some((dx, dy)) = patterns::shift_candidate(theirs, target, before)
        && let Some(shifted) = probe(Probe::Shifted { dx, dy })
    {
        let e = 1.0 - sse(theirs, &shifted) / sse(theirs, inputs.glint).max(1e-9);
        if e > 0.5 {
            findings.push(Finding { word: "shift", explains: e.min(1.0), text: shift_text(dx, dy), object: None });
        }
    }
    // Object regions that hold most of the error: is the object missing?
    for r in regions.iter().filter(|r| matches!(r.kind, RegionKind::Object(_)) && r.score() > 0.3).take(2) {
        let RegionKind::Object(k) = r.kind else { continue };
        let Some(without) = probe(Probe::Without(k)) else { continue };
        let in_region = |img: &RgbImage| {
            let e = ErrorMap::new(theirs, img);
            (e.e.iter().zip(&inputs.frame.object)).filter(|(_, o)| **o == Some(k)).map(|(e, _)| e).sum::<f64>()
        };
        let (with, gone) = (in_region(inputs.glint), in_region(&without));
        if with > 0.0 && gone < 0.25 * with {
            let e = 1.0 - sse(theirs, &without) / sse(theirs, inputs.glint).max(1e-9);
            findings.push(Finding {
                word: "missing-object",
                explains: e.clamp(r.score(), 1.0),
                text: format!(
                    "{} is missing: where it should be, theirs shows what is behind it ({:.1} dB there, {:.1} dB elsewhere)",
                    inputs.objects.name(k),
                    r.psnr_inside,
                    r.psnr_outside
                ),
                object: Some(k),
            });
        }
    }
    let reported: Vec<u32> = findings.iter().filter_map(|f| f.object).collect();
    for r in regions.iter().filter(|r| r.score() >= MIN_EXPLAINED).take(REGION_FINDINGS) {
        let object = match r.kind {
            RegionKind::Object(k) if reported.contains(&k) => continue,
            RegionKind::Object(k) => Some(k),
            _ => None,
        };
        findings.push(Finding {
            word: "region",
            explains: r.score(),
            text: format!(
                "{}: {:.1} dB there, {:.1} dB elsewhere ({:.0}% of the error in {:.0}% of the pixels)",
                r.name,
                r.psnr_inside,
                r.psnr_outside,
                100.0 * r.error_share,
                100.0 * r.area_share
            ),
            object,
        });
    }
    findings.retain(|f| f.explains >= MIN_EXPLAINED);
    findings.sort_by(|a, b| b.explains.total_cmp(&a.explains));
    Analysis { findings, regions }
}

/// The object most of `pixels` show.
fn most_common_object(pixels: &[usize], frame: &AovFrame) -> Option<u32> {
    let mut counts = std::collections::HashMap::new();
    for &i in pixels {
        if let Some(k) = frame.object[i] {
            *counts.entry(k).or_insert(0usize) += 1;
        }
    }
    counts.into_iter().max_by_key(|&(k, n)| (n, std::cmp::Reverse(k))).map(|(k, _)| k)
}

fn shift_text(dx: f32, dy: f32) -> String {
    let corner = if dx == -0.5 && dy == -0.5 {
        ": pixel centres at (i, j) instead of (i + 0.5, j + 0.5)?"
    } else {
        ": pixel centres off by half a pixel (or a texture / near-plane offset)?"
    };
    format!(
        "the image is shifted by a sub-pixel amount: it matches glint's with pixel centres moved by ({dx:+}, {dy:+}) pixels{corner}"
    )
}
