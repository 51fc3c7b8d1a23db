//! Radiance RGBE (`.hdr`) files: a [`Film`] stored with a shared 8-bit exponent per pixel, about
//! 1% precision over a huge range, with the format's run-length encoded scan lines. RGBE holds no
//! negative values: negative and NaN channels are written as 0, and values above 1.69e38
//! (infinities included) as 1.69e38. Read back: files in the standard orientation (`-Y h +X w`),
//! with flat or run-length encoded scan lines (the old repeat-pixel encoding is not read).

use super::{ImageError, MAX_DECODED_BYTES, check_film, io_err, write_atomically};
use crate::film::Film;
use glam::Vec3;
use std::path::Path;

/// The largest value RGBE holds: a mantissa of 255 with the largest exponent, 255 * 2^119.
const MAX_VALUE: f32 = f32::from_bits(0x7EFF_0000);

/// Scan lines of these widths are run-length encoded; others are written flat (the format's rule).
const RLE_WIDTHS: std::ops::RangeInclusive<usize> = 8..=0x7FFF;

/// One pixel as RGBE: the mantissas of the channels against the exponent of the largest, rounded
/// to nearest.
fn to_rgbe(p: Vec3) -> [u8; 4] {
    // NaN fails the comparison: it becomes 0, as negative values do.
    let c = p.to_array().map(|v| if v > 0.0 { v.min(MAX_VALUE) } else { 0.0 });
    let v = c[0].max(c[1]).max(c[2]);
    if v < 1e-32 {
        return [0; 4];
    }
    // v = m * 2^e with m in [0.5, 1), from v's exponent bits (v is normal here); one more where
    // m * 256 rounds up to 256.
    let mut e = ((v.to_bits() >> 23) & 0xFF) as i32 - 126;
    if (v * 2f32.powi(8 - e)).round() >= 256.0 {
        e += 1;
    }
    let scale = 2f32.powi(8 - e);
    let m = c.map(|x| (x * scale).round().min(255.0) as u8);
    [m[0], m[1], m[2], (e + 128) as u8]
}

/// One RGBE pixel as linear RGB (mantissa times 2^(exponent - 136), as Greg Ward's and most
/// readers do; an exponent byte of 0 is black).
fn from_rgbe(p: [u8; 4]) -> Vec3 {
    if p[3] == 0 {
        return Vec3::ZERO;
    }
    let f = 2f32.powi(i32::from(p[3]) - 136);
    Vec3::new(f32::from(p[0]) * f, f32::from(p[1]) * f, f32::from(p[2]) * f)
}

/// Appends `bytes` run-length encoded: runs of 3 or more equal bytes as (128 + n, byte), the rest
/// as (n, n bytes); n at most 127 and 128.
fn push_rle(out: &mut Vec<u8>, bytes: &[u8]) {
    let mut i = 0;
    while i < bytes.len() {
        let run = bytes[i..].iter().take(127).take_while(|&&b| b == bytes[i]).count();
        if run >= 3 {
            out.extend_from_slice(&[128 + run as u8, bytes[i]]);
            i += run;
            continue;
        }
        // Literals up to the next run of 3 (or 128 bytes).
        let start = i;
        while i < bytes.len() && i - start < 128 {
            if i + 2 < bytes.len() && bytes[i] == bytes[i + 1] && bytes[i] == bytes[i + 2] {
                break;
            }
            i += 1;
        }
        out.push((i - start) as u8);
        out.extend_from_slice(&bytes[start..i]);
    }
}

/// Writes `film` as a Radiance RGBE file at `path`, atomically (a temporary file, then a rename).
pub fn write_hdr(path: &Path, film: &Film) -> Result<(), ImageError> {
    check_film(film)?;
    let (w, h) = (film.width as usize, film.height as usize);
    let mut out = format!("#?RADIANCE\n# glint\nFORMAT=32-bit_rle_rgbe\n\n-Y {h} +X {w}\n").into_bytes();
    out.reserve(w * h * 4);
    let mut plane = Vec::with_capacity(w);
    for row in film.pixels.chunks_exact(w.max(1)).take(h) {
        let rgbe: Vec<[u8; 4]> = row.iter().map(|&p| to_rgbe(p)).collect();
        if !RLE_WIDTHS.contains(&w) {
            out.extend(rgbe.iter().flatten());
            continue;
        }
        out.extend_from_slice(&[2, 2, (w >> 8) as u8, (w & 0xFF) as u8]);
        for c in 0..4 {
            plane.clear();
            plane.extend(rgbe.iter().map(|p| p[c]));
            push_rle(&mut out, &plane);
        }
    }
    write_atomically(path, &out)
}

