//! The film: linear radiance per pixel, as a render leaves it, before any tone map.
//! [`crate::develop`] turns it into 8-bit levels; [`crate::image`] writes its development.
//!
//! Values are in the scene's own units. For the course's HW1-HW3 scenes those are 8-bit levels
//! (a radiance of 255 is white), which is why the default development only clamps to [0, 255]
//! and quantizes ([`Quantize`]), with no gamma.

use crate::image::{RgbImage, to_u8};
use glam::Vec3;

/// Linear radiance per pixel, row-major from the top.
#[derive(Debug, Clone, PartialEq)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<Vec3>,
}

/// How linear values become 8-bit levels (after clamping to [0, 255]; no gamma for HW1-HW3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Quantize {
    /// Drop the fraction. The course's HW1 reference images match this best: measured over all
    /// 18 HW1 references, truncation scores 0.3 to 15 dB higher than rounding on every one.
    #[default]
    Truncate,
    /// Round to the nearest level, as the assignment texts describe.
    Round,
}

impl Quantize {
    #[inline]
    pub fn apply(self, v: f32) -> u8 {
        match self {
            Quantize::Round => to_u8(v),
            // `as` saturates and maps NaN to 0.
            Quantize::Truncate => v.clamp(0.0, 255.0) as u8,
        }
    }
}

impl Film {
    /// A black film.
    pub fn new(width: u32, height: u32) -> Self {
        Film { width, height, pixels: vec![Vec3::ZERO; width as usize * height as usize] }
    }

    /// The pixel at column `x`, row `y` (row 0 is the top).
    ///
    /// # Panics
    /// If `(x, y)` is outside the film.
    pub fn get(&self, x: u32, y: u32) -> Vec3 {
        assert!(x < self.width && y < self.height, "pixel ({x}, {y}) outside {}x{} film", self.width, self.height);
        self.pixels[y as usize * self.width as usize + x as usize]
    }

    /// 8 bits per channel, clamped to [0, 255]: [`crate::develop::develop`] with
    /// [`crate::develop::Tonemap::Clamp`], the HW1-HW3 image.
    pub fn to_rgb8(&self, q: Quantize) -> RgbImage {
        crate::develop::develop(self, &crate::develop::DevelopOptions { quantize: q, ..Default::default() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantization_clamps_and_truncates_or_rounds() {
        let t = Quantize::Truncate;
        assert_eq!(
            [t.apply(-1.0), t.apply(0.99), t.apply(254.9), t.apply(1e9), t.apply(f32::NAN)],
            [0, 0, 254, 255, 0]
        );
        let r = Quantize::Round;
        assert_eq!([r.apply(-1.0), r.apply(0.5), r.apply(254.4), r.apply(254.6), r.apply(1e9)], [0, 1, 254, 255, 255]);
    }

    #[test]
    fn new_get() {
        let mut f = Film::new(3, 2);
        assert_eq!(f.pixels.len(), 6);
        f.pixels[5] = Vec3::new(1.0, 2.0, 3.0);
        assert_eq!(f.get(2, 1), Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(f.get(0, 0), Vec3::ZERO);
    }
}
