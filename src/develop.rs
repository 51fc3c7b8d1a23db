//! Developing a [`Film`] into an 8-bit image: a tone map takes linear radiance to display values,
//! then [`Quantize`] takes those to 8-bit levels. The PNG writer uses this; the float writers
//! (EXR, HDR, PFM) write the film as it is.
//!
//! [`Tonemap::Clamp`] is the HW1-HW3 path: film values are already in 8-bit levels, so they are
//! clamped to [0, 255] and quantized, with no gamma. [`Tonemap::Photographic`] is HW5's operator
//! (Reinhard's global operator, [`Photographic`]); it needs statistics of the whole film (the
//! log-average luminance, a percentile for the burn), which is why [`develop`] takes the film
//! rather than one pixel at a time. [`Tonemap::Filmic`] and [`Tonemap::Aces`] (2025 scenes) take
//! the same parameters and statistics and replace Reinhard's curve ([`Curve`]).

use crate::film::{Film, Quantize};
use crate::image::RgbImage;

/// How linear radiance becomes display values before quantization. A closed set: each operator
/// is a variant, matched exhaustively by [`develop`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Tonemap {
    /// No tone map: the film's values are 8-bit levels, clamped to [0, 255] (HW1-HW3).
    #[default]
    Clamp,
    /// Reinhard's photographic operator on linear radiance (HW5, `TMO Photographic`).
    Photographic(Photographic),
    /// Hable's filmic curve (`TMO Filmic`, 2025) on the same key-scaled luminance, normalised by
    /// the white point of the burn percentile ([`Curve::Filmic`]).
    Filmic(Photographic),
    /// Narkowicz's fit of the ACES curve (`TMO ACES`, 2025), used as [`Tonemap::Filmic`] is
    /// ([`Curve::Aces`]).
    Aces(Photographic),
}

impl Tonemap {
    /// The global operator's parameters and curve; `None` for [`Tonemap::Clamp`].
    pub fn global(&self) -> Option<(Photographic, Curve)> {
        match *self {
            Tonemap::Clamp => None,
            Tonemap::Photographic(p) => Some((p, Curve::Reinhard)),
            Tonemap::Filmic(p) => Some((p, Curve::Filmic)),
            Tonemap::Aces(p) => Some((p, Curve::Aces)),
        }
    }
}

/// How a global operator maps the key-scaled luminance `L` to display luminance, given the white
/// point `Lw` (the burn percentile's luminance, scaled like `L`; `../shared/FORMAT-HW4-6.md`
/// section 2.2 and its question Q10: the course published no text for the 2025 curves, and two
/// independent 2025 students' code agree on these):
/// - [`Curve::Reinhard`]: `L (1 + L / Lw^2) / (1 + L)` with a burn, `L / (1 + L)` without
///   (Reinhard et al. 2002, "Photographic tone reproduction for digital images", eq. 3 and 4);
/// - [`Curve::Filmic`]: `f(L) / f(Lw)` with John Hable's Uncharted 2 curve
///   `f(x) = (x (A x + C B) + D E) / (x (A x + B) + D F) - E / F`, A = 0.22, B = 0.30,
///   C = 0.10, D = 0.20, E = 0.01, F = 0.30 (Hable, "Filmic tonemapping operators", 2010);
/// - [`Curve::Aces`]: `f(L) / f(Lw)` with Krzysztof Narkowicz's fit of the ACES reference
///   rendering transform `f(x) = x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14)` ("ACES filmic
///   tone mapping curve", 2016), without his 0.6 exposure (the key does that job here).
///
/// The filmic curves always normalise by a white point: without a burn it is the brightest
/// pixel's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Curve {
    Reinhard,
    Filmic,
    Aces,
}

impl Curve {
    /// Hable's Uncharted 2 curve.
    pub fn hable(x: f64) -> f64 {
        const A: f64 = 0.22;
        const B: f64 = 0.30;
        const C: f64 = 0.10;
        const D: f64 = 0.20;
        const E: f64 = 0.01;
        const F: f64 = 0.30;
        (x * (A * x + C * B) + D * E) / (x * (A * x + B) + D * F) - E / F
    }

