//! Pixel reconstruction filters: each camera sample adds `w * L` and `w` to the pixels within
//! the filter's radius of it, `w` being the filter at the offset from the pixel centre; a pixel is
//! the ratio of the two sums, so every filter here is normalised by construction.
//!
//! Defaults (`--filter NAME`): box, radius 0.5 pixel (each sample counts only in its own pixel,
//! with equal weight); gaussian, sigma 0.5 pixel, radius 1.5 (3 sigma), with the tail subtracted
//! so it reaches 0 at the radius; tent, radius 1; mitchell (B = C = 1/3), radius 2.

/// A separable filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Filter {
    Box { radius: f32 },
    Gaussian { sigma: f32, radius: f32 },
    Tent { radius: f32 },
    Mitchell { b: f32, c: f32, radius: f32 },
}

impl Default for Filter {
    fn default() -> Self {
        Filter::Box { radius: 0.5 }
    }
}

impl Filter {
    pub fn by_name(name: &str) -> Option<Filter> {
        Some(match name {
            "box" => Filter::Box { radius: 0.5 },
            "gaussian" => Filter::Gaussian { sigma: 0.5, radius: 1.5 },
            "tent" => Filter::Tent { radius: 1.0 },
            "mitchell" => Filter::Mitchell { b: 1.0 / 3.0, c: 1.0 / 3.0, radius: 2.0 },
            _ => return None,
        })
    }

    pub fn radius(&self) -> f32 {
        match *self {
            Filter::Box { radius } | Filter::Gaussian { radius, .. } | Filter::Tent { radius } => radius,
            Filter::Mitchell { radius, .. } => radius,
        }
    }

    /// The weight of a sample at offset `(dx, dy)` pixels from a pixel centre.
    #[inline]
    pub fn eval(&self, dx: f32, dy: f32) -> f32 {
        self.eval_1d(dx) * self.eval_1d(dy)
    }

    pub fn eval_1d(&self, x: f32) -> f32 {
        let x = x.abs();
        match *self {
            // Half-open so that a sample on a pixel border belongs to exactly one pixel.
            Filter::Box { radius } => (x < radius) as u8 as f32,
            Filter::Gaussian { sigma, radius } => {
                let g = |v: f32| (-v * v / (2.0 * sigma * sigma)).exp();
                (g(x) - g(radius)).max(0.0)
            }
            Filter::Tent { radius } => (1.0 - x / radius).max(0.0),
            Filter::Mitchell { b, c, radius } => {
                let x = 2.0 * x / radius;
                let w = if x < 1.0 {
                    (12.0 - 9.0 * b - 6.0 * c) * x * x * x + (-18.0 + 12.0 * b + 6.0 * c) * x * x + (6.0 - 2.0 * b)
                } else if x < 2.0 {
                    (-b - 6.0 * c) * x * x * x
                        + (6.0 * b + 30.0 * c) * x * x
                        + (-12.0 * b - 48.0 * c) * x
                        + (8.0 * b + 24.0 * c)
                } else {
                    0.0
                };
                w / 6.0
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Integral of the 1D profile over its support (numerically).
    fn integral(f: &Filter) -> f32 {
        let r = f.radius();
        let n = 20_000;
        (0..n).map(|i| f.eval_1d(-r + 2.0 * r * (i as f32 + 0.5) / n as f32)).sum::<f32>() * 2.0 * r / n as f32
    }

    #[test]
    fn filters_vanish_outside_their_radius_and_peak_at_the_centre() {
        for name in ["box", "gaussian", "tent", "mitchell"] {
            let f = Filter::by_name(name).unwrap();
            assert_eq!(f.eval(f.radius() + 0.01, 0.0), 0.0, "{name}");
            assert!(f.eval(0.0, 0.0) > 0.0);
            assert!(f.eval(0.0, 0.0) >= f.eval(0.3, 0.2), "{name}");
        }
        assert!(Filter::by_name("lanczos").is_none());
    }

    #[test]
    fn reconstruction_of_a_constant_is_exact() {
        // A pixel is sum(w L) / sum(w): with L constant, the result is L whatever the weights,
        // as long as some weight is positive; check that dense samples around a centre give it.
        for name in ["box", "gaussian", "tent", "mitchell"] {
            let f = Filter::by_name(name).unwrap();
            let (mut wl, mut w) = (0.0, 0.0);
            for i in 0..40 {
                for j in 0..40 {
                    let (dx, dy) = (-2.0 + 4.0 * (i as f32 + 0.5) / 40.0, -2.0 + 4.0 * (j as f32 + 0.5) / 40.0);
                    let k = f.eval(dx, dy);
                    wl += k * 3.5;
                    w += k;
                }
            }
            assert!((wl / w - 3.5f32).abs() < 1e-4, "{name}");
        }
        // The 1D integrals: box 1, tent r, Mitchell 1 (its lobes cancel to a unit area).
        assert!((integral(&Filter::by_name("box").unwrap()) - 1.0).abs() < 1e-3);
        assert!((integral(&Filter::by_name("tent").unwrap()) - 1.0).abs() < 1e-3);
        assert!((integral(&Filter::by_name("mitchell").unwrap()) - 1.0).abs() < 1e-3);
    }
}
