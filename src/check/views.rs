//! Thumbnails of one checked image for the HTML page ([`super::html`]): theirs, the reference,
//! glint's render, and FLIP's error map of theirs against what the findings compare it with,
//! each shrunk by one whole factor to at most [`THUMB_WIDTH`] pixels wide.

use crate::image::RgbImage;
use crate::image::flip::Flip;
use crate::report::thumbnail::{THUMB_WIDTH, box_downscale, factor};

/// The images of one check, small.
#[derive(Debug, Clone, PartialEq)]
pub struct Views {
    pub theirs: RgbImage,
    pub reference: Option<RgbImage>,
    pub glint: RgbImage,
    /// Magma: black where no difference is visible; each block shows its largest error.
    pub flip_map: Option<RgbImage>,
}

impl Views {
    pub fn new(theirs: &RgbImage, reference: Option<&RgbImage>, glint: &RgbImage, flip: Option<&Flip>) -> Views {
        let f = factor(theirs.width, THUMB_WIDTH);
        Views {
            theirs: box_downscale(theirs, f),
            reference: reference.map(|r| box_downscale(r, f)),
            glint: box_downscale(glint, f),
            flip_map: flip.map(|m| m.shrink_max(f).heat_map()),
        }
    }
}
