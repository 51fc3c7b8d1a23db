//! Comparing images. [`compare`]: two 8-bit images by PSNR and the share of pixels that differ
//! by more than a threshold (PSNR averages away a small missing object; the share does not).
//! [`compare_float`]: two linear float images by their relative RMSE, which does not depend on
//! the scale the images are in.

use super::{ImageError, RgbImage, check_buffer};
use crate::film::Film;

/// The result of [`compare`].
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// `10 * log10(255^2 / mse)`; `f64::INFINITY` when identical.
    pub psnr_db: f64,
    /// Mean squared error over all `w * h * 3` 8-bit channel values.
    pub mse: f64,
    /// Share of pixels (0..=1) where any channel differs by more than
    /// `threshold` levels.
    pub differing_share: f64,
    /// The threshold used for `differing_share`.
    pub threshold: u8,
    /// Largest absolute channel difference.
    pub max_diff: u8,
    /// `(x, y)` of the first pixel (row-major) with `max_diff`; `(0, 0)` when
    /// identical.
    pub worst_pixel: (u32, u32),
}

impl Comparison {
    /// One line for humans, e.g. `PSNR 48.21 dB, 0.35% of pixels differ by
    /// more than 8 levels (max 37 at 120,44)`; PSNR reads `inf` if identical.
    pub fn summary(&self) -> String {
        let psnr = if self.psnr_db.is_finite() { format!("{:.2}", self.psnr_db) } else { "inf".to_string() };
        format!(
            "PSNR {psnr} dB, {:.2}% of pixels differ by more than {} levels (max {} at {},{})",
            self.differing_share * 100.0,
            self.threshold,
            self.max_diff,
            self.worst_pixel.0,
            self.worst_pixel.1
        )
    }
}

pub(super) fn check_pair(a: &RgbImage, b: &RgbImage) -> Result<(), ImageError> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(ImageError::SizeMismatch { a: (a.width, a.height), b: (b.width, b.height) });
    }
    check_buffer(a)?;
    check_buffer(b)
}

/// Maximum absolute channel difference of two pixels.
pub(super) fn pixel_diff(pa: &[u8], pb: &[u8]) -> u8 {
    pa.iter().zip(pb).map(|(&x, &y)| x.abs_diff(y)).max().unwrap_or(0)
}

/// Compares two images of the same size; `threshold` is in 8-bit levels.
pub fn compare(a: &RgbImage, b: &RgbImage, threshold: u8) -> Result<Comparison, ImageError> {
    check_pair(a, b)?;
    let mut sum_sq: u64 = 0;
    let mut differing: u64 = 0;
    let mut max_diff = 0;
    let mut worst = 0;
    for (i, (pa, pb)) in a.data.chunks_exact(3).zip(b.data.chunks_exact(3)).enumerate() {
        for (&x, &y) in pa.iter().zip(pb) {
            let d = u64::from(x.abs_diff(y));
            sum_sq += d * d;
        }
        let d = pixel_diff(pa, pb);
        if d > threshold {
            differing += 1;
        }
        if d > max_diff {
            max_diff = d;
            worst = i;
        }
    }
    let pixels = a.data.len() / 3;
    let (mse, differing_share) =
        if pixels == 0 { (0.0, 0.0) } else { (sum_sq as f64 / a.data.len() as f64, differing as f64 / pixels as f64) };
    let psnr_db = if mse == 0.0 { f64::INFINITY } else { 10.0 * (255.0 * 255.0 / mse).log10() };
    let w = a.width.max(1) as usize;
    Ok(Comparison {
        psnr_db,
        mse,
        differing_share,
        threshold,
        max_diff,
        worst_pixel: ((worst % w) as u32, (worst / w) as u32),
    })
}

/// The result of [`compare_float`], over the channel values finite in both images.
#[derive(Debug, Clone, PartialEq)]
pub struct FloatComparison {
    /// `sqrt(sum (a - b)^2 / sum b^2)`, `b` being the reference: the RMSE relative to the
    /// reference's RMS value, so the same for two images whatever unit they share. 0 when equal;
    /// infinite when the reference is black and the other image not.
    pub relative_rmse: f64,
    /// `sqrt(mean (a - b)^2)`, in the images' own units.
    pub rmse: f64,
    /// Channel values left out because they were NaN or infinite in either image.
    pub non_finite: u64,
    /// Mean luminance of the image under test over that of the reference.
    pub mean_ratio: f64,
    /// PSNR of the images averaged over blocks of 8x8 and of 16x16 pixels, radiance clamped to
    /// [0, 1] (peak 1): how far two renders of one scene agree in expectation, with most of
    /// their per-pixel sampling noise averaged away.
    pub block_psnr_8: f64,
    pub block_psnr_16: f64,
}

