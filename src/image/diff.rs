//! Difference heat maps: where two 8-bit images differ, and by how much, as a picture.

use super::compare::{check_pair, pixel_diff};
use super::{ImageError, RgbImage};

/// Colour ramp stops (difference in levels, colour). Blue is reached at 8
/// levels, the CLI's threshold, so anything bluer than blue is "within
/// tolerance"; red means 64 levels or more.
const RAMP: [(u8, [u8; 3]); 5] =
    [(0, [0, 0, 0]), (8, [0, 0, 255]), (16, [0, 255, 0]), (32, [255, 255, 0]), (64, [255, 0, 0])];

/// Differences at or below this many levels are drawn as a dim gray copy of
/// the first image instead of on the ramp.
const DIM_LIMIT: u8 = 2;

fn ramp(d: u8) -> [u8; 3] {
    for pair in RAMP.windows(2) {
        let ((d0, c0), (d1, c1)) = (pair[0], pair[1]);
        if d <= d1 {
            let t = i32::from(d - d0);
            let span = i32::from(d1 - d0);
            return std::array::from_fn(|k| {
                let (lo, hi) = (i32::from(c0[k]), i32::from(c1[k]));
                (lo + (hi - lo) * t / span) as u8
            });
        }
    }
    RAMP[RAMP.len() - 1].1
}

/// A difference heat map the size of the inputs: per pixel the maximum
/// channel `|a - b|` on a colour ramp (black at 0 -> blue at 8 -> green at 16
/// -> yellow at 32 -> red at >= 64 levels). Pixels that differ by at most 2
/// levels show a dim gray copy of `a` (luma / 4) so the picture stays
/// recognisable.
pub fn diff_image(a: &RgbImage, b: &RgbImage) -> Result<RgbImage, ImageError> {
    check_pair(a, b)?;
    let mut data = Vec::with_capacity(a.data.len());
    for (pa, pb) in a.data.chunks_exact(3).zip(b.data.chunks_exact(3)) {
        let d = pixel_diff(pa, pb);
        if d <= DIM_LIMIT {
            // Rec. 709 luma weights in 1/1024ths, then quartered.
            let luma = (218 * u32::from(pa[0]) + 732 * u32::from(pa[1]) + 74 * u32::from(pa[2])) / 1024;
            let g = (luma / 4) as u8;
            data.extend_from_slice(&[g, g, g]);
        } else {
            data.extend_from_slice(&ramp(d));
        }
    }
    Ok(RgbImage { width: a.width, height: a.height, data })
}

#[cfg(test)]
mod tests {
    use super::super::compare::compare;
    use super::super::testing::gradient;
    use super::*;

    #[test]
    fn size_mismatch_is_an_error() {
        let (a, b) = (RgbImage::new(4, 3), RgbImage::new(3, 4));
        let err = compare(&a, &b, 8).unwrap_err();
        assert!(matches!(err, ImageError::SizeMismatch { .. }), "{err:?}");
        assert_eq!(err.to_string(), "image size mismatch: 4x3 vs 3x4");
        assert!(diff_image(&a, &b).is_err());
    }

    #[test]
    fn diff_image_colours() {
        let a = gradient(6, 5);
        let d = diff_image(&a, &a).unwrap();
        assert_eq!((d.width, d.height, d.data.len()), (6, 5, 90));
        for px in d.data.chunks_exact(3) {
            assert_ne!(px, [255, 0, 0]);
            assert!(px[0] == px[1] && px[1] == px[2] && px[0] < 64, "{px:?}");
        }

        let mut b = a.clone();
        b.put(0, 0, [a.get(0, 0)[0].wrapping_add(128), 0, 0]);
        let mut c = a.clone();
        let p = a.get(1, 0);
        c.put(1, 0, [p[0], p[1], p[2] ^ 8]); // 8 levels -> pure blue
        let d = diff_image(&a, &b).unwrap();
        assert_eq!(d.get(0, 0), [255, 0, 0]);
        assert_eq!(diff_image(&a, &c).unwrap().get(1, 0), [0, 0, 255]);
        assert_eq!(ramp(3), [0, 0, 95]);
        assert_eq!(ramp(16), [0, 255, 0]);
        assert_eq!(ramp(32), [255, 255, 0]);
        assert_eq!(ramp(64), [255, 0, 0]);
        assert_eq!(ramp(255), [255, 0, 0]);
    }
}
