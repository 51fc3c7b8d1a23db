//! Mip pyramids of image textures, for `Interpolation` `trilinear` (`FORMAT-HW4-6.md` section
//! 1.8): the image itself (level 0) and ever smaller copies of it, each a box-filtered halving
//! of the one before (2x2 texels to one for even sizes, as the course's students did), down to
//! 1x1 ([`MipPyramid`]); and the lookup that blends two levels by a footprint
//! ([`MipPyramid::trilinear`]).
//!
//! - **Sizes.** Level k+1 is `max(1, floor(w/2)) x max(1, floor(h/2))` of level k's `w x h`. A
//!   texel of level k+1 averages the part of level k that its square of uv covers: two texels
//!   along an even dimension, and `w / floor(w/2)` texels (2.5 for 5, 3 for 3) along an odd one,
//!   the texel cut in two giving half of itself to each side. Every level therefore keeps the
//!   image's mean exactly (up to float rounding), whatever its size, and no texel is counted
//!   twice (repeating an edge texel to pad an odd size would weigh that edge more).
//! - **Texels.** Levels 1 and up are stored as linear `f32` RGB (an [`Image`] of
//!   [`Texels::Hdr`]) for 8-bit and HDR images alike: a box filter's averages of 0-255
//!   texels are fractions, and rounding them to bytes at every level would move the mean by up
//!   to half a level per level (a drift the mean-preservation above rules out); floats also let
//!   one lookup serve both kinds. The cost is memory: 4 bytes per channel against 1, on a third
//!   of the image's texel count (levels 1 and up), so 4/3 of an 8-bit image's own bytes more.
//!   Level 0 is the shared image itself, never copied.
//! - **Lookup.** With `lambda = log2(footprint in texels of level 0)`: at most 0, the bilinear
//!   lookup of level 0; beyond the last level, that level (1x1: the image's mean); between, the
//!   bilinear lookups of levels `floor(lambda)` and `floor(lambda) + 1` blended by `lambda`'s
//!   fraction.
//! - **Texel centres.** Every level is read with its texels' values at their centres (texel i
//!   of a level of width w at u = (i + 0.5) / w), which is what a box filter of nearest texels
//!   converges to; not with the course's bilinear convention (texel i's value at u = i / w,
//!   section 1.2), which `Interpolation` `bilinear` keeps because the references were made with
//!   it. No course reference of a trilinear map exists to match (section 1.8), and the course's
//!   convention shifts each level by half of its own texel (2^(k-1) texels of the image at
//!   level k), a shift that grows with the level. Measured on `tests/scenes/trilinear_plane.json`
//!   (a 2-texel checkerboard floor to the horizon, 1 sample against 256 samples of nearest
//!   lookups): 17.3 dB with centred texels at every level, 12.3 dB centring levels 1 and up only,
//!   10.7 dB with the course's convention at every level; 9.0 dB for nearest lookups. So a
//!   trilinear map seen up close is its bilinear map moved by half a texel.

use super::image::{Image, Texels};
use glam::{Vec2, Vec3};

/// The levels of an image's mip pyramid below the image itself: level 1 (half the size) to the
/// last (1x1). Level 0 is the image the pyramid was built from, which lookups are given.
#[derive(Clone, PartialEq)]
pub struct MipPyramid {
    /// Levels 1, 2, ..., each of [`Texels::Hdr`] texels.
    levels: Vec<Image>,
}

impl std::fmt::Debug for MipPyramid {
    /// The sizes, not the texels.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let sizes: Vec<String> = self.levels.iter().map(|l| format!("{}x{}", l.width, l.height)).collect();
        write!(f, "MipPyramid(1..: {})", sizes.join(" "))
    }
}

impl MipPyramid {
    /// The pyramid of `image`, down to 1x1.
    pub fn new(image: &Image) -> MipPyramid {
        let base: Vec<Vec3> = (0..image.height as i64)
            .flat_map(|y| (0..image.width as i64).map(move |x| (x, y)))
            .map(|(x, y)| image.texel(x, y))
            .collect();
        let mut levels: Vec<Image> = Vec::new();
        let (mut w, mut h) = (image.width, image.height);
        while w > 1 || h > 1 {
            let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
            let src = match levels.last() {
                Some(Image { texels: Texels::Hdr(t), .. }) => t.as_slice(),
                _ => base.as_slice(),
            };
            let texels = halve(src, (w, h), (nw, nh));
            (w, h) = (nw, nh);
            levels.push(Image { width: w, height: h, texels: Texels::Hdr(texels) });
        }
        MipPyramid { levels }
    }

    /// How many levels there are, the image itself (level 0) included.
    pub fn len(&self) -> usize {
        self.levels.len() + 1
    }

    /// Whether the pyramid has only level 0 (a 1x1 image).
    pub fn is_empty(&self) -> bool {
        self.levels.is_empty()
    }

    /// Level `k` (0: `base`, the image the pyramid was built from), clamped to the last.
    pub fn level<'a>(&'a self, base: &'a Image, k: usize) -> &'a Image {
        match k {
            0 => base,
            _ => &self.levels[(k - 1).min(self.levels.len() - 1)],
        }
    }