/// Reads a Radiance RGBE file into a film.
pub fn read_hdr(path: &Path) -> Result<Film, ImageError> {
    let bytes = std::fs::read(path).map_err(io_err(path))?;
    parse(&bytes).map_err(|reason| ImageError::Malformed { path: path.to_path_buf(), format: "Radiance HDR", reason })
}

fn parse(bytes: &[u8]) -> Result<Film, String> {
    let mut pos = 0;
    let mut line = || -> Result<&[u8], String> {
        let rest = &bytes[pos..];
        let n = rest.iter().position(|&b| b == b'\n').ok_or("the header ends early")?;
        pos += n + 1;
        Ok(&rest[..n])
    };
    let first = line()?;
    if !first.starts_with(b"#?") {
        return Err("no #?RADIANCE signature".into());
    }
    loop {
        let l = line()?;
        if l.is_empty() {
            break;
        }
        if let Some(format) = l.strip_prefix(b"FORMAT=")
            && format.trim_ascii() != b"32-bit_rle_rgbe"
        {
            return Err(format!("unsupported FORMAT {}", String::from_utf8_lossy(format)));
        }
    }
    let size = String::from_utf8_lossy(line()?).into_owned();
    let parts: Vec<&str> = size.split_whitespace().collect();
    let (h, w) = match parts.as_slice() {
        ["-Y", h, "+X", w] => (h.parse::<u32>().ok(), w.parse::<u32>().ok()),
        _ => (None, None),
    };
    let (Some(h), Some(w)) = (h, w) else {
        return Err(format!("unsupported resolution line {size:?} (glint reads \"-Y height +X width\")"));
    };
    if (w as usize).checked_mul(h as usize).and_then(|n| n.checked_mul(12)).is_none_or(|n| n > MAX_DECODED_BYTES) {
        return Err(format!("{w}x{h} image is too large"));
    }
    let mut film = Film::new(w, h);
    let data = &bytes[pos..];
    let (w, mut at) = (w as usize, 0);
    let short = || "the pixel data ends early".to_string();
    let mut planes = vec![0u8; w * 4];
    for row in film.pixels.chunks_exact_mut(w.max(1)) {
        let rle = RLE_WIDTHS.contains(&w) && data.get(at..at + 4) == Some(&[2, 2, (w >> 8) as u8, (w & 0xFF) as u8]);
        if !rle {
            let flat = data.get(at..at + 4 * w).ok_or_else(short)?;
            for (p, rgbe) in row.iter_mut().zip(flat.chunks_exact(4)) {
                *p = from_rgbe([rgbe[0], rgbe[1], rgbe[2], rgbe[3]]);
            }
            at += 4 * w;
            continue;
        }
        at += 4;
        for plane in planes.chunks_exact_mut(w) {
            let mut x = 0;
            while x < w {
                let code = usize::from(*data.get(at).ok_or_else(short)?);
                if code > 128 {
                    let n = code - 128;
                    let v = *data.get(at + 1).ok_or_else(short)?;
                    plane.get_mut(x..x + n).ok_or("a run goes past the end of its scan line")?.fill(v);
                    (x, at) = (x + n, at + 2);
                } else if code > 0 {
                    let src = data.get(at + 1..at + 1 + code).ok_or_else(short)?;
                    plane.get_mut(x..x + code).ok_or("a run goes past the end of its scan line")?.copy_from_slice(src);
                    (x, at) = (x + code, at + 1 + code);
                } else {
                    return Err("a run of length 0".into());
                }
            }
        }
        for (x, p) in row.iter_mut().enumerate() {
            *p = from_rgbe([planes[x], planes[w + x], planes[2 * w + x], planes[3 * w + x]]);
        }
    }
    Ok(film)
}

