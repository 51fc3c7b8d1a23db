//! Common ways a student's image differs, recognised from the images alone: mirrored or flipped,
//! a global tone curve (a brightness ratio, a gamma too many or missing), rounding against
//! truncation, speckles (shadow acne), and a candidate sub-pixel shift (confirmed by a shifted
//! glint render in [`super::analyse`]).
//!
//! Each pattern says how much of the difference it **explains**: `1 - SSE_after / SSE_before`,
//! where "after" is the target with the pattern applied (flipped, tone-mapped, shifted), so that
//! 1 means the pattern is the whole story.

use super::{ErrorMap, sse};
use crate::image::RgbImage;

/// A recognised pattern, how much of the difference it explains, and its wording.
#[derive(Debug, Clone, PartialEq)]
pub struct Pattern {
    pub word: &'static str,
    pub explains: f64,
    pub text: String,
}

fn explains(after: f64, before: f64) -> f64 {
    if before > 0.0 { (1.0 - after / before).max(0.0) } else { 0.0 }
}

fn map_pixels(img: &RgbImage, f: impl Fn(u32, u32) -> [u8; 3]) -> RgbImage {
    let mut out = RgbImage::new(img.width, img.height);
    for y in 0..img.height {
        for x in 0..img.width {
            out.put(x, y, f(x, y));
        }
    }
    out
}

