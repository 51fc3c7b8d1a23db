//! Animated GIF (GIF89a), written with the `gif` crate: one global palette of 6 x 7 x 6 = 252
//! colours (more levels of green, to which the eye is most sensitive), 4 x 4 ordered (Bayer)
//! dithering so smooth gradients do not band, a delay of `100/fps` hundredths of a second
//! rounded (at least 1), and the NETSCAPE2.0 extension to loop forever. Rougher than ffmpeg's
//! per-video palettes, but always available. Frames are encoded one at a time.

use super::{VideoError, io_err, read_frame};
use crate::image::RgbImage;
use crate::report::atomic::TempOutput;
use ::gif::{DisposalMethod, Encoder, EncodingError, Frame, Repeat};
use std::borrow::Cow;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// Levels per channel of the palette.
const LEVELS: [u32; 3] = [6, 7, 6];

/// 4 x 4 Bayer matrix (thresholds 0..16).
const BAYER: [[u32; 4]; 4] = [[0, 8, 2, 10], [12, 4, 14, 6], [3, 11, 1, 9], [15, 7, 13, 5]];

/// Writes `frames`, all `size`, to `out` atomically.
pub(super) fn encode(frames: &[PathBuf], out: &Path, fps: u32, size: (u32, u32)) -> Result<(), VideoError> {
    let (Ok(w), Ok(h)) = (u16::try_from(size.0), u16::try_from(size.1)) else {
        let reason = format!("{}x{} frames are too large for GIF (at most 65535 on a side)", size.0, size.1);
        return Err(VideoError::TooLarge { path: out.to_path_buf(), reason });
    };
    let delay = ((100 + fps / 2) / fps).clamp(1, u32::from(u16::MAX)) as u16;
    let tmp = TempOutput::new(out).map_err(io_err(out))?;
    let file = BufWriter::new(tmp.create().map_err(io_err(out))?);
    // The encoder pads the 252 colours to a table of 256 (with black).
    let mut gif = Encoder::new(file, w, h, &palette()).map_err(gif_err(out))?;
    gif.set_repeat(Repeat::Infinite).map_err(gif_err(out))?;
    for frame in frames {
        let img = read_frame(frame, size)?;
        let indices = indices(&img);
        let frame = Frame {
            delay,
            dispose: DisposalMethod::Keep,
            width: w,
            height: h,
            buffer: Cow::Borrowed(&indices),
            ..Frame::default()
        };
        gif.write_frame(&frame).map_err(gif_err(out))?;
    }
    let mut file = gif.into_inner().map_err(gif_err(out))?;
    file.flush().map_err(io_err(out))?;
    drop(file);
    tmp.commit().map_err(io_err(out))
}

/// An encoder's error as an error writing `out` (all but I/O errors are ruled out by the frames
/// written: 8-bit indices into the global palette, as many as the frame has pixels).
fn gif_err(out: &Path) -> impl FnOnce(EncodingError) -> VideoError + '_ {
    move |e| match e {
        EncodingError::Io(source) => io_err(out)(source),
        other => io_err(out)(io::Error::other(other)),
    }
}

/// The palette's colours, `[r, g, b, ...]`.
fn palette() -> Vec<u8> {
    let [nr, ng, nb] = LEVELS;
    (0..nr * ng * nb).flat_map(palette_colour).collect()
}

/// The colour of palette entry `i` (black past the 252 used).
fn palette_colour(i: u32) -> [u8; 3] {
    let [nr, ng, nb] = LEVELS;
    if i >= nr * ng * nb {
        return [0, 0, 0];
    }
    let (r, g, b) = (i / (ng * nb), i / nb % ng, i % nb);
    let level = |v: u32, n: u32| (v * 255 / (n - 1)) as u8;
    [level(r, nr), level(g, ng), level(b, nb)]
}

