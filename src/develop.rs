//! Developing a [`Film`] into an 8-bit image: a tone map takes linear radiance to display values,
//! then [`Quantize`] takes those to 8-bit levels. The PNG writer uses this; the float writers
//! (EXR, HDR, PFM) write the film as it is.
//!
//! Today's one operator is [`Tonemap::Clamp`], the HW1-HW3 path: film values are already in 8-bit
//! levels, so they are clamped to [0, 255] and quantized, with no gamma. HW5's operators
//! (Photographic, Filmic, ACES: `../shared/FORMAT-HW4-6.md` section 2.2) join [`Tonemap`] as
//! variants; they need statistics of the whole film (the log-average luminance, a percentile for
//! the burn), which is why [`develop`] takes the film rather than one pixel at a time.

use crate::film::{Film, Quantize};
use crate::image::RgbImage;

/// How linear radiance becomes display values before quantization. A closed set: each operator
/// is a variant, matched exhaustively by [`develop`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Tonemap {
    /// No tone map: the film's values are 8-bit levels, clamped to [0, 255] (HW1-HW3).
    #[default]
    Clamp,
}

/// Everything [`develop`] needs besides the film.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DevelopOptions {
    pub tonemap: Tonemap,
    pub quantize: Quantize,
}

/// The film as an 8-bit RGB image. With the default options this is the HW1-HW3 image, byte for
/// byte what glint has always written: each channel clamped to [0, 255] and truncated (NaN -> 0).
pub fn develop(film: &Film, opts: &DevelopOptions) -> RgbImage {
    let mut img = RgbImage::new(film.width, film.height);
    match opts.tonemap {
        Tonemap::Clamp => {
            let q = opts.quantize;
            for (out, p) in img.data.chunks_exact_mut(3).zip(&film.pixels) {
                out.copy_from_slice(&[q.apply(p.x), q.apply(p.y), q.apply(p.z)]);
            }
        }
    }
    img
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn film(values: &[[f32; 3]]) -> Film {
        Film { width: values.len() as u32, height: 1, pixels: values.iter().map(|&v| Vec3::from(v)).collect() }
    }

    #[test]
    fn clamp_truncates_by_default_and_rounds_when_asked() {
        let f = film(&[[-1.0, 0.99, 254.9], [255.5, 1e9, f32::NAN], [f32::INFINITY, f32::NEG_INFINITY, 127.5]]);
        let img = develop(&f, &DevelopOptions::default());
        assert_eq!((img.width, img.height), (3, 1));
        assert_eq!(img.data, [0, 0, 254, 255, 255, 0, 255, 0, 127]);
        let round = DevelopOptions { quantize: Quantize::Round, ..Default::default() };
        assert_eq!(develop(&f, &round).data, [0, 1, 255, 255, 255, 0, 255, 0, 128]);
    }

    #[test]
    fn to_rgb8_is_the_clamp_development() {
        let f = Film {
            width: 4,
            height: 3,
            pixels: (0..12).map(|i| Vec3::new(i as f32 * 23.7, 300.0 - i as f32 * 31.1, i as f32 * 0.5)).collect(),
        };
        for q in [Quantize::Truncate, Quantize::Round] {
            let opts = DevelopOptions { tonemap: Tonemap::Clamp, quantize: q };
            let img = develop(&f, &opts);
            assert_eq!(f.to_rgb8(q), img);
            for (i, p) in f.pixels.iter().enumerate() {
                assert_eq!(img.get(i as u32 % 4, i as u32 / 4), [q.apply(p.x), q.apply(p.y), q.apply(p.z)]);
            }
        }
    }
}