/// The target mirrored left-right, upside down, or both, when that matches theirs far better.
pub fn flipped(theirs: &RgbImage, target: &RgbImage, before: f64) -> Option<Pattern> {
    let (w, h) = (target.width, target.height);
    let cases = [
        ("mirrored left-right (x flipped: the camera's u axis reversed?)", true, false),
        ("upside down (y flipped: image rows written bottom-up?)", false, true),
        ("rotated by 180 degrees (x and y flipped)", true, true),
    ];
    cases
        .into_iter()
        .map(|(what, fx, fy)| {
            let f =
                map_pixels(target, |x, y| target.get(if fx { w - 1 - x } else { x }, if fy { h - 1 - y } else { y }));
            (what, explains(sse(theirs, &f), before))
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .filter(|(_, e)| *e > 0.5)
        .map(|(what, e)| Pattern { word: "flipped", explains: e, text: format!("the image is {what}") })
}

/// Theirs within one level of the target everywhere, and brighter (or darker) by one in many
/// pixels: rounding to nearest where the target truncates (or the reverse).
pub fn rounding(theirs: &RgbImage, target: &RgbImage) -> Option<Pattern> {
    let mut ups = 0usize;
    let mut downs = 0usize;
    for (a, b) in theirs.data.iter().zip(&target.data) {
        match i16::from(*a) - i16::from(*b) {
            0 => {}
            1 => ups += 1,
            -1 => downs += 1,
            _ => return None,
        }
    }
    let n = theirs.data.len().max(1);
    let (more, brighter) = if ups >= downs { (ups, true) } else { (downs, false) };
    if more < n / 20 || more < 4 * (ups + downs - more) {
        return None;
    }
    let text = format!(
        "{:.0}% of the values are one level {}: {} (quantization), nothing else differs",
        100.0 * more as f64 / n as f64,
        if brighter { "brighter" } else { "darker" },
        if brighter { "rounding to nearest where the target truncates" } else { "truncation where the target rounds" }
    );
    Some(Pattern { word: "rounding", explains: 1.0, text })
}

/// A global tone curve `theirs = 255 k (target / 255)^g`, fitted in log space over the values
/// both images have away from black and white, when applying it explains most of the difference.
pub fn tone_curve(theirs: &RgbImage, target: &RgbImage, before: f64) -> Option<Pattern> {
    let (mut n, mut sx, mut sy, mut sxx, mut sxy) = (0f64, 0f64, 0f64, 0f64, 0f64);
    for (&s, &t) in theirs.data.iter().zip(&target.data) {
        if !(6..=249).contains(&s) || !(6..=249).contains(&t) {
            continue;
        }
        let (x, y) = ((f64::from(t) / 255.0).ln(), (f64::from(s) / 255.0).ln());
        (n, sx, sy, sxx, sxy) = (n + 1.0, sx + x, sy + y, sxx + x * x, sxy + x * y);
    }
    if n < 32.0 {
        return None;
    }
    let var = sxx - sx * sx / n;
    if var <= 1e-9 {
        return None;
    }
    let g = (sxy - sx * sy / n) / var;
    let k = ((sy - g * sx) / n).exp();
    if !(g.is_finite() && k.is_finite()) || ((g - 1.0).abs() < 0.03 && (k - 1.0).abs() < 0.02) {
        return None;
    }
    let curve: Vec<u8> =
        (0..=255).map(|t| (255.0 * k * (f64::from(t) / 255.0).powf(g)).round().clamp(0.0, 255.0) as u8).collect();
    let mapped = RgbImage { data: target.data.iter().map(|&t| curve[t as usize]).collect(), ..target.clone() };
    let e = explains(sse(theirs, &mapped), before);
    if e < 0.5 {
        return None;
    }
    let gamma = 2.2;
    let text = if (g - 1.0 / gamma).abs() < 0.06 {
        format!("a gamma of {gamma} applied once too often: theirs ≈ 255·(ours/255)^{g:.3} (×{k:.3})")
    } else if (g - gamma).abs() < 0.25 {
        format!("a gamma of {gamma} missing: theirs ≈ 255·(ours/255)^{g:.3} (×{k:.3})")
    } else if (g - 1.0).abs() < 0.06 {
        format!("a global brightness ratio: theirs ≈ {k:.3} × ours (exposure, tone mapping or a scale factor)")
    } else {
        format!("a global tone curve: theirs ≈ 255·{k:.3}·(ours/255)^{g:.3} (tone mapping or gamma)")
    };
    Some(Pattern { word: "tone-curve", explains: e, text })
}

/// Speckles: pixels far off the target where the target is locally flat, with a neighbour that is
/// right (not part of a wrong area): what shadow rays that hit their own surface leave.
pub struct Speckles {
    pub pattern: Pattern,
    /// The speckled pixels (row-major indices).
    pub pixels: Vec<usize>,
}

pub fn speckles(theirs: &RgbImage, target: &RgbImage, err: &ErrorMap) -> Option<Speckles> {
    let (w, h) = (target.width as i64, target.height as i64);
    let max_diff = |x: i64, y: i64| {
        let (a, b) = (theirs.get(x as u32, y as u32), target.get(x as u32, y as u32));
        (0..3).map(|c| (i16::from(a[c]) - i16::from(b[c])).abs()).max().unwrap_or(0)
    };
    let flat = |x: i64, y: i64| {
        let c = target.get(x as u32, y as u32);
        neighbours(x, y, w, h, 8).all(|(nx, ny)| {
            let d = target.get(nx as u32, ny as u32);
            (0..3).all(|k| (i16::from(c[k]) - i16::from(d[k])).abs() <= 8)
        })
    };
    let mut pixels = Vec::new();
    let (mut darker, mut inside) = (0usize, 0f64);
    for y in 0..h {
        for x in 0..w {
            if max_diff(x, y) <= 16 || !flat(x, y) || !neighbours(x, y, w, h, 4).any(|(nx, ny)| max_diff(nx, ny) <= 4) {
                continue;
            }
            let i = (y * w + x) as usize;
            pixels.push(i);
            inside += err.e[i];
            let (a, b) = (theirs.get(x as u32, y as u32), target.get(x as u32, y as u32));
            darker += usize::from(a.iter().map(|&v| u32::from(v)).sum::<u32>() < b.iter().map(|&v| u32::from(v)).sum());
        }
    }
    let e = if err.total > 0.0 { inside / err.total } else { 0.0 };
    if pixels.len() < 8 || e < 0.3 {
        return None;
    }
    let dark = 2 * darker >= pixels.len();
    let text = format!(
        "speckles: {} isolated pixels {} than the target on flat surfaces{}",
        pixels.len(),
        if dark { "darker" } else { "brighter" },
        if dark {
            " (shadow acne: shadow rays that hit their own surface; ShadowRayEpsilon too small, or the ray origin not offset along the normal?)"
        } else {
            " (fireflies, or reflection/refraction rays that start inside their surface?)"
        }
    );
    Some(Speckles { pattern: Pattern { word: "speckles", explains: e, text }, pixels })
}

/// The 4- or 8-neighbours of `(x, y)` inside a `w` x `h` image.
fn neighbours(x: i64, y: i64, w: i64, h: i64, n: usize) -> impl Iterator<Item = (i64, i64)> {
    const N8: [(i64, i64); 8] = [(-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (1, -1), (-1, 1), (1, 1)];
    N8[..n].iter().map(move |(dx, dy)| (x + dx, y + dy)).filter(move |&(a, b)| a >= 0 && b >= 0 && a < w && b < h)
}

/// The target resampled (bilinearly) at an offset of `(dx, dy)` pixels: what it would be were
/// every pixel centre moved by that much (edges clamp).
pub fn resampled(target: &RgbImage, dx: f32, dy: f32) -> RgbImage {
    let (w, h) = (target.width as i64, target.height as i64);
    map_pixels(target, |x, y| {
        let (fx, fy) = (x as f32 + dx, y as f32 + dy);
        let (x0, y0) = (fx.floor(), fy.floor());
        let (tx, ty) = (fx - x0, fy - y0);
        let at = |xx: i64, yy: i64| target.get(xx.clamp(0, w - 1) as u32, yy.clamp(0, h - 1) as u32);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let (a, b, c, d) = (at(x0, y0), at(x0 + 1, y0), at(x0, y0 + 1), at(x0 + 1, y0 + 1));
        std::array::from_fn(|k| {
            let top = f32::from(a[k]) * (1.0 - tx) + f32::from(b[k]) * tx;
            let bottom = f32::from(c[k]) * (1.0 - tx) + f32::from(d[k]) * tx;
            (top * (1.0 - ty) + bottom * ty).round() as u8
        })
    })
}

/// The half-pixel offset at which the resampled target matches theirs best, when it matches
/// clearly better than the target as it is (a candidate for [`super::analyse`] to confirm).
pub fn shift_candidate(theirs: &RgbImage, target: &RgbImage, before: f64) -> Option<(f32, f32)> {
    let offsets =
        [(-0.5, -0.5), (0.0, -0.5), (0.5, -0.5), (-0.5, 0.0), (0.5, 0.0), (-0.5, 0.5), (0.0, 0.5), (0.5, 0.5)];
    offsets
        .into_iter()
        .map(|(dx, dy)| ((dx, dy), sse(theirs, &resampled(target, dx, dy))))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .filter(|(_, s)| *s < 0.8 * before)
        .map(|(o, _)| o)
}
