//! Rectangles of an image's pixels: the part of a frame one render makes
//! ([`crate::render::render_region`]), and how a frame is split into such parts for several
//! machines ([`Region::split`]).

use crate::render::TILE;

/// The pixels of columns `x0..x1` and rows `y0..y1` (row 0 is the top).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Region {
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
}

impl Region {
    /// The whole of a `width` x `height` image.
    pub fn full(width: u32, height: u32) -> Region {
        Region { x0: 0, y0: 0, x1: width, y1: height }
    }

    pub fn width(&self) -> u32 {
        self.x1.saturating_sub(self.x0)
    }

    pub fn height(&self) -> u32 {
        self.y1.saturating_sub(self.y0)
    }

    /// How many pixels it holds.
    pub fn pixels(&self) -> u64 {
        u64::from(self.width()) * u64::from(self.height())
    }

    /// Whether it holds at least one pixel and lies inside a `width` x `height` image.
    pub fn is_within(&self, width: u32, height: u32) -> bool {
        self.x0 < self.x1 && self.y0 < self.y1 && self.x1 <= width && self.y1 <= height
    }

    /// The pixels both hold (an empty region when none).
    pub fn intersection(&self, other: &Region) -> Region {
        let (x0, y0) = (self.x0.max(other.x0), self.y0.max(other.y0));
        Region { x0, y0, x1: self.x1.min(other.x1).max(x0), y1: self.y1.min(other.y1).max(y0) }
    }

    /// Whether they share a pixel.
    pub fn overlaps(&self, other: &Region) -> bool {
        self.intersection(other).pixels() > 0
    }

    /// The pixels that samples of the pixels from `from` up to `to` reach with a filter
    /// `margin` pixels wide beyond their own pixel, inside a `w` x `h` image.
    pub(crate) fn reaching(from: (u32, u32), to: (u32, u32), margin: i64, (w, h): (u32, u32)) -> Region {
        let m = u32::try_from(margin.max(0)).unwrap_or(u32::MAX);
        Region {
            x0: from.0.saturating_sub(m),
            y0: from.1.saturating_sub(m),
            x1: to.0.saturating_add(m).min(w),
            y1: to.1.saturating_add(m).min(h),
        }
    }

    /// A `width` x `height` image split into at most `n` regions (fewer when it has fewer
    /// [`TILE`]-pixel tiles than that), row by row from the top: a grid of `rows` x `cols` with
    /// `rows * cols = n`, as square as `n`'s divisors allow, the longer side of the image cut
    /// more often, every cut on a tile boundary (so that no tile is rendered twice by regions of
    /// a box-filtered frame). The regions cover the image and do not overlap.
    pub fn split(width: u32, height: u32, n: u32) -> Vec<Region> {
        let n = n.max(1);
        let few = (1..=n).rev().find(|r| n.is_multiple_of(*r) && r * r <= n).unwrap_or(1);
        let (mut rows, mut cols) = if height > width { (n / few, few) } else { (few, n / few) };
        rows = rows.min(height.div_ceil(TILE)).max(1);
        cols = cols.min(width.div_ceil(TILE)).max(1);
        // The cut before part `i` of `parts` along a side of `len` pixels, on a tile boundary.
        let cut = |i: u32, parts: u32, len: u32| (len.div_ceil(TILE) * i / parts * TILE).min(len);
        let mut out = Vec::with_capacity((rows * cols) as usize);
        for r in 0..rows {
            for c in 0..cols {
                out.push(Region {
                    x0: cut(c, cols, width),
                    y0: cut(r, rows, height),
                    x1: cut(c + 1, cols, width),
                    y1: cut(r + 1, rows, height),
                });
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_cover_the_image_once_on_tile_boundaries() {
        for (w, h, n, parts) in [(1920, 1080, 16, 16), (800, 800, 2, 2), (70, 40, 6, 6), (8, 8, 4, 1), (100, 33, 7, 4)]
        {
            let regions = Region::split(w, h, n);
            assert_eq!(regions.len(), parts, "{w}x{h} in {n}");
            let mut covered = vec![0u8; (w * h) as usize];
            for r in &regions {
                assert!(r.is_within(w, h), "{r:?} of {w}x{h}");
                assert!(r.x0.is_multiple_of(TILE) && r.y0.is_multiple_of(TILE), "{r:?}");
                for y in r.y0..r.y1 {
                    for x in r.x0..r.x1 {
                        covered[(y * w + x) as usize] += 1;
                    }
                }
            }
            assert!(covered.iter().all(|&c| c == 1), "{w}x{h} in {n}: not covered exactly once");
        }
        // 1920x1080 in 16: a 4x4 grid.
        let big = Region::split(1920, 1080, 16);
        assert_eq!((big[0].x1, big[3].x0, big[4].y0), (480, 1440, 256));
    }

    #[test]
    fn intersections_and_reach() {
        let a = Region { x0: 0, y0: 0, x1: 32, y1: 32 };
        let b = Region { x0: 32, y0: 0, x1: 64, y1: 32 };
        assert!(!a.overlaps(&b));
        assert_eq!(a.intersection(&b).pixels(), 0);
        let reach = Region::reaching((32, 0), (64, 32), 2, (64, 64));
        assert_eq!(reach, Region { x0: 30, y0: 0, x1: 64, y1: 34 });
        assert!(reach.overlaps(&a));
        assert_eq!(Region::reaching((0, 0), (32, 32), 0, (64, 64)), a);
    }
}