    /// The level of detail of a footprint of `footprint` uv units (the side of a square of uv
    /// the lookup should average) on `base`: log2 of its size in texels of level 0, the geometric
    /// mean of the image's two sides measuring a texel. `-inf` for no footprint.
    #[inline]
    pub fn lod(base: &Image, footprint: f32) -> f32 {
        let texels = footprint * ((base.width as f32) * (base.height as f32)).sqrt();
        if texels > 0.0 { texels.log2() } else { f32::NEG_INFINITY }
    }

    /// The value at `uv` of `base`, averaged over a footprint of `footprint` uv units: the
    /// bilinear lookups of the two levels around [`MipPyramid::lod`], blended (see the module
    /// doc); the bilinear lookup of `base` (texels at their centres) for a footprint of at most
    /// a texel.
    pub fn trilinear(&self, base: &Image, uv: Vec2, footprint: f32) -> Vec3 {
        let lambda = Self::lod(base, footprint);
        // NaN (a footprint that is NaN) reads level 0 too.
        if lambda.is_nan() || lambda <= 0.0 {
            return centred(base, uv);
        }
        let last = self.levels.len();
        if lambda >= last as f32 {
            return centred(self.level(base, last), uv);
        }
        let k = lambda as usize;
        let t = lambda - k as f32;
        let (a, b) = (centred(self.level(base, k), uv), centred(self.level(base, k + 1), uv));
        a * (1.0 - t) + b * t
    }
}

/// The bilinear lookup of `img` at `uv` with texel centres at half-integer texel coordinates:
/// the course's lookup ([`Image::bilinear`], texel i's value at x = i) half a texel on.
#[inline]
fn centred(img: &Image, uv: Vec2) -> Vec3 {
    img.bilinear(uv - Vec2::new(0.5 / img.width as f32, 0.5 / img.height as f32))
}

/// A `w x h` image (row-major) box-filtered to `nw x nh` (each at most the old size): every new
/// texel the mean of the old ones under its square of uv, texels cut by a square's edge counted
/// by the part inside. Rows first, then columns (the filter is separable).
fn halve(src: &[Vec3], (w, h): (u32, u32), (nw, nh): (u32, u32)) -> Vec<Vec3> {
    let (cols, rows) = (taps(w, nw), taps(h, nh));
    let (w, nw) = (w as usize, nw as usize);
    // Along rows: (w x h) -> (nw x h).
    let narrow: Vec<Vec3> = (0..h as usize)
        .flat_map(|y| {
            let row = &src[y * w..(y + 1) * w];
            cols.iter().map(move |t| t.iter().map(|&(x, k)| row[x] * k).sum::<Vec3>())
        })
        .collect();
    // Along columns: (nw x h) -> (nw x nh).
    rows.iter()
        .flat_map(|t| {
            let narrow = &narrow;
            (0..nw).map(move |x| t.iter().map(|&(y, k)| narrow[y * nw + x] * k).sum::<Vec3>())
        })
        .collect()
}