impl FloatComparison {
    /// One line for humans, e.g. `relative RMSE 0.012345 in linear space (RMSE 0.5678)`, followed
    /// by `, 3 non-finite values left out` when there were any.
    pub fn summary(&self) -> String {
        let mut s = format!("relative RMSE {:.6} in linear space (RMSE {:.6})", self.relative_rmse, self.rmse);
        if self.non_finite > 0 {
            s += &format!(", {} non-finite values left out", self.non_finite);
        }
        s
    }

    /// A second line, for sampled renders: `mean luminance ratio 1.0012, block PSNR 44.10 dB
    /// (8x8), 47.02 dB (16x16)`.
    pub fn agreement(&self) -> String {
        format!(
            "mean luminance ratio {:.4}, block PSNR {:.2} dB (8x8), {:.2} dB (16x16)",
            self.mean_ratio, self.block_psnr_8, self.block_psnr_16
        )
    }
}

/// Compares image `a` with the reference `b`, linear float images of the same size.
pub fn compare_float(a: &Film, b: &Film) -> Result<FloatComparison, ImageError> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(ImageError::SizeMismatch { a: (a.width, a.height), b: (b.width, b.height) });
    }
    super::check_film(a)?;
    super::check_film(b)?;
    let (mut sum_sq, mut sum_ref, mut n, mut non_finite) = (0.0f64, 0.0f64, 0u64, 0u64);
    for (pa, pb) in a.pixels.iter().zip(&b.pixels) {
        for (x, y) in pa.to_array().into_iter().zip(pb.to_array()) {
            if x.is_finite() && y.is_finite() {
                let d = f64::from(x) - f64::from(y);
                sum_sq += d * d;
                sum_ref += f64::from(y) * f64::from(y);
                n += 1;
            } else {
                non_finite += 1;
            }
        }
    }
    let rmse = if n == 0 { 0.0 } else { (sum_sq / n as f64).sqrt() };
    let relative_rmse = if sum_sq == 0.0 { 0.0 } else { (sum_sq / sum_ref).sqrt() };
    let mean_ratio = mean_luminance(a) / mean_luminance(b);
    let (block_psnr_8, block_psnr_16) = (block_psnr(a, b, 8), block_psnr(a, b, 16));
    Ok(FloatComparison { relative_rmse, rmse, non_finite, mean_ratio, block_psnr_8, block_psnr_16 })
}

/// Mean Rec. 709 luminance of the finite pixels.
pub fn mean_luminance(f: &Film) -> f64 {
    let (mut sum, mut n) = (0.0f64, 0u64);
    for p in &f.pixels {
        let y = 0.2126 * f64::from(p.x) + 0.7152 * f64::from(p.y) + 0.0722 * f64::from(p.z);
        if y.is_finite() {
            sum += y;
            n += 1;
        }
    }
    if n == 0 { 0.0 } else { sum / n as f64 }
}

/// PSNR (peak 1) of `a` against `b` after clamping to [0, 1] and averaging over `block` x
/// `block` pixel blocks (partial blocks at the edges count as they are); non-finite values count
/// as 0. The sizes must match.
pub fn block_psnr(a: &Film, b: &Film, block: u32) -> f64 {
    let (w, h) = (a.width, a.height);
    let (bw, bh) = (w.div_ceil(block) as usize, h.div_ceil(block) as usize);
    let means = |f: &Film| {
        let mut s = vec![[0.0f64; 3]; bw * bh];
        let mut n = vec![0u32; bw * bh];
        for y in 0..h {
            for x in 0..w {
                let k = (y / block) as usize * bw + (x / block) as usize;
                let p = f.pixels[(y * w + x) as usize].to_array();
                for c in 0..3 {
                    s[k][c] += if p[c].is_finite() { f64::from(p[c].clamp(0.0, 1.0)) } else { 0.0 };
                }
                n[k] += 1;
            }
        }
        s.iter().zip(&n).map(|(s, &n)| s.map(|v| v / f64::from(n.max(1)))).collect::<Vec<_>>()
    };
    let (ma, mb) = (means(a), means(b));
    let sq: f64 = ma.iter().zip(&mb).flat_map(|(x, y)| (0..3).map(move |c| (x[c] - y[c]).powi(2))).sum();
    let mse = sq / (3 * ma.len().max(1)) as f64;
    if mse == 0.0 { f64::INFINITY } else { -10.0 * mse.log10() }
}

#[cfg(test)]
mod tests {
    use super::super::testing::gradient;
    use super::*;

