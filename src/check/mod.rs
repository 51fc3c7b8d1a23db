//! `glint check`: a student's images against the course reference and glint's own render, with
//! the difference broken down by what each pixel shows, so that a student learns *which part of
//! the scene* is wrong, not only how much.
//!
//! For each camera of a scene ([`run::check_scene`]): their image of the same name, the
//! reference when there is one beside the scene (found as `glint report` finds it), glint's render
//! and its AOVs ([`crate::aov`], with object ids); then [`analyse::analyse`]: PSNR and FLIP, the
//! regions ([`regions`]: objects, materials, background, direct or through a mirror or glass,
//! lit or shadowed per light) and the patterns ([`patterns`]: flipped, tone curve, rounding,
//! speckles, sub-pixel shift, missing object), sorted by how much of the difference each
//! explains. [`output`] writes the console table and the JSON records (`"version": 1`), [`html`]
//! a page in the report's look with the findings and the images side by side ([`views`]).

pub mod analyse;
pub mod html;
pub mod output;
pub mod patterns;
pub mod regions;
pub mod run;
pub mod views;

pub use analyse::{Analysis, Finding, Probe, analyse};
pub use regions::{Region, RegionKind};
pub use run::{CheckOptions, ImageCheck, Progress, check_scene, check_scene_with};

use crate::image::RgbImage;

/// Squared 8-bit differences per pixel (summed over R, G and B) of two images of one size.
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorMap {
    pub e: Vec<f64>,
    pub total: f64,
}

impl ErrorMap {
    pub fn new(a: &RgbImage, b: &RgbImage) -> ErrorMap {
        let e: Vec<f64> = a
            .data
            .chunks_exact(3)
            .zip(b.data.chunks_exact(3))
            .map(|(p, q)| p.iter().zip(q).map(|(&x, &y)| (f64::from(x) - f64::from(y)).powi(2)).sum())
            .collect();
        let total = e.iter().sum();
        ErrorMap { e, total }
    }
}

/// The squared error of two images of one size (summed over pixels and channels).
pub fn sse(a: &RgbImage, b: &RgbImage) -> f64 {
    a.data.iter().zip(&b.data).map(|(&x, &y)| (f64::from(x) - f64::from(y)).powi(2)).sum()
}

/// PSNR in dB of a squared error `sse` over `pixels` RGB pixels (infinite for none).
pub fn psnr(sse: f64, pixels: usize) -> f64 {
    if sse <= 0.0 || pixels == 0 {
        return f64::INFINITY;
    }
    10.0 * (255.0f64 * 255.0 * 3.0 * pixels as f64 / sse).log10()
}