/// For each of `n` new texels along a side of `m` old ones (`n <= m`), the old texels under it
/// and their weights: the share of the new texel's span `[i m/n, (i+1) m/n)` each covers.
fn taps(m: u32, n: u32) -> Vec<Vec<(usize, f32)>> {
    let scale = f64::from(m) / f64::from(n);
    (0..n)
        .map(|i| {
            let (lo, hi) = (f64::from(i) * scale, f64::from(i + 1) * scale);
            let first = lo.floor() as usize;
            let last = (hi.ceil() as usize).min(m as usize);
            (first..last)
                .filter_map(|j| {
                    let cover = hi.min(j as f64 + 1.0) - lo.max(j as f64);
                    (cover > 0.0).then_some((j, (cover / scale) as f32))
                })
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ldr(w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 3]) -> Image {
        let texels = (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).map(|(x, y)| f(x, y)).collect();
        Image { width: w, height: h, texels: Texels::Ldr(texels) }
    }

    fn mean(img: &Image) -> Vec3 {
        let n = (img.width * img.height) as f64;
        let mut s = [0f64; 3];
        for y in 0..img.height as i64 {
            for x in 0..img.width as i64 {
                let t = img.texel(x, y);
                s = [s[0] + t.x as f64, s[1] + t.y as f64, s[2] + t.z as f64];
            }
        }
        Vec3::new((s[0] / n) as f32, (s[1] / n) as f32, (s[2] / n) as f32)
    }

    fn sizes(p: &MipPyramid, base: &Image) -> Vec<(u32, u32)> {
        (0..p.len()).map(|k| p.level(base, k)).map(|l| (l.width, l.height)).collect()
    }

    #[test]
    fn a_constant_image_stays_constant_at_every_level() {
        for (w, h) in [(8, 8), (7, 5), (1, 6), (13, 1), (3, 3)] {
            let img = ldr(w, h, |_, _| [200, 17, 3]);
            let p = MipPyramid::new(&img);
            for k in 0..p.len() {
                let l = p.level(&img, k);
                for y in 0..l.height as i64 {
                    for x in 0..l.width as i64 {
                        let d = (l.texel(x, y) - Vec3::new(200.0, 17.0, 3.0)).abs().max_element();
                        assert!(d < 1e-4, "{w}x{h} level {k} texel {x},{y}: off by {d}");
                    }
                }
            }
        }
    }

    #[test]
    fn power_of_two_levels_are_2x2_means_down_to_1x1() {
        let img = ldr(8, 4, |x, y| [(x * 31 + y * 7) as u8, (x * y * 5) as u8, if (x + y) % 2 == 0 { 255 } else { 0 }]);
        let p = MipPyramid::new(&img);
        assert_eq!(sizes(&p, &img), vec![(8, 4), (4, 2), (2, 1), (1, 1)]);
        // Level 1's texel (1, 0) is the mean of level 0's (2..4, 0..2).
        let want = (img.texel(2, 0) + img.texel(3, 0) + img.texel(2, 1) + img.texel(3, 1)) / 4.0;
        assert!((p.level(&img, 1).texel(1, 0) - want).abs().max_element() < 1e-4);
        // The mean is every level's mean, and the last level is the mean itself.
        let m = mean(&img);
        for k in 0..p.len() {
            assert!((mean(p.level(&img, k)) - m).abs().max_element() < 1e-3, "level {k}");
        }
        assert_eq!(p.level(&img, 99), p.level(&img, 3));
    }

    #[test]
    fn odd_sizes_weigh_the_cut_texel_half_to_each_side() {
        // One row of 5: new texel 0 covers old 0, 1 and half of 2 (2.5 texels).
        let img = ldr(5, 1, |x, _| [(x * 50) as u8, 0, 0]);
        let p = MipPyramid::new(&img);
        assert_eq!(sizes(&p, &img), vec![(5, 1), (2, 1), (1, 1)]);
        let l1 = p.level(&img, 1);
        assert!((l1.texel(0, 0).x - (0.0 + 50.0 + 50.0) / 2.5).abs() < 1e-4, "{}", l1.texel(0, 0));
        assert!((l1.texel(1, 0).x - (50.0 + 150.0 + 200.0) / 2.5).abs() < 1e-4, "{}", l1.texel(1, 0));
        // Odd sizes keep the mean too, every level, both dimensions.
        for (w, h) in [(7, 5), (3, 9), (17, 2), (1, 3)] {
            let img = ldr(w, h, |x, y| [(x * 37 + y * 11) as u8, (x * x + 3 * y) as u8, (y * 40) as u8]);
            let p = MipPyramid::new(&img);
            assert_eq!(sizes(&p, &img).last(), Some(&(1, 1)), "{w}x{h}");
            for k in 0..p.len() {
                assert!((mean(p.level(&img, k)) - mean(&img)).abs().max_element() < 1e-3, "{w}x{h} level {k}");
            }
        }
        // A 1x1 image is its own pyramid.
        let one = ldr(1, 1, |_, _| [1, 2, 3]);
        assert!(MipPyramid::new(&one).is_empty());
    }

    #[test]
    fn lookups_blend_the_two_levels_around_the_footprint() {
        // A 4x4 checkerboard of single texels: level 0 alternates, level 1 is 2x2 grey, 2 is 1x1.
        let img = ldr(4, 4, |x, y| if (x + y) % 2 == 0 { [255; 3] } else { [0; 3] });
        let p = MipPyramid::new(&img);
        // At texel (1, 2)'s centre: level 0 reads it alone (black), level 1 reads grey.
        let uv = Vec2::new(1.5 / 4.0, 2.5 / 4.0);
        assert_eq!(centred(&img, uv), Vec3::ZERO);
        // No footprint, or at most a texel: the bilinear lookup of the image, texels at their
        // centres (the course's lookup half a texel on).
        for f in [0.0, -1.0, f32::NAN, 0.25] {
            assert_eq!(p.trilinear(&img, uv, f), Vec3::ZERO, "{f}");
        }
        assert_eq!(p.trilinear(&img, uv, 0.0), img.bilinear(Vec2::new(0.25, 0.5)));
        // Between two texel centres, half of each.
        let c = p.trilinear(&img, Vec2::new(2.0 / 4.0, 2.5 / 4.0), 0.0);
        assert!((c - Vec3::splat(127.5)).abs().max_element() < 1e-3, "{c}");
        // Two texels (lambda 1): level 1 alone, grey.
        let c = p.trilinear(&img, uv, 0.5);
        assert!((c - Vec3::splat(127.5)).abs().max_element() < 1e-3, "{c}");
        // Half way between a texel and two: half of each level.
        let c = p.trilinear(&img, uv, 0.25 * 2f32.sqrt());
        let want = Vec3::splat(127.5 * 0.5);
        assert!((c - want).abs().max_element() < 1e-2, "{c} vs {want}");
        // Far past the last level: the mean.
        assert!((p.trilinear(&img, uv, 1e6) - Vec3::splat(127.5)).abs().max_element() < 1e-3);
        assert!((MipPyramid::lod(&img, 0.25) - 0.0).abs() < 1e-6);
        assert!((MipPyramid::lod(&img, 1.0) - 2.0).abs() < 1e-6);
    }
}