    #[test]
    fn compare_identical() {
        let a = gradient(5, 4);
        let c = compare(&a, &a.clone(), 8).unwrap();
        assert_eq!(c.psnr_db, f64::INFINITY);
        assert_eq!(c.mse, 0.0);
        assert_eq!(c.differing_share, 0.0);
        assert_eq!(c.max_diff, 0);
        assert_eq!(c.threshold, 8);
        assert_eq!(c.summary(), "PSNR inf dB, 0.00% of pixels differ by more than 8 levels (max 0 at 0,0)");
    }

    #[test]
    fn compare_known_mse() {
        let a = RgbImage::new(1, 1);
        let mut b = RgbImage::new(1, 1);
        b.put(0, 0, [255, 0, 0]);
        let c = compare(&a, &b, 8).unwrap();
        assert!((c.mse - 255.0 * 255.0 / 3.0).abs() < 1e-9);
        assert!((c.psnr_db - 10.0 * 3f64.log10()).abs() < 1e-9);
        assert!((c.psnr_db - 4.771).abs() < 1e-3);
        assert_eq!(c.differing_share, 1.0);
        assert_eq!(c.max_diff, 255);
        assert_eq!(c.worst_pixel, (0, 0));
        assert_eq!(c.summary(), "PSNR 4.77 dB, 100.00% of pixels differ by more than 8 levels (max 255 at 0,0)");
    }

    #[test]
    fn differing_share_counts_pixels_and_respects_threshold() {
        let a = RgbImage::new(2, 2);
        let mut b = RgbImage::new(2, 2);
        b.put(0, 0, [9, 9, 0]); // two channels over the threshold: one pixel
        b.put(1, 0, [0, 0, 8]); // exactly at the threshold: not counted
        let c = compare(&a, &b, 8).unwrap();
        assert_eq!(c.differing_share, 0.25);
        assert_eq!(c.max_diff, 9);
        assert_eq!(c.worst_pixel, (0, 0));

        // Worst pixel is the first one with the maximum, in row-major order.
        b.put(1, 1, [0, 20, 0]);
        b.put(0, 1, [20, 0, 0]);
        let c = compare(&a, &b, 8).unwrap();
        assert_eq!(c.differing_share, 0.75);
        assert_eq!((c.max_diff, c.worst_pixel), (20, (0, 1)));

        // Threshold 0 counts every differing pixel.
        assert_eq!(compare(&a, &b, 0).unwrap().differing_share, 1.0);
    }

    #[test]
    fn float_comparison_is_relative_and_leaves_out_non_finite_values() {
        use glam::Vec3;
        let film =
            |v: &[f32]| Film { width: v.len() as u32, height: 1, pixels: v.iter().map(|&x| Vec3::splat(x)).collect() };
        let (a, b) = (film(&[1.0, 2.0, 3.0]), film(&[1.0, 2.0, 2.0]));
        let c = compare_float(&a, &a).unwrap();
        assert_eq!((c.relative_rmse, c.rmse, c.non_finite), (0.0, 0.0, 0));
        let c = compare_float(&a, &b).unwrap();
        // sum (a - b)^2 = 3 (one per channel of the last pixel), sum b^2 = 3 * (1 + 4 + 4).
        assert!((c.relative_rmse - (3.0f64 / 27.0).sqrt()).abs() < 1e-12, "{c:?}");
        assert!((c.rmse - (3.0f64 / 9.0).sqrt()).abs() < 1e-12, "{c:?}");
        // The same images in other units: the same relative RMSE.
        let scaled = |f: &Film| Film { pixels: f.pixels.iter().map(|p| *p * 255.0).collect(), ..f.clone() };
        let s = compare_float(&scaled(&a), &scaled(&b)).unwrap();
        assert!((s.relative_rmse - c.relative_rmse).abs() < 1e-9);
        assert_eq!(c.summary(), "relative RMSE 0.333333 in linear space (RMSE 0.577350)");

        let mut bad = a.clone();
        bad.pixels[2] = Vec3::new(f32::NAN, f32::INFINITY, 2.0);
        let c = compare_float(&bad, &b).unwrap();
        assert_eq!((c.relative_rmse, c.non_finite), (0.0, 2));
        assert!(c.summary().ends_with(", 2 non-finite values left out"), "{}", c.summary());
        assert_eq!(compare_float(&a, &film(&[0.0; 3])).unwrap().relative_rmse, f64::INFINITY);
        assert_eq!(compare_float(&film(&[0.0; 3]), &film(&[0.0; 3])).unwrap().relative_rmse, 0.0);
        let err = compare_float(&a, &film(&[1.0; 2])).unwrap_err();
        assert_eq!(err.to_string(), "image size mismatch: 3x1 vs 2x1");
    }
}
