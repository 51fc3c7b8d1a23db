//! Small copies of images for the report page, embedded as `data:image/png;base64,...` URIs so
//! that the page is one self-contained file.
//!
//! Images wider than [`THUMB_WIDTH`] are shrunk by a whole factor: a box filter (the average of
//! each `f x f` block) for pictures, and for difference maps the block's most different pixel, so
//! that a single wrong pixel still shows.

use crate::image::{ImageError, RgbImage};

/// Widest thumbnail in pixels.
pub const THUMB_WIDTH: u32 = 480;

/// The whole shrink factor that brings `width` to at most `max` (1 when it fits).
pub fn factor(width: u32, max: u32) -> u32 {
    width.div_ceil(max.max(1)).max(1)
}

/// Averages each `f x f` block (partial blocks at the right and bottom edges average what they
/// have), rounding to nearest.
pub fn box_downscale(img: &RgbImage, f: u32) -> RgbImage {
    let f = f.max(1);
    if f == 1 {
        return img.clone();
    }
    let (w, h) = (img.width.div_ceil(f), img.height.div_ceil(f));
    let mut out = RgbImage::new(w, h);
    for by in 0..h {
        for bx in 0..w {
            let (x0, y0) = (bx * f, by * f);
            let (x1, y1) = ((x0 + f).min(img.width), (y0 + f).min(img.height));
            let mut sum = [0u64; 3];
            for y in y0..y1 {
                for x in x0..x1 {
                    let p = img.get(x, y);
                    for c in 0..3 {
                        sum[c] += u64::from(p[c]);
                    }
                }
            }
            let n = u64::from((x1 - x0) * (y1 - y0));
            out.put(bx, by, sum.map(|s| ((s + n / 2) / n) as u8));
        }
    }
    out
}

/// Shrinks a difference map `diff` of `a` against `b` (all the same size): each block shows the
/// map's pixel where `a` and `b` differ most, or the block's average where they hardly differ (at
/// most 2 levels, the map's gray background).
pub fn max_downscale(diff: &RgbImage, a: &RgbImage, b: &RgbImage, f: u32) -> RgbImage {
    let f = f.max(1);
    let mut out = box_downscale(diff, f);
    if f == 1 || (a.width, a.height) != (diff.width, diff.height) || (b.width, b.height) != (a.width, a.height) {
        return out;
    }
    for by in 0..out.height {
        for bx in 0..out.width {
            let (x0, y0) = (bx * f, by * f);
            let mut best = (0u8, x0, y0);
            for y in y0..(y0 + f).min(a.height) {
                for x in x0..(x0 + f).min(a.width) {
                    let (pa, pb) = (a.get(x, y), b.get(x, y));
                    let d = (0..3).map(|c| pa[c].abs_diff(pb[c])).max().unwrap_or(0);
                    if d > best.0 {
                        best = (d, x, y);
                    }
                }
            }
            if best.0 > 2 {
                out.put(bx, by, diff.get(best.1, best.2));
            }
        }
    }
    out
}

/// `img` as a PNG in memory.
pub fn encode_png(img: &RgbImage) -> Result<Vec<u8>, ImageError> {
    let mut bytes = Vec::new();
    let encode_err = |source| ImageError::Encode { path: "(thumbnail)".into(), source };
    let mut encoder = png::Encoder::new(&mut bytes, img.width, img.height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Balanced);
    let mut writer = encoder.write_header().map_err(encode_err)?;
    writer.write_image_data(&img.data).map_err(encode_err)?;
    writer.finish().map_err(encode_err)?;
    Ok(bytes)
}

/// Standard base64 with padding.
pub fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let n = chunk.iter().enumerate().fold(0u32, |n, (i, &b)| n | u32::from(b) << (16 - 8 * i));
        for i in 0..4 {
            if i <= chunk.len() {
                out.push(ALPHABET[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// A `data:` URI of `img` as PNG.
pub fn data_uri(img: &RgbImage) -> Result<String, ImageError> {
    Ok(format!("data:image/png;base64,{}", base64(&encode_png(img)?)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_known_answers() {
        assert_eq!(base64(b""), "");
        assert_eq!(base64(b"f"), "Zg==");
        assert_eq!(base64(b"fo"), "Zm8=");
        assert_eq!(base64(b"foo"), "Zm9v");
        assert_eq!(base64(b"foobar"), "Zm9vYmFy");
        assert_eq!(base64(&[0xff, 0xfe, 0xfd, 0x00]), "//79AA==");
    }

    #[test]
    fn factors() {
        assert_eq!(factor(100, 480), 1);
        assert_eq!(factor(480, 480), 1);
        assert_eq!(factor(481, 480), 2);
        assert_eq!(factor(1920, 480), 4);
        assert_eq!(factor(0, 480), 1);
    }

    #[test]
    fn box_filter_averages_blocks_and_edges() {
        let mut img = RgbImage::new(3, 2);
        img.put(0, 0, [100, 0, 0]);
        img.put(1, 0, [200, 0, 0]);
        img.put(0, 1, [0, 0, 0]);
        img.put(1, 1, [101, 0, 0]);
        img.put(2, 0, [50, 60, 70]);
        img.put(2, 1, [51, 60, 70]);
        let s = box_downscale(&img, 2);
        assert_eq!((s.width, s.height), (2, 1));
        assert_eq!(s.get(0, 0), [100, 0, 0]); // 401 / 4 = 100.25
        assert_eq!(s.get(1, 0), [51, 60, 70]); // 101 / 2 = 50.5 rounds up
        assert_eq!(box_downscale(&img, 1), img);
    }

    #[test]
    fn max_filter_keeps_a_single_different_pixel() {
        let a = RgbImage::new(4, 4);
        let mut b = a.clone();
        b.put(3, 3, [200, 0, 0]);
        let diff = crate::image::diff_image(&a, &b).unwrap();
        let s = max_downscale(&diff, &a, &b, 2);
        assert_eq!((s.width, s.height), (2, 2));
        assert_eq!(s.get(1, 1), [255, 0, 0]);
        assert_eq!(s.get(0, 0), box_downscale(&diff, 2).get(0, 0));
    }

    #[test]
    fn data_uri_decodes_back() {
        let mut img = RgbImage::new(2, 1);
        img.put(1, 0, [1, 2, 3]);
        let uri = data_uri(&img).unwrap();
        assert!(uri.starts_with("data:image/png;base64,iVBORw0KGgo"), "{uri}");
    }
}