    /// Narkowicz's ACES fit.
    pub fn aces(x: f64) -> f64 {
        x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14)
    }

    /// Whether the curve needs the white point even without a burn.
    fn needs_white(self) -> bool {
        self != Curve::Reinhard
    }

    /// Display luminance (not clamped) of `l` with the white point `white` (scaled like `l`).
    pub fn apply(self, l: f64, white: Option<f64>) -> f64 {
        let normalised = |f: fn(f64) -> f64| match white.map(f) {
            Some(fw) if fw > 0.0 && fw.is_finite() => f(l) / fw,
            _ => f(l),
        };
        match self {
            Curve::Reinhard => match white {
                Some(w) if w > 0.0 => l * (1.0 + l / (w * w)) / (1.0 + l),
                _ => l / (1.0 + l),
            },
            Curve::Filmic => normalised(Curve::hable),
            Curve::Aces => normalised(Curve::aces),
        }
    }
}

/// The scene's `Tonemap` with `TMO` `Photographic` (and the parameters of `Filmic` and `ACES`,
/// which replace step 4's curve: [`Curve`]): `TMOOptions` "key burn%", `Saturation`,
/// `Gamma` (`../shared/FORMAT-HW4-6.md` section 2.2, which reproduces the course's reference PNGs
/// from their EXRs to one level):
/// 1. luminance `Y = 0.2126 R + 0.7152 G + 0.0722 B`;
/// 2. the log average `Lw = exp(mean(ln(1e-6 + Y)))` over every pixel (black ones too);
/// 3. `L = key / Lw * Y`;
/// 4. with a burn above 0, `Lwhite` is `key / Lw` times the `Y` found at index
///    `floor(N (100 - burn) / 100)` of all pixels' `Y` sorted, and `Yo = L (1 + L / Lwhite^2) /
///    (1 + L)`; with no burn, `Yo = L / (1 + L)`;
/// 5. each channel `C` becomes `Yo (C / Y)^saturation`;
/// 6. clamped to [0, 1], then `255 C^(1/gamma)` (a plain power, not the sRGB curve), quantized
///    (truncated by default, as the references are; the course text says round).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Photographic {
    pub key: f32,
    /// The percentage of the brightest pixels that burn out to white.
    pub burn: f32,
    pub saturation: f32,
    pub gamma: f32,
}

impl Default for Photographic {
    /// The course scenes' settings: key 0.18, burn 1%, saturation 1, gamma 2.2.
    fn default() -> Self {
        Photographic { key: 0.18, burn: 1.0, saturation: 1.0, gamma: 2.2 }
    }
}

/// The luminance of linear RGB (Rec. 709 weights).
#[inline]
pub fn luminance(c: glam::Vec3) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

impl Photographic {
    /// The film's display values in [0, 1] per channel, before the gamma (steps 1-5 and the
    /// clamp of step 6).
    pub fn map(&self, film: &Film) -> Vec<glam::Vec3> {
        self.map_with(film, Curve::Reinhard)
    }

    /// [`Photographic::map`] with another curve for step 4.
    pub fn map_with(&self, film: &Film, curve: Curve) -> Vec<glam::Vec3> {
        let n = film.pixels.len();
        if n == 0 {
            return Vec::new();
        }
        // Non-finite and negative luminances count as black in the statistics.
        let ys: Vec<f32> =
            film.pixels.iter().map(|&p| luminance(p)).map(|y| if y > 0.0 && y.is_finite() { y } else { 0.0 }).collect();
        let log_sum: f64 = ys.iter().map(|&y| (1e-6 + y as f64).ln()).sum();
        let log_avg = (log_sum / n as f64).exp();
        let scale = self.key as f64 / log_avg;
        let white = (self.burn > 0.0 || curve.needs_white()).then(|| {
            // The value a full sort would put at `index`, found in linear time.
            let mut ys = ys.clone();
            let index = ((n as f64 * (100.0 - self.burn as f64) / 100.0).floor().max(0.0) as usize).min(n - 1);
            let (_, &mut at, _) = ys.select_nth_unstable_by(index, f32::total_cmp);
            scale * at as f64
        });
        film.pixels
            .iter()
            .zip(&ys)
            .map(|(&c, &y)| {
                if y <= 0.0 {
                    return glam::Vec3::ZERO;
                }
                let yo = curve.apply(scale * y as f64, white);
                let channel = |v: f32| {
                    let ratio = (v as f64 / y as f64).max(0.0);
                    let o = yo * if self.saturation == 1.0 { ratio } else { ratio.powf(self.saturation as f64) };
                    o.clamp(0.0, 1.0) as f32
                };
                glam::Vec3::new(channel(c.x), channel(c.y), channel(c.z))
            })
            .collect()
    }
}

