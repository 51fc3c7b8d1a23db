//! Animated GIF (GIF89a) without dependencies: one global palette of 6 x 7 x 6 = 252 colours
//! (more levels of green, to which the eye is most sensitive), 4 x 4 ordered (Bayer) dithering so
//! smooth gradients do not band, LZW-compressed frames, a delay of `100/fps` hundredths of a
//! second rounded (at least 1), and the NETSCAPE2.0 extension to loop forever. Rougher than
//! ffmpeg's per-video palettes, but always available. Frames are encoded one at a time.

use super::{VideoError, io_err, read_frame};
use crate::image::RgbImage;
use crate::report::atomic::TempOutput;
use std::collections::HashMap;
use std::io::{BufWriter, Write};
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
    let mut file = BufWriter::new(tmp.create().map_err(io_err(out))?);
    let write = |file: &mut BufWriter<_>, bytes: &[u8]| file.write_all(bytes).map_err(io_err(out));

    write(&mut file, &header(w, h))?;
    for frame in frames {
        let img = read_frame(frame, size)?;
        write(&mut file, &frame_block(&img, delay))?;
    }
    write(&mut file, &[0x3B])?;
    file.flush().map_err(io_err(out))?;
    drop(file);
    tmp.commit().map_err(io_err(out))
}

/// Signature, screen descriptor, the global palette (padded to 256 entries) and the loop
/// extension.
fn header(w: u16, h: u16) -> Vec<u8> {
    let mut b = b"GIF89a".to_vec();
    b.extend_from_slice(&w.to_le_bytes());
    b.extend_from_slice(&h.to_le_bytes());
    // Global colour table of 2^(7+1) entries, 8 bits of colour resolution.
    b.extend_from_slice(&[0xF7, 0, 0]);
    for i in 0..256u32 {
        b.extend_from_slice(&palette_colour(i));
    }
    b.extend_from_slice(&[0x21, 0xFF, 0x0B]);
    b.extend_from_slice(b"NETSCAPE2.0");
    b.extend_from_slice(&[3, 1, 0, 0, 0]);
    b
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

/// Graphic control extension, image descriptor and LZW data of one frame.
fn frame_block(img: &RgbImage, delay: u16) -> Vec<u8> {
    let mut b = vec![0x21, 0xF9, 4, 0x04];
    b.extend_from_slice(&delay.to_le_bytes());
    b.extend_from_slice(&[0, 0, 0x2C, 0, 0, 0, 0]);
    b.extend_from_slice(&(img.width as u16).to_le_bytes());
    b.extend_from_slice(&(img.height as u16).to_le_bytes());
    b.push(0);
    let w = img.width.max(1);
    let indices: Vec<u8> = (img.data.chunks_exact(3).enumerate())
        .map(|(i, px)| index_of([px[0], px[1], px[2]], i as u32 % w, i as u32 / w))
        .collect();
    b.push(8);
    for chunk in lzw(&indices).chunks(255) {
        b.push(chunk.len() as u8);
        b.extend_from_slice(chunk);
    }
    b.push(0);
    b
}

/// Bits packed least significant first.
struct BitWriter {
    out: Vec<u8>,
    acc: u32,
    n: u32,
}

impl BitWriter {
    fn put(&mut self, code: u16, bits: u32) {
        self.acc |= u32::from(code) << self.n;
        self.n += bits;
        while self.n >= 8 {
            self.out.push(self.acc as u8);
            self.acc >>= 8;
            self.n -= 8;
        }
    }
}

/// GIF's variable-width LZW over 8-bit indices (minimum code size 8): codes grow from 9 to 12
/// bits; a full table (4096 codes) is cleared.
fn lzw(indices: &[u8]) -> Vec<u8> {
    const CLEAR: u16 = 256;
    const END: u16 = 257;
    let mut w = BitWriter { out: Vec::new(), acc: 0, n: 0 };
    let mut table: HashMap<(u16, u8), u16> = HashMap::with_capacity(4096);
    let (mut next, mut bits) = (258u16, 9u32);
    w.put(CLEAR, bits);
    let mut prefix: Option<u16> = None;
    for &c in indices {
        let Some(p) = prefix else {
            prefix = Some(u16::from(c));
            continue;
        };
        if let Some(&code) = table.get(&(p, c)) {
            prefix = Some(code);
            continue;
        }
        w.put(p, bits);
        if next < 4096 {
            table.insert((p, c), next);
            next += 1;
            if u32::from(next) > 1 << bits && bits < 12 {
                bits += 1;
            }
        } else {
            w.put(CLEAR, bits);
            table.clear();
            (next, bits) = (258, 9);
        }
        prefix = Some(u16::from(c));
    }
    if let Some(p) = prefix {
        w.put(p, bits);
    }
    w.put(END, bits);
    if w.n > 0 {
        w.out.push(w.acc as u8);
    }
    w.out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A straightforward GIF LZW decoder, to check the encoder against.
    fn unlzw(data: &[u8]) -> Vec<u8> {
        let mut dict: Vec<Vec<u8>> = Vec::new();
        let reset = |d: &mut Vec<Vec<u8>>| {
            d.clear();
            d.extend((0..=255u8).map(|i| vec![i]));
            d.push(Vec::new());
            d.push(Vec::new());
        };
        reset(&mut dict);
        let (mut bits, mut pos, mut out, mut prev): (u32, usize, Vec<u8>, Option<Vec<u8>>) = (9, 0, vec![], None);
        loop {
            let mut code = 0usize;
            for k in 0..bits as usize {
                let bit = (data[(pos + k) / 8] >> ((pos + k) % 8)) & 1;
                code |= usize::from(bit) << k;
            }
            pos += bits as usize;
            if code == 256 {
                reset(&mut dict);
                bits = 9;
                prev = None;
                continue;
            }
            if code == 257 {
                return out;
            }
            let entry = if code < dict.len() {
                dict[code].clone()
            } else {
                let p = prev.clone().unwrap();
                let mut e = p.clone();
                e.push(p[0]);
                e
            };
            if let Some(p) = prev
                && dict.len() < 4096
            {
                let mut e = p;
                e.push(entry[0]);
                dict.push(e);
            }
            if dict.len() == 1 << bits && bits < 12 {
                bits += 1;
            }
            out.extend_from_slice(&entry);
            prev = Some(entry);
        }
    }

    #[test]
    fn lzw_round_trips() {
        let mut seed = 12345u32;
        let mut noise = || {
            seed = seed.wrapping_mul(1_103_515_245).wrapping_add(12345);
            (seed >> 16) as u8
        };
        let cases: Vec<Vec<u8>> = vec![
            vec![],
            vec![7],
            vec![0; 10_000],
            (0..20_000).map(|i| (i % 7) as u8).collect(),
            (0..50_000).map(|_| noise()).collect(),
            (0..50_000).map(|_| noise() % 3).collect(),
        ];
        for data in cases {
            assert_eq!(unlzw(&lzw(&data)), data, "length {}", data.len());
        }
    }

    #[test]
    fn palette_and_dither() {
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
}
