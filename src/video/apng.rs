//! Animated PNG: every frame stored whole (the first one is also the still image that viewers
//! without APNG support show), a delay of `1/fps` seconds each, looping forever. Frames are read
//! and encoded one at a time, so memory stays at one frame whatever the length.

use super::{VideoError, io_err, read_frame};
use crate::report::atomic::TempOutput;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// Writes `frames`, all `size`, to `out` atomically.
pub(super) fn encode(frames: &[PathBuf], out: &Path, fps: u32, size: (u32, u32)) -> Result<(), VideoError> {
    let n = u32::try_from(frames.len())
        .map_err(|_| VideoError::TooLarge { path: out.to_path_buf(), reason: "too many frames".into() })?;
    let fps = u16::try_from(fps).map_err(|_| VideoError::BadFps(fps))?;
    let tmp = TempOutput::new(out).map_err(io_err(out))?;
    let file = tmp.create().map_err(io_err(out))?;
    let encode_err = |source| VideoError::Encode { path: out.to_path_buf(), source };

    let mut encoder = png::Encoder::new(BufWriter::new(file), size.0, size.1);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    encoder.set_animated(n, 0).map_err(encode_err)?;
    encoder.set_frame_delay(1, fps).map_err(encode_err)?;
    let mut writer = encoder.write_header().map_err(encode_err)?;
    for frame in frames {
        let img = read_frame(frame, size)?;
        writer.write_image_data(&img.data).map_err(encode_err)?;
    }
    writer.finish().map_err(encode_err)?;
    // `finish` flushed the BufWriter into the file it owns, and dropped both.
    tmp.commit().map_err(io_err(out))
}

/// Counts the chunks of each type in a PNG stream (for tests).
#[cfg(test)]
pub(crate) fn chunk_counts(bytes: &[u8]) -> std::collections::BTreeMap<String, usize> {
    let mut counts = std::collections::BTreeMap::new();
    let mut at = 8;
    while at + 8 <= bytes.len() {
        let len = u32::from_be_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]) as usize;
        let kind = String::from_utf8_lossy(&bytes[at + 4..at + 8]).into_owned();
        *counts.entry(kind).or_insert(0) += 1;
        at += 12 + len;
    }
    counts
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::{RgbImage, read_png, write_png};

    #[test]
    fn three_frames_make_one_actl_and_three_fctl() {
        let dir = std::env::temp_dir().join(format!("glint-apng-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let frames: Vec<PathBuf> = (0..3)
            .map(|i| {
                let mut img = RgbImage::new(5, 4);
                img.put(i, 0, [255, 0, 0]);
                let p = dir.join(format!("f{i}.png"));
                write_png(&p, &img).unwrap();
                p
            })
            .collect();
        let out = dir.join("anim.png");
        encode(&frames, &out, 24, (5, 4)).unwrap();
        let counts = chunk_counts(&std::fs::read(&out).unwrap());
        assert_eq!(counts.get("acTL"), Some(&1));
        assert_eq!(counts.get("fcTL"), Some(&3));
        assert_eq!(counts.get("IEND"), Some(&1));
        assert_eq!(read_png(&out).unwrap(), read_png(&frames[0]).unwrap());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
