//! Piecewise-constant distributions: over `[0, 1)` ([`Distribution1D`], one value per equal
//! cell) and over `[0, 1)^2` ([`Distribution2D`], one value per cell of a grid, rows along the
//! second coordinate), sampled by inverting their cumulative sums (a row by the marginal, then a
//! column within it, continuously inside the cell), with the density of each point.
//!
//! They importance sample an image by its values (an environment map by luminance times the
//! solid angle of each texel). A function that is zero everywhere becomes uniform, so that every
//! point keeps a density. Sums are accumulated in f64, so that a 4k-wide row of values spanning
//! many orders of magnitude keeps its small cells.

use glam::Vec2;

/// A piecewise-constant density over `[0, 1)` with `n` equal cells.
#[derive(Debug, Clone, PartialEq)]
pub struct Distribution1D {
    /// The cells' values (non-negative).
    func: Vec<f32>,
    /// `cdf[i]`: the share of the integral below cell `i`; `cdf[n] = 1`.
    cdf: Vec<f32>,
    /// The mean of `func` (its integral over `[0, 1)`); 0 when it is zero everywhere.
    integral: f64,
}

impl Distribution1D {
    /// The distribution of `func` (negative and non-finite values count as 0). `func` must not
    /// be empty.
    pub fn new(func: &[f32]) -> Distribution1D {
        assert!(!func.is_empty(), "a distribution needs at least one cell");
        let func: Vec<f32> = func.iter().map(|&v| if v > 0.0 && v.is_finite() { v } else { 0.0 }).collect();
        let n = func.len();
        let mut sums = Vec::with_capacity(n + 1);
        let mut total = 0.0f64;
        sums.push(0.0);
        for &v in &func {
            total += v as f64;
            sums.push(total);
        }
        let cdf = if total > 0.0 {
            sums.iter().map(|&s| (s / total) as f32).collect()
        } else {
            (0..=n).map(|i| i as f32 / n as f32).collect()
        };
        Distribution1D { func, cdf, integral: total / n as f64 }
    }

    pub fn len(&self) -> usize {
        self.func.len()
    }

    pub fn is_empty(&self) -> bool {
        self.func.is_empty()
    }

    /// The mean value (the integral over `[0, 1)`).
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// The density of cell `i` over `[0, 1)`.
    #[inline]
    pub fn pdf(&self, i: usize) -> f32 {
        if self.integral > 0.0 { (self.func[i] as f64 / self.integral) as f32 } else { 1.0 }
    }

    /// The point of `[0, 1)` at `u` in `[0, 1)`, its cell and its density.
    #[inline]
    pub fn sample(&self, u: f32) -> (f32, usize, f32) {
        let n = self.func.len();
        // The last cell whose cumulative start is at most u, skipping empty cells.
        let i = (self.cdf.partition_point(|&c| c <= u).max(1) - 1).min(n - 1);
        let (lo, hi) = (self.cdf[i], self.cdf[i + 1]);
        let du = if hi > lo { ((u - lo) / (hi - lo)).clamp(0.0, 1.0) } else { 0.5 };
        let x = ((i as f32 + du) / n as f32).min(1.0 - f32::EPSILON / 2.0);
        (x, i, self.pdf(i))
    }
}

/// A piecewise-constant density over `[0, 1)^2`: `width` x `height` cells, row `j` covering
/// `v` in `[j / height, (j + 1) / height)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Distribution2D {
    rows: Vec<Distribution1D>,
    marginal: Distribution1D,
}

impl Distribution2D {
    /// The distribution of `func`, row-major (`func[j * width + i]` is column `i` of row `j`).
    pub fn new(func: &[f32], width: usize, height: usize) -> Distribution2D {
        assert!(width > 0 && height > 0 && func.len() == width * height, "a distribution of {width} x {height} cells");
        let rows: Vec<Distribution1D> = func.chunks_exact(width).map(Distribution1D::new).collect();
        let marginal: Vec<f32> = rows.iter().map(|r| r.integral() as f32).collect();
        Distribution2D { rows, marginal: Distribution1D::new(&marginal) }
    }