/// One of a camera's `Tonemap` entries: the operator and the `Extension` its PNG's name ends in
/// (2025 scenes; none in the 2022 ones).
#[derive(Debug, Clone, PartialEq)]
pub struct CameraTonemap {
    pub tonemap: Tonemap,
    pub extension: Option<String>,
}

/// The 8-bit images a camera's `Tonemap` entries ask for besides its image file `file_name` (an
/// output file name, see [`crate::image::output_file_name`]): per entry, the name and the tone
/// map (`../shared/FORMAT-HW4-6.md` section 2.1). The name is the stem of `file_name` followed by
/// the entry's `Extension` (`cube.exr` with `_phot.png` gives `cube_phot.png`; an extension not
/// ending in `.png` gets `.png` appended), or by `.png` without one. For a PNG image name the
/// first entry develops that PNG itself (see [`main_tonemap`]) and is not listed here unless it
/// names an extension; a later entry's name equal to one already listed is skipped.
pub fn tonemapped_outputs(file_name: &str, tonemaps: &[CameraTonemap]) -> Vec<(String, Tonemap)> {
    let path = std::path::Path::new(file_name);
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let is_png = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("png"));
    let mut out: Vec<(String, Tonemap)> = Vec::new();
    for (i, t) in tonemaps.iter().enumerate() {
        let name = match &t.extension {
            Some(ext) if ext.to_ascii_lowercase().ends_with(".png") => format!("{stem}{ext}"),
            Some(ext) => format!("{stem}{ext}.png"),
            None if is_png && i == 0 => continue,
            None => format!("{stem}.png"),
        };
        if name != file_name && !out.iter().any(|(n, _)| *n == name) {
            out.push((name, t.tonemap));
        }
    }
    out
}

/// How a camera's image named `file_name` itself is developed when it is a PNG: with its first
/// `Tonemap` entry, or the HW1-HW3 clamp without one.
pub fn main_tonemap(file_name: &str, tonemaps: &[CameraTonemap]) -> Tonemap {
    let is_png = std::path::Path::new(file_name).extension().is_some_and(|e| e.eq_ignore_ascii_case("png"));
    match tonemaps.first() {
        Some(t) if is_png && t.extension.is_none() => t.tonemap,
        _ => Tonemap::Clamp,
    }
}