/// The palette index for the pixel at `(x, y)`, dithered.
fn index_of(rgb: [u8; 3], x: u32, y: u32) -> u8 {
    let t = BAYER[(y % 4) as usize][(x % 4) as usize];
    let q = |v: u8, n: u32| -> u32 {
        // floor(v * (n - 1) / 255 + (t + 0.5) / 16), in integers.
        ((u32::from(v) * (n - 1) * 32 + (2 * t + 1) * 255) / (255 * 32)).min(n - 1)
    };
    let [nr, ng, nb] = LEVELS;
    (q(rgb[0], nr) * ng * nb + q(rgb[1], ng) * nb + q(rgb[2], nb)) as u8
}

/// The dithered palette index of every pixel of `img`, in row order.
fn indices(img: &RgbImage) -> Vec<u8> {
    let w = img.width.max(1);
    (img.data.chunks_exact(3).enumerate())
        .map(|(i, px)| index_of([px[0], px[1], px[2]], i as u32 % w, i as u32 / w))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn palette_and_dither() {
        assert_eq!(palette().len(), 3 * 252);
        assert_eq!(palette_colour(0), [0, 0, 0]);
        assert_eq!(palette_colour(251), [255, 255, 255]);
        assert_eq!(palette_colour(255), [0, 0, 0]);
        for y in 0..4 {
            for x in 0..4 {
                assert_eq!(index_of([0, 0, 0], x, y), 0);
                assert_eq!(index_of([255, 255, 255], x, y), 251);
                // Exact palette colours are kept whatever the threshold.
                assert_eq!(palette_colour(u32::from(index_of([51, 85, 204], x, y))), [51, 85, 204]);
            }
        }
        // A mid gray between two levels dithers into both.
        let idx: std::collections::BTreeSet<u8> = (0..16).map(|i| index_of([25, 25, 25], i % 4, i / 4)).collect();
        assert!(idx.len() > 1, "{idx:?}");
    }

    #[test]
    fn frames_decode_to_their_dithered_indices_with_timing_and_looping() {
        let dir = std::env::temp_dir().join(format!("glint-gif-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (w, h) = (37, 21);
        let images: Vec<RgbImage> = (0..3u32)
            .map(|f| {
                let mut img = RgbImage::new(w, h);
                for (i, px) in img.data.chunks_exact_mut(3).enumerate() {
                    let (x, y) = (i as u32 % w, i as u32 / w);
                    px.copy_from_slice(&[(7 * x + 40 * f) as u8, (11 * y) as u8, ((x * y + f) % 256) as u8]);
                }
                img
            })
            .collect();
        let frames: Vec<PathBuf> = (images.iter().enumerate())
            .map(|(i, img)| {
                let path = dir.join(format!("f_{i}.png"));
                crate::image::write_png(&path, img).unwrap();
                path
            })
            .collect();
        let out = dir.join("anim.gif");
        encode(&frames, &out, 30, (w, h)).unwrap();

        let mut options = ::gif::DecodeOptions::new();
        options.set_color_output(::gif::ColorOutput::Indexed);
        let mut decoder = options.read_info(std::fs::File::open(&out).unwrap()).unwrap();
        let mut padded = palette();
        padded.resize(3 * 256, 0);
        assert_eq!(decoder.global_palette(), Some(&padded[..]));
        assert_eq!((decoder.width(), decoder.height()), (w as u16, h as u16));
        for img in &images {
            let frame = decoder.read_next_frame().unwrap().expect("a frame");
            // 100 / 30 hundredths of a second, rounded.
            assert_eq!(frame.delay, 3);
            assert_eq!(frame.dispose, DisposalMethod::Keep);
            assert_eq!((frame.left, frame.top, frame.width, frame.height), (0, 0, w as u16, h as u16));
            assert_eq!(frame.buffer.as_ref(), &indices(img)[..]);
        }
        assert!(decoder.read_next_frame().unwrap().is_none());
        assert_eq!(decoder.repeat(), Repeat::Infinite);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
