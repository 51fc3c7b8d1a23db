//! PNG files: atomic 8-bit RGB writing, and tolerant reading (any colour type and bit depth,
//! reduced to RGB8). The format of the HW1-HW3 images and the course's reference images.

use super::{ImageError, MAX_DECODED_BYTES, RgbImage, byte_len, check_buffer, io_err, write_atomically};
use std::fs::File;
use std::io::BufReader;
use std::path::Path;

/// Writes an 8-bit RGB PNG atomically: the image is encoded into a temporary file in the
/// same directory (`.NAME.tmp-<pid>-<n>`), which is then renamed over `path`.
/// No fsync. On any error the temporary file is removed and `path` is left
/// untouched.
pub fn write_png(path: &Path, img: &RgbImage) -> Result<(), ImageError> {
    check_buffer(img)?;
    let mut encoded = Vec::new();
    {
        let encode_err = |source| ImageError::Encode { path: path.to_path_buf(), source };
        let mut encoder = png::Encoder::new(&mut encoded, img.width, img.height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        // Renders are written often (animations): fast deflate, a little larger files.
        encoder.set_compression(png::Compression::Fast);
        let mut writer = encoder.write_header().map_err(encode_err)?;
        writer.write_image_data(&img.data).map_err(encode_err)?;
        writer.finish().map_err(encode_err)?;
    }

    write_atomically(path, &encoded)
}

/// Reads any PNG (gray, gray+alpha, RGB, RGBA, palette; 1 to 16 bit) into
/// RGB8. 16-bit samples are scaled by rounding, `(v * 255 + 32767) / 65535`;
/// alpha is dropped (not composited); gray is replicated to R, G and B. Only
/// the default image of an APNG is read.
pub fn read_png(path: &Path) -> Result<RgbImage, ImageError> {
    let decode_err = |source| ImageError::Decode { path: path.to_path_buf(), source };
    let unsupported = |reason: String| ImageError::Unsupported { path: path.to_path_buf(), reason };

    let file = File::open(path).map_err(io_err(path))?;
    let mut decoder = png::Decoder::new(BufReader::new(file));
    // Palette -> RGB(A), low bit depths -> 8, tRNS -> alpha; 16 bit is kept
    // so that we can round it ourselves (STRIP_16 truncates).
    decoder.set_transformations(png::Transformations::EXPAND);
    let mut reader = decoder.read_info().map_err(decode_err)?;

    let size = reader.output_buffer_size().filter(|&n| n <= MAX_DECODED_BYTES).ok_or_else(|| {
        let (w, h) = reader.info().size();
        unsupported(format!("{w}x{h} image is too large"))
    })?;
    let mut buf = vec![0; size];
    let info = reader.next_frame(&mut buf).map_err(decode_err)?;

    let channels = match info.color_type {
        png::ColorType::Grayscale => 1,
        png::ColorType::GrayscaleAlpha => 2,
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        png::ColorType::Indexed => {
            return Err(unsupported("palette was not expanded".into()));
        }
    };
    let sample_bytes = match info.bit_depth {
        png::BitDepth::Eight => 1,
        png::BitDepth::Sixteen => 2,
        other => return Err(unsupported(format!("unexpected bit depth {other:?}"))),
    };
    let (width, height) = (info.width, info.height);
    let pixel_bytes = channels * sample_bytes;
    let len = byte_len(width, height).ok_or_else(|| unsupported(format!("{width}x{height} image is too large")))?;
    let row_bytes = width as usize * pixel_bytes;
    if info.line_size < row_bytes || buf.len() < info.line_size * height as usize {
        return Err(unsupported("decoder returned a short frame".into()));
    }

    let sample = |px: &[u8], c: usize| -> u8 {
        if sample_bytes == 1 {
            px[c]
        } else {
            let v = u32::from(u16::from_be_bytes([px[2 * c], px[2 * c + 1]]));
            ((v * 255 + 32767) / 65535) as u8
        }
    };
    let mut data = Vec::with_capacity(len);
    if width > 0 {
        for row in buf.chunks(info.line_size).take(height as usize) {
            for px in row[..row_bytes].chunks_exact(pixel_bytes) {
                if channels < 3 {
                    let g = sample(px, 0);
                    data.extend_from_slice(&[g, g, g]);
                } else {
                    data.extend_from_slice(&[sample(px, 0), sample(px, 1), sample(px, 2)]);
                }
            }
        }
    }
    Ok(RgbImage { width, height, data })
}

#[cfg(test)]
mod tests {
    use super::super::testing::{TempDir, gradient};
    use super::*;
    use std::fs;
    use std::io;

    /// Writes a PNG with an arbitrary colour type / depth using the encoder.
    fn write_raw(
        path: &Path,
        (w, h): (u32, u32),
        color: png::ColorType,
        depth: png::BitDepth,
        data: &[u8],
        palette: Option<&[u8]>,
    ) {
        let file = io::BufWriter::new(File::create(path).unwrap());
        let mut enc = png::Encoder::new(file, w, h);
        enc.set_color(color);
        enc.set_depth(depth);
        if let Some(p) = palette {
            enc.set_palette(p.to_vec());
        }
        let mut writer = enc.write_header().unwrap();
        writer.write_image_data(data).unwrap();
        writer.finish().unwrap();
    }

    fn crc32(bytes: &[u8]) -> u32 {
        let mut crc = !0u32;
        for &b in bytes {
            crc ^= u32::from(b);
            for _ in 0..8 {
                crc = if crc & 1 == 1 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
            }
        }
        !crc
    }

    #[test]
    fn round_trip_leaves_no_temp_file() {
        let dir = TempDir::new("roundtrip");
        let path = dir.0.join("out.png");
        let img = gradient(17, 9);
        write_png(&path, &img).unwrap();
        assert_eq!(read_png(&path).unwrap(), img);
        assert_eq!(dir.entries(), vec!["out.png".to_string()]);

        // Overwriting an existing file works and also leaves nothing behind.
        let img2 = RgbImage::new(4, 5);
        write_png(&path, &img2).unwrap();
        assert_eq!(read_png(&path).unwrap(), img2);
        assert_eq!(dir.entries(), vec!["out.png".to_string()]);
    }

    #[test]
    fn write_to_missing_directory_fails_cleanly() {
        let dir = TempDir::new("missing");
        let path = dir.0.join("no-such-dir").join("out.png");
        let err = write_png(&path, &gradient(2, 2)).unwrap_err();
        assert!(matches!(err, ImageError::Io { .. }), "{err:?}");
        assert!(err.to_string().contains(&*path.to_string_lossy()), "{err}");
        assert!(dir.entries().is_empty());
    }

    #[test]
    fn failed_rename_removes_temp_and_keeps_target() {
        let dir = TempDir::new("rename");
        // A directory in the way makes the final rename fail.
        let path = dir.0.join("out.png");
        fs::create_dir(&path).unwrap();
        fs::write(path.join("keep"), b"x").unwrap();
        let err = write_png(&path, &gradient(2, 2)).unwrap_err();
        assert!(err.to_string().contains("out.png"), "{err}");
        assert_eq!(dir.entries(), vec!["out.png".to_string()]);
        assert!(path.join("keep").exists());
    }

    #[test]
    fn invalid_image_is_rejected_before_touching_disk() {
        let dir = TempDir::new("invalid");
        let path = dir.0.join("out.png");
        let good = gradient(3, 3);
        write_png(&path, &good).unwrap();

        let mut bad = gradient(3, 3);
        bad.data.pop();
        let err = write_png(&path, &bad).unwrap_err();
        assert!(matches!(err, ImageError::BadBuffer { .. }), "{err:?}");
        let empty = RgbImage::new(0, 4);
        assert!(matches!(write_png(&path, &empty), Err(ImageError::Encode { .. })));

        assert_eq!(read_png(&path).unwrap(), good);
        assert_eq!(dir.entries(), vec!["out.png".to_string()]);
    }

    #[test]
    fn read_rejects_non_png_and_missing_files() {
        let dir = TempDir::new("notpng");
        let path = dir.0.join("fake.png");
        fs::write(&path, b"this is not a PNG file at all").unwrap();
        let err = read_png(&path).unwrap_err();
        assert!(matches!(err, ImageError::Decode { .. }), "{err:?}");
        assert!(err.to_string().contains("fake.png"), "{err}");

        // Truncated PNG: a valid header and nothing else.
        let good = dir.0.join("good.png");
        write_png(&good, &gradient(8, 8)).unwrap();
        let bytes = fs::read(&good).unwrap();
        fs::write(&path, &bytes[..40]).unwrap();
        assert!(read_png(&path).is_err());

        let missing = dir.0.join("missing.png");
        let err = read_png(&missing).unwrap_err();
        assert!(matches!(err, ImageError::Io { .. }), "{err:?}");
        assert!(err.to_string().contains("missing.png"), "{err}");
    }

    #[test]
    fn read_rejects_huge_header_without_allocating() {
        let dir = TempDir::new("huge");
        let path = dir.0.join("huge.png");
        write_png(&path, &gradient(4, 4)).unwrap();
        let mut bytes = fs::read(&path).unwrap();
        // IHDR data starts at byte 16 (8 signature + 4 length + 4 type).
        bytes[16..24].copy_from_slice(&[0, 0, 0xff, 0xff, 0, 0, 0xff, 0xff]);
        let crc = crc32(&bytes[12..29]);
        bytes[29..33].copy_from_slice(&crc.to_be_bytes());
        fs::write(&path, &bytes).unwrap();
        let err = read_png(&path).unwrap_err();
        assert!(matches!(err, ImageError::Unsupported { .. }), "{err:?}");
        assert!(err.to_string().contains("huge.png"), "{err}");
        assert!(err.to_string().contains("65535x65535"), "{err}");
    }

    #[test]
    fn read_rgba8_drops_alpha() {
        let dir = TempDir::new("rgba");
        let path = dir.0.join("rgba.png");
        let data = [10, 20, 30, 0, 40, 50, 60, 128, 70, 80, 90, 255];
        let (c, d) = (png::ColorType::Rgba, png::BitDepth::Eight);
        write_raw(&path, (3, 1), c, d, &data, None);
        let img = read_png(&path).unwrap();
        assert_eq!((img.width, img.height), (3, 1));
        assert_eq!(img.data, vec![10, 20, 30, 40, 50, 60, 70, 80, 90]);
    }

    #[test]
    fn read_rgb16_rounds() {
        let dir = TempDir::new("rgb16");
        let path = dir.0.join("rgb16.png");
        // Samples: 0, 65535, 257*100, 511 (rounds to 2; truncation gives 1),
        // 32767 (127.498 -> 127), 32896 (128.0 -> 128).
        let samples: [u16; 6] = [0, 65535, 25700, 511, 32767, 32896];
        let data: Vec<u8> = samples.iter().flat_map(|s| s.to_be_bytes()).collect();
        let (c, d) = (png::ColorType::Rgb, png::BitDepth::Sixteen);
        write_raw(&path, (2, 1), c, d, &data, None);
        let img = read_png(&path).unwrap();
        assert_eq!(img.data, vec![0, 255, 100, 2, 127, 128]);
    }

    #[test]
    fn read_gray_variants() {
        let dir = TempDir::new("gray");
        let path = dir.0.join("gray.png");
        let (gray, ga) = (png::ColorType::Grayscale, png::ColorType::GrayscaleAlpha);

        write_raw(&path, (2, 2), gray, png::BitDepth::Eight, &[0, 50, 200, 255], None);
        let img = read_png(&path).unwrap();
        assert_eq!(img.get(0, 0), [0, 0, 0]);
        assert_eq!(img.get(1, 0), [50, 50, 50]);
        assert_eq!(img.get(0, 1), [200, 200, 200]);
        assert_eq!(img.get(1, 1), [255, 255, 255]);

        // 16-bit gray + alpha: alpha dropped, gray rounded.
        let data: Vec<u8> = [511u16, 0, 65535, 1000].iter().flat_map(|s| s.to_be_bytes()).collect();
        write_raw(&path, (2, 1), ga, png::BitDepth::Sixteen, &data, None);
        assert_eq!(read_png(&path).unwrap().data, vec![2, 2, 2, 255, 255, 255]);

        // 1-bit gray, 3 pixels wide (packed bits, padded row): 1, 0, 1.
        write_raw(&path, (3, 1), gray, png::BitDepth::One, &[0b1010_0000], None);
        assert_eq!(read_png(&path).unwrap().data, vec![255, 255, 255, 0, 0, 0, 255, 255, 255]);
    }

    #[test]
    fn read_palette() {
        let dir = TempDir::new("palette");
        let path = dir.0.join("pal.png");
        let palette = [255, 0, 0, 0, 255, 0, 1, 2, 3];
        let (c, d) = (png::ColorType::Indexed, png::BitDepth::Eight);
        write_raw(&path, (3, 1), c, d, &[2, 0, 1], Some(&palette));
        let img = read_png(&path).unwrap();
        assert_eq!(img.data, vec![1, 2, 3, 255, 0, 0, 0, 255, 0]);
    }
}
