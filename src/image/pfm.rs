//! Portable float maps (`.pfm`): a [`Film`] as raw 32-bit floats, bit for bit. Written as colour
//! (`PF`), little-endian, rows from the bottom as the format has them; read back in colour or
//! gray (`Pf`, replicated to R, G and B), either byte order.

use super::{ImageError, MAX_DECODED_BYTES, check_film, io_err, write_atomically};
use crate::film::Film;
use glam::Vec3;
use std::path::Path;

/// Writes `film` as a colour PFM at `path`, atomically (a temporary file, then a rename).
pub fn write_pfm(path: &Path, film: &Film) -> Result<(), ImageError> {
    check_film(film)?;
    let (w, h) = (film.width as usize, film.height as usize);
    let mut out = format!("PF\n{w} {h}\n-1.0\n").into_bytes();
    out.reserve(w * h * 12);
    for row in film.pixels.chunks_exact(w.max(1)).take(h).rev() {
        for p in row {
            for v in p.to_array() {
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
    }
    write_atomically(path, &out)
}

/// Reads a PFM file (colour or gray) into a film.
pub fn read_pfm(path: &Path) -> Result<Film, ImageError> {
    let bytes = std::fs::read(path).map_err(io_err(path))?;
    parse(&bytes).map_err(|reason| ImageError::Malformed { path: path.to_path_buf(), format: "PFM", reason })
}

fn parse(bytes: &[u8]) -> Result<Film, String> {
    // Three whitespace-separated tokens after the magic, then exactly one whitespace byte.
    let channels = match bytes.get(..2) {
        Some(b"PF") => 3,
        Some(b"Pf") => 1,
        _ => return Err("no PF or Pf signature".into()),
    };
    let mut pos = 2;
    let mut token = || -> Result<String, String> {
        while bytes.get(pos).is_some_and(u8::is_ascii_whitespace) {
            pos += 1;
        }
        let start = pos;
        while bytes.get(pos).is_some_and(|b| !b.is_ascii_whitespace()) {
            pos += 1;
        }
        if start == pos || pos - start > 32 {
            return Err("a bad or missing header field".into());
        }
        Ok(String::from_utf8_lossy(&bytes[start..pos]).into_owned())
    };
    let (w, h, scale) = (token()?, token()?, token()?);
    let (Ok(w), Ok(h), Ok(scale)) = (w.parse::<u32>(), h.parse::<u32>(), scale.parse::<f32>()) else {
        return Err(format!("a bad size or scale: {w} {h} {scale}"));
    };
    if scale == 0.0 || !scale.is_finite() {
        return Err(format!("a bad scale {scale}"));
    }
    if (w as usize).checked_mul(h as usize).and_then(|n| n.checked_mul(12)).is_none_or(|n| n > MAX_DECODED_BYTES) {
        return Err(format!("{w}x{h} image is too large"));
    }
    let data_len = w as usize * h as usize * channels * 4;
    let data = bytes.get(pos + 1..pos + 1 + data_len).ok_or("the pixel data ends early")?;
    let value = |b: &[u8]| {
        let b = [b[0], b[1], b[2], b[3]];
        if scale < 0.0 { f32::from_le_bytes(b) } else { f32::from_be_bytes(b) }
    };
    let mut film = Film::new(w, h);
    let row_bytes = w as usize * channels * 4;
    for (row, src) in film.pixels.chunks_exact_mut((w as usize).max(1)).rev().zip(data.chunks_exact(row_bytes.max(1))) {
        for (p, px) in row.iter_mut().zip(src.chunks_exact(channels * 4)) {
            *p = if channels == 3 {
                Vec3::new(value(&px[..4]), value(&px[4..8]), value(&px[8..]))
            } else {
                Vec3::splat(value(px))
            };
        }
    }
    Ok(film)
}

#[cfg(test)]
mod tests {
    use super::super::testing::{TempDir, hdr_film};
    use super::*;

    #[test]
    fn round_trip_is_bit_exact() {
        let dir = TempDir::new("pfm");
        let path = dir.0.join("out.pfm");
        let mut film = hdr_film(13, 5);
        film.pixels[3] = Vec3::new(f32::NAN, -0.0, f32::NEG_INFINITY);
        write_pfm(&path, &film).unwrap();
        let back = read_pfm(&path).unwrap();
        let bits = |f: &Film| f.pixels.iter().flat_map(|p| p.to_array().map(f32::to_bits)).collect::<Vec<_>>();
        assert_eq!((back.width, back.height), (13, 5));
        assert_eq!(bits(&back), bits(&film));
        // The bottom row comes first in the file.
        let bytes = std::fs::read(&path).unwrap();
        let first = f32::from_le_bytes(bytes[b"PF\n13 5\n-1.0\n".len()..][..4].try_into().unwrap());
        assert_eq!(first.to_bits(), film.get(0, 4).x.to_bits());
        assert_eq!(dir.entries(), ["out.pfm"]);
    }

    #[test]
    fn reads_gray_big_endian_and_refuses_bad_headers() {
        let mut gray = b"Pf 2 1\n1.0\n".to_vec();
        gray.extend([1.5f32, -2.0].iter().flat_map(|v| v.to_be_bytes()));
        assert_eq!(parse(&gray).unwrap().pixels, [Vec3::splat(1.5), Vec3::splat(-2.0)]);
        let bad = |b: &[u8]| parse(b).unwrap_err();
        assert!(bad(b"P6\n1 1\n255\n").contains("signature"));
        assert!(bad(b"PF\n1 x\n-1\n").contains("bad size"));
        assert!(bad(b"PF\n1 1\n0\n").contains("bad scale"));
        assert!(bad(b"PF\n100000 100000\n-1\n").contains("too large"));
        assert!(bad(b"PF\n1 1\n-1\n\x00\x00").contains("ends early"));
        assert!(bad(b"PF\n1").contains("header"));
    }
}
