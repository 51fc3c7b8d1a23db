//! FLIP (NVIDIA's perceptual difference of two images, Andersson et al. 2020), as its reference
//! implementation computes it (the `nv-flip` crate): a per-pixel error in [0, 1] for how much a
//! viewer notices the difference at a typical monitor distance, its mean (the number people
//! quote beside PSNR; 0 for identical images) and the error map in the magma colour map.

use super::{ImageError, RgbImage};

/// The LDR-FLIP of an image against a reference.
#[derive(Debug, Clone, PartialEq)]
pub struct Flip {
    /// Mean FLIP error over the pixels.
    pub mean: f32,
    /// Per-pixel error, row-major.
    pub errors: Vec<f32>,
    pub width: u32,
    pub height: u32,
}

impl Flip {
    /// The error map in the magma colour map (black: no visible difference; yellow: the largest).
    pub fn heat_map(&self) -> RgbImage {
        let map = nv_flip::FlipImageFloat::with_data(self.width, self.height, &self.errors);
        let rgb = map.apply_color_lut(&nv_flip::magma_lut());
        RgbImage { width: self.width, height: self.height, data: rgb.to_vec() }
    }

    /// The map shrunk by a whole factor `f` (partial blocks at the right and bottom edges keep
    /// what they have), each block holding its largest error, so that one visible pixel still
    /// shows in a thumbnail. The mean stays the whole image's.
    pub fn shrink_max(&self, f: u32) -> Flip {
        let f = f.max(1);
        if f == 1 {
            return self.clone();
        }
        let (w, h) = (self.width.div_ceil(f), self.height.div_ceil(f));
        let mut errors = vec![0.0f32; (w * h) as usize];
        for (i, &e) in self.errors.iter().enumerate() {
            let (x, y) = (i as u32 % self.width, i as u32 / self.width);
            let block = &mut errors[((y / f) * w + x / f) as usize];
            *block = block.max(e);
        }
        Flip { mean: self.mean, errors, width: w, height: h }
    }
}

/// FLIP of `test` against `reference` (8-bit sRGB images of one size), at the implementation's
/// default viewing conditions (67 pixels per degree: a 0.7 m distance from a 24" 4K monitor).
pub fn flip(test: &RgbImage, reference: &RgbImage) -> Result<Flip, ImageError> {
    if (test.width, test.height) != (reference.width, reference.height) {
        return Err(ImageError::SizeMismatch { a: (test.width, test.height), b: (reference.width, reference.height) });
    }
    let (w, h) = (test.width, test.height);
    if w == 0 || h == 0 {
        return Ok(Flip { mean: 0.0, errors: Vec::new(), width: w, height: h });
    }
    let r = nv_flip::FlipImageRgb8::with_data(w, h, &reference.data);
    let t = nv_flip::FlipImageRgb8::with_data(w, h, &test.data);
    let map = nv_flip::flip(r, t, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    let errors = map.to_vec();
    let mean = (errors.iter().map(|&e| f64::from(e)).sum::<f64>() / errors.len() as f64) as f32;
    Ok(Flip { mean, errors, width: w, height: h })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identical_images_have_no_flip_error_and_different_ones_do() {
        let mut a = RgbImage::new(16, 12);
        for (i, v) in a.data.iter_mut().enumerate() {
            *v = (i * 7 % 251) as u8;
        }
        assert_eq!(flip(&a, &a).unwrap().mean, 0.0);
        let mut b = a.clone();
        for y in 0..6 {
            for x in 0..8 {
                b.put(x, y, [255, 0, 255]);
            }
        }
        let f = flip(&b, &a).unwrap();
        assert!(f.mean > 0.05, "{}", f.mean);
        // The error sits where the images differ.
        assert!(f.errors[0] > f.errors[(11 * 16 + 15) as usize]);
        assert_eq!(f.heat_map().data.len(), 16 * 12 * 3);
        assert!(flip(&a, &RgbImage::new(3, 3)).is_err());
        let small = f.shrink_max(3);
        assert_eq!((small.width, small.height), (6, 4));
        assert_eq!(
            small.errors[0],
            f.errors[..3].iter().chain(&f.errors[16..19]).chain(&f.errors[32..35]).fold(0.0f32, |m, &e| m.max(e))
        );
        assert_eq!(small.mean, f.mean);
    }
}