    pub fn width(&self) -> usize {
        self.rows[0].len()
    }

    pub fn height(&self) -> usize {
        self.rows.len()
    }

    /// The point of `[0, 1)^2` at `u` and its density.
    #[inline]
    pub fn sample(&self, u: Vec2) -> (Vec2, f32) {
        let (v, j, pdf_v) = self.marginal.sample(u.y);
        let (x, _, pdf_u) = self.rows[j].sample(u.x);
        (Vec2::new(x, v), pdf_v * pdf_u)
    }

    /// The density at `p` (clamped into the square).
    #[inline]
    pub fn pdf(&self, p: Vec2) -> f32 {
        let cell = |t: f32, n: usize| ((t * n as f32) as i64).clamp(0, n as i64 - 1) as usize;
        let j = cell(p.y, self.height());
        let i = cell(p.x, self.width());
        self.marginal.pdf(j) * self.rows[j].pdf(i)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::warp::tests::Lcg;

    #[test]
    fn one_dimensional_samples_land_in_proportion_and_invert_the_cdf() {
        let d = Distribution1D::new(&[1.0, 0.0, 3.0, f32::NAN, -2.0]);
        assert_eq!(d.len(), 5);
        assert!((d.integral() - 0.8).abs() < 1e-12);
        assert_eq!((d.pdf(0), d.pdf(1), d.pdf(2), d.pdf(3)), (1.25, 0.0, 3.75, 0.0));
        // The first quarter of u covers cell 0, the rest cell 2, continuously.
        let (x, i, pdf) = d.sample(0.125);
        assert_eq!((i, pdf), (0, 1.25));
        assert!((x - 0.1).abs() < 1e-6, "{x}");
        let (x, i, _) = d.sample(0.625);
        assert_eq!(i, 2);
        assert!((x - 0.5).abs() < 1e-6, "{x}");
        assert!(d.sample(0.0).0 >= 0.0 && d.sample(0.999_999_9).0 < 1.0);
        assert_ne!(d.sample(0.25).1, 1, "empty cells are never drawn");
        // Zero everywhere: uniform.
        let z = Distribution1D::new(&[0.0, 0.0]);
        assert_eq!((z.pdf(1), z.sample(0.75).1), (1.0, 1));
    }

    #[test]
    fn two_dimensional_samples_follow_the_cell_values() {
        // 3 x 2 cells; count samples per cell against value / total.
        let f = [1.0, 2.0, 0.0, 4.0, 0.5, 8.5];
        let d = Distribution2D::new(&f, 3, 2);
        let total: f32 = f.iter().sum();
        let mut counts = [0u32; 6];
        let mut rng = Lcg(3);
        let n = 160_000;
        for _ in 0..n {
            let (p, pdf) = d.sample(rng.next_2d());
            assert!((0.0..1.0).contains(&p.x) && (0.0..1.0).contains(&p.y));
            assert!((pdf - d.pdf(p)).abs() <= 1e-5 * pdf, "{pdf} vs {}", d.pdf(p));
            let cell = (p.y * 2.0) as usize * 3 + (p.x * 3.0) as usize;
            counts[cell] += 1;
        }
        for (c, v) in counts.iter().zip(f) {
            let expected = n as f32 * v / total;
            assert!((*c as f32 - expected).abs() <= 4.0 * expected.sqrt() + 1.0, "{counts:?}");
        }
        // The density integrates to 1 over the square (each cell has area 1/6).
        let sum: f32 = (0..6).map(|k| d.pdf(Vec2::new((k % 3) as f32 / 3.0 + 0.1, (k / 3) as f32 / 2.0 + 0.1))).sum();
        assert!((sum / 6.0 - 1.0).abs() < 1e-6);
    }
}