/// Everything [`develop`] needs besides the film.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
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
        Tonemap::Photographic(t) | Tonemap::Filmic(t) | Tonemap::Aces(t) => {
            let curve = opts.tonemap.global().map_or(Curve::Reinhard, |(_, c)| c);
            let q = opts.quantize;
            let inv_gamma = if t.gamma > 0.0 { 1.0 / t.gamma } else { 1.0 };
            let level = |v: f32| q.apply(255.0 * v.powf(inv_gamma));
            for (out, p) in img.data.chunks_exact_mut(3).zip(t.map_with(film, curve)) {
                out.copy_from_slice(&[level(p.x), level(p.y), level(p.z)]);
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

    #[test]
    fn photographic_follows_reinhard_with_the_burn_percentile() {
        // Four pixels: black, grey, a red and a bright one.
        let f = film(&[[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [2.0, 0.0, 0.0], [50.0, 50.0, 50.0]]);
        let ys = [0.0f64, 1.0, 0.4252, 50.0];
        let log_avg = (ys.iter().map(|y| (1e-6 + y).ln()).sum::<f64>() / 4.0).exp();
        for (burn, white_y) in [(0.0, None), (25.0, Some(50.0)), (50.0, Some(1.0))] {
            let t = Photographic { key: 0.18, burn, saturation: 1.0, gamma: 2.2 };
            let opts = DevelopOptions { tonemap: Tonemap::Photographic(t), ..Default::default() };
            let img = develop(&f, &opts);
            let scale = 0.18 / log_avg;
            let yo = |y: f64| {
                let l = scale * y;
                match white_y {
                    None => l / (1.0 + l),
                    Some(w) => l * (1.0 + l / (scale * w).powi(2)) / (1.0 + l),
                }
            };
            let level = |v: f64| (255.0 * v.clamp(0.0, 1.0).powf(1.0 / 2.2)).floor() as u8;
            let grey = level(yo(1.0));
            let red = level(yo(0.4252) * 2.0 / 0.4252);
            let bright = level(yo(50.0));
            assert_eq!(img.data, [0, 0, 0, grey, grey, grey, red, 0, 0, bright, bright, bright], "burn {burn}");
        }
        // Burning half the pixels: the grey one is at the white point, so it is white.
        let t = Photographic { burn: 50.0, ..Default::default() };
        let img = develop(&f, &DevelopOptions { tonemap: Tonemap::Photographic(t), ..Default::default() });
        assert_eq!(img.get(1, 0), [255, 255, 255]);
        // NaN and empty films do not panic.
        let nan = film(&[[f32::NAN, 1.0, 1.0], [1.0, 1.0, 1.0]]);
        let _ = develop(
            &nan,
            &DevelopOptions { tonemap: Tonemap::Photographic(Photographic::default()), ..Default::default() },
        );
        let empty = Film { width: 0, height: 0, pixels: vec![] };
        assert!(Photographic::default().map(&empty).is_empty());
    }

    #[test]
    fn filmic_and_aces_normalise_their_curves_by_the_white_point() {
        // The published curves at a few points (Hable's and Narkowicz's formulas evaluated by hand).
        assert!((Curve::hable(0.0)).abs() < 1e-12);
        assert!((Curve::hable(1.0) - (0.22 + 0.03 + 0.002) / (0.22 + 0.30 + 0.06) + 0.01 / 0.30).abs() < 1e-12);
        assert!((Curve::aces(1.0) - 2.54 / 3.16).abs() < 1e-12);
        assert_eq!(Curve::aces(0.0), 0.0);
        // The white point develops to 1, darker values below it, in order.
        for c in [Curve::Filmic, Curve::Aces] {
            assert!((c.apply(3.0, Some(3.0)) - 1.0).abs() < 1e-12);
            let (a, b) = (c.apply(0.1, Some(3.0)), c.apply(0.5, Some(3.0)));
            assert!(0.0 < a && a < b && b < 1.0, "{c:?}: {a} {b}");
        }
        // On a film: the brightest pixel (no burn) is white; the grey one is f(L) / f(Lw).
        let f = film(&[[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [50.0, 50.0, 50.0]]);
        let ys = [0.0f64, 1.0, 50.0];
        let log_avg = (ys.iter().map(|y| (1e-6 + y).ln()).sum::<f64>() / 3.0).exp();
        let scale = 0.18 / log_avg;
        let p = Photographic { burn: 0.0, ..Default::default() };
        for (t, f_of) in [(Tonemap::Filmic(p), Curve::hable as fn(f64) -> f64), (Tonemap::Aces(p), Curve::aces)] {
            let img = develop(&f, &DevelopOptions { tonemap: t, ..Default::default() });
            let grey = (255.0 * (f_of(scale) / f_of(50.0 * scale)).clamp(0.0, 1.0).powf(1.0 / 2.2)).floor() as u8;
            assert_eq!(img.data, [0, 0, 0, grey, grey, grey, 255, 255, 255], "{t:?}");
            assert!(grey > 0 && grey < 255);
        }
        assert_eq!(Tonemap::Aces(p).global(), Some((p, Curve::Aces)));
        assert_eq!(Tonemap::Clamp.global(), None);
    }

    #[test]
    fn tonemapped_outputs_are_named_by_stem_and_extension() {
        let phot = Tonemap::Photographic(Photographic::default());
        let other = Tonemap::Photographic(Photographic { key: 0.5, ..Default::default() });
        let e = |t, ext: Option<&str>| CameraTonemap { tonemap: t, extension: ext.map(String::from) };
        assert_eq!(tonemapped_outputs("cube.exr", &[e(phot, None)]), [("cube.png".to_string(), phot)]);
        assert_eq!(main_tonemap("cube.exr", &[e(phot, None)]), Tonemap::Clamp);
        let two = [e(phot, Some("_phot.png")), e(other, Some("_key05"))];
        assert_eq!(
            tonemapped_outputs("cube.hdr", &two),
            [("cube_phot.png".to_string(), phot), ("cube_key05.png".to_string(), other)]
        );
        // A PNG name: its first entry without an extension develops the PNG itself.
        assert!(tonemapped_outputs("a.png", &[e(phot, None)]).is_empty());
        assert_eq!(main_tonemap("a.png", &[e(phot, None)]), phot);
        assert_eq!(tonemapped_outputs("a.png", &two).len(), 2);
        assert_eq!(main_tonemap("a.png", &two), Tonemap::Clamp);
        assert_eq!(main_tonemap("a.png", &[]), Tonemap::Clamp);
        // Repeats are written once.
        assert_eq!(tonemapped_outputs("c.exr", &[e(phot, None), e(other, None)]).len(), 1);
    }
}