#[cfg(test)]
mod tests {
    use super::super::testing::TempDir;
    use super::*;

    /// Within RGBE's precision: half a step of the largest channel's 8-bit mantissa.
    fn assert_close(back: &Film, film: &Film) {
        assert_eq!((back.width, back.height), (film.width, film.height));
        for (i, (b, f)) in back.pixels.iter().zip(&film.pixels).enumerate() {
            let f = f.max(Vec3::ZERO);
            let tolerance = f.max_element() / 256.0 + 1e-30;
            assert!((*b - f).abs().max_element() <= tolerance, "pixel {i}: {b} vs {f}");
        }
    }

    fn pattern(w: u32, h: u32) -> Film {
        let pixels = (0..w * h)
            .map(|i| {
                // Runs (a flat band in the middle) and noise, over a wide range.
                let t = i as f32;
                if (w / 3..2 * w / 3).contains(&(i % w)) {
                    Vec3::new(0.5, 2.0, 1e3)
                } else {
                    Vec3::new((t * 0.7).sin().abs() * 1e4, t * 1e-3, 1.0 / (t + 1.0))
                }
            })
            .collect();
        Film { width: w, height: h, pixels }
    }

    #[test]
    fn round_trips_within_rgbe_precision_run_length_encoded_or_flat() {
        let dir = TempDir::new("hdr");
        for (w, h) in [(300, 7), (5, 4), (8, 1), (1, 1)] {
            let path = dir.0.join(format!("{w}x{h}.hdr"));
            let film = pattern(w, h);
            write_hdr(&path, &film).unwrap();
            assert_close(&read_hdr(&path).unwrap(), &film);
        }
        // The runs were encoded as runs: far smaller than flat RGBE.
        let size = std::fs::metadata(dir.0.join("300x7.hdr")).unwrap().len();
        assert!(size < 300 * 7 * 4 * 3 / 4, "{size} bytes");
        assert!(dir.entries().iter().all(|e| e.ends_with(".hdr")), "{:?}", dir.entries());
    }

    #[test]
    fn values_rgbe_cannot_hold_are_written_as_the_nearest_it_can() {
        let film = Film {
            width: 3,
            height: 1,
            pixels: vec![
                Vec3::new(-1.0, f32::NAN, 2.0),
                Vec3::new(f32::INFINITY, 0.0, 1e-40),
                Vec3::new(1.0, 0.5, 0.25),
            ],
        };
        let back: Vec<Vec3> = film.pixels.iter().map(|&p| from_rgbe(to_rgbe(p))).collect();
        assert_eq!(back[0], Vec3::new(0.0, 0.0, 2.0));
        assert_eq!(back[1], Vec3::new(MAX_VALUE, 0.0, 0.0));
        assert_eq!(MAX_VALUE, 255.0 * 2f32.powi(119));
        assert_eq!(back[2], Vec3::new(1.0, 0.5, 0.25), "powers of two are exact");
        assert_eq!(to_rgbe(Vec3::splat(1e-33)), [0; 4]);
    }

    #[test]
    fn malformed_files_are_refused() {
        let bad = |b: &[u8]| parse(b).unwrap_err();
        assert!(bad(b"P6\n1 1\n").contains("signature"));
        assert!(bad(b"#?RADIANCE\nFORMAT=32-bit_rle_xyze\n\n-Y 1 +X 1\n").contains("FORMAT"));
        assert!(bad(b"#?RADIANCE\n\n+Y 1 +X 1\n").contains("resolution"));
        assert!(bad(b"#?RADIANCE\n\n-Y 100000 +X 100000\n").contains("too large"));
        assert!(bad(b"#?RADIANCE\n\n-Y 1 +X 2\n\x01\x02\x03\x80").contains("ends early"));
        assert!(bad(b"#?RADIANCE\n\n-Y 1 +X 8\n\x02\x02\x00\x08\x89\x00").contains("past the end"));
        let flat = parse(b"#?RADIANCE\n\n-Y 1 +X 1\n\x80\x40\x00\x81").unwrap();
        assert_eq!(flat.pixels, [Vec3::new(1.0, 0.5, 0.0)]);
    }
}
