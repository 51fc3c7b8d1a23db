//! `glint::video::assemble`: animated PNG and GIF always, MP4 where ffmpeg is installed (skipped
//! with a message otherwise), frame order, size checks and the ffmpeg-less fallback.

use glint::image::{RgbImage, compare, read_png, write_png};
use glint::report::thumbnail::box_downscale;
use glint::video::{VideoError, VideoFormat, VideoOptions, assemble, assemble_with, find_ffmpeg};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> TempDir {
        let dir = std::env::temp_dir().join(format!("glint-video-test-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }

    fn names(&self) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(&self.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Frame `i`: a gradient with a white bar at column `i`.
fn frame(i: u32, w: u32, h: u32) -> RgbImage {
    let mut img = RgbImage::new(w, h);
    for y in 0..h {
        for x in 0..w {
            img.put(x, y, [(x * 255 / w.max(1)) as u8, (y * 255 / h.max(1)) as u8, 90]);
        }
        img.put(i % w, y, [255, 255, 255]);
    }
    img
}

/// Writes frames named `f_000.png`, ... in `dir`, given in reverse so that the library must sort.
fn write_frames(dir: &Path, n: u32, w: u32, h: u32) -> Vec<PathBuf> {
    let mut paths: Vec<PathBuf> = (0..n)
        .map(|i| {
            let p = dir.join(format!("f_{i:03}.png"));
            write_png(&p, &frame(i, w, h)).unwrap();
            p
        })
        .collect();
    paths.reverse();
    paths
}

fn chunk_counts(bytes: &[u8]) -> BTreeMap<String, usize> {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let mut counts = BTreeMap::new();
    let mut at = 8;
    while at + 8 <= bytes.len() {
        let len = u32::from_be_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
        *counts.entry(String::from_utf8_lossy(&bytes[at + 4..at + 8]).into_owned()).or_insert(0) += 1;
        at += 12 + len;
    }
    assert_eq!(at, bytes.len(), "chunks do not end at the end of the file");
    counts
}

#[test]
fn three_frames_make_an_animated_png() {
    let dir = TempDir::new("apng");
    let frames = write_frames(&dir.0, 3, 7, 5);
    let out = dir.0.join("anim.apng");
    let v = assemble(&frames, &out, 12).unwrap();
    assert_eq!((v.format, v.frames, v.width, v.height, v.fps), (VideoFormat::Apng, 3, 7, 5, 12));
    assert_eq!(v.path, out);
    assert!(v.note.is_none());
    let bytes = std::fs::read(&out).unwrap();
    assert_eq!(v.bytes, bytes.len() as u64);
    let counts = chunk_counts(&bytes);
    assert_eq!(counts.get("acTL"), Some(&1), "{counts:?}");
    assert_eq!(counts.get("fcTL"), Some(&3), "{counts:?}");
    assert_eq!(counts.get("fdAT"), Some(&2), "{counts:?}");
    // The still image is the first frame in name order, though the frames were given reversed.
    assert_eq!(read_png(&out).unwrap(), frame(0, 7, 5));
    // Nothing else was left in the folder.
    assert_eq!(dir.names(), ["anim.apng", "f_000.png", "f_001.png", "f_002.png"]);
    assert!(v.summary().contains("3 frame(s), 7x5 at 12 fps, animated PNG"), "{}", v.summary());
}

#[test]
fn mp4_without_ffmpeg_falls_back_to_png() {
    let dir = TempDir::new("fallback");
    let frames = write_frames(&dir.0, 2, 4, 4);
    let v = assemble_with(&frames, &dir.0.join("movie.mp4"), &VideoOptions { fps: 30, ffmpeg: None }).unwrap();
    assert_eq!(v.format, VideoFormat::Apng);
    assert_eq!(v.path, dir.0.join("movie.png"));
    assert!(v.note.as_deref().unwrap_or("").contains("ffmpeg not found"), "{:?}", v.note);
    assert!(!dir.0.join("movie.mp4").exists());
    assert_eq!(chunk_counts(&std::fs::read(&v.path).unwrap()).get("fcTL"), Some(&2));
}

#[test]
fn frames_of_another_size_are_named() {
    let dir = TempDir::new("sizes");
    let frames = write_frames(&dir.0, 3, 6, 4);
    write_png(&dir.0.join("f_001.png"), &frame(1, 6, 5)).unwrap();
    write_png(&dir.0.join("f_002.png"), &frame(2, 5, 4)).unwrap();
    let out = dir.0.join("anim.gif");
    let err = assemble(&frames, &out, 30).unwrap_err();
    assert!(matches!(err, VideoError::SizeMismatch { .. }), "{err:?}");
    let msg = err.to_string();
    assert!(msg.starts_with(&format!("{}: frame is 6x5", dir.0.join("f_001.png").display())), "{msg}");
    assert!(msg.contains("f_000.png) is 6x4"), "{msg}");
    assert!(!out.exists());

    let missing = assemble(&[dir.0.join("nope.png")], &out, 30).unwrap_err();
    assert!(missing.to_string().contains("nope.png"), "{missing}");
    let bad_ext = assemble(&frames, &dir.0.join("x.avi"), 30).unwrap_err();
    assert!(matches!(bad_ext, VideoError::UnknownFormat(_)), "{bad_ext:?}");
    let over_frame = assemble(&frames, &dir.0.join("f_000.png"), 30).unwrap_err();
    assert!(matches!(over_frame, VideoError::OutputIsFrame(_)), "{over_frame:?}");
}

/// A minimal GIF reader: the number of image descriptors (frames) and whether the file ends
/// with the trailer, walking the block structure.
fn gif_frames(bytes: &[u8]) -> usize {
    assert_eq!(&bytes[..6], b"GIF89a");
    let packed = bytes[10];
    let mut at = 13 + if packed & 0x80 != 0 { 3 << ((packed & 7) + 1) } else { 0 };
    let skip_sub_blocks = |mut at: usize| {
        while bytes[at] != 0 {
            at += 1 + bytes[at] as usize;
        }
        at + 1
    };
    let mut frames = 0;
    loop {
        match bytes[at] {
            0x21 => at = skip_sub_blocks(at + 2),
            0x2C => {
                frames += 1;
                let packed = bytes[at + 9];
                at += 10 + if packed & 0x80 != 0 { 3 << ((packed & 7) + 1) } else { 0 };
                at = skip_sub_blocks(at + 1);
            }
            0x3B => {
                assert_eq!(at + 1, bytes.len());
                return frames;
            }
            b => panic!("unexpected GIF block 0x{b:02x} at {at}"),
        }
    }
}

#[test]
fn gif_has_every_frame_and_decodes_close_to_the_frames() {
    let dir = TempDir::new("gif");
    let frames = write_frames(&dir.0, 4, 64, 40);
    let out = dir.0.join("anim.gif");
    let v = assemble(&frames, &out, 25).unwrap();
    assert_eq!(v.format, VideoFormat::Gif);
    assert_eq!(gif_frames(&std::fs::read(&out).unwrap()), 4);
    let Some(ffmpeg) = find_ffmpeg() else {
        eprintln!("SKIPPED (decoding check): ffmpeg not installed");
        return;
    };
    // ffmpeg decodes our GIF; each frame should be its source up to palette and dither error,
    // which averages out over the 4 x 4 dither cells.
    let pattern = dir.0.join("back_%d.png");
    let status = std::process::Command::new(ffmpeg)
        .args(["-hide_banner", "-loglevel", "error", "-nostdin", "-y", "-i"])
        .arg(&out)
        .args(["-pix_fmt", "rgb24"])
        .arg(&pattern)
        .stdin(std::process::Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    for i in 0..4 {
        let back = read_png(&dir.0.join(format!("back_{}.png", i + 1))).unwrap();
        assert_eq!((back.width, back.height), (64, 40));
        let c = compare(&box_downscale(&back, 4), &box_downscale(&frame(i, 64, 40), 4), 8).unwrap();
        assert!(c.psnr_db > 38.0, "frame {i}: {}", c.summary());
    }
}

#[test]
fn mp4_through_ffmpeg() {
    let Some(ffmpeg) = find_ffmpeg() else {
        eprintln!("SKIPPED: ffmpeg not installed");
        return;
    };
    let dir = TempDir::new("mp4");
    // Odd dimensions: padded to even for yuv420p.
    let frames = write_frames(&dir.0, 5, 33, 17);
    let out = dir.0.join("movie.mp4");
    let v = assemble_with(&frames, &out, &VideoOptions { fps: 10, ffmpeg: Some(ffmpeg) }).unwrap();
    assert_eq!((v.format, v.frames, v.path.as_path()), (VideoFormat::Mp4, 5, out.as_path()));
    let bytes = std::fs::read(&out).unwrap();
    assert!(bytes.len() > 100, "{} bytes", bytes.len());
    assert_eq!(&bytes[4..8], b"ftyp", "no ftyp box first");
    assert_eq!(dir.names().iter().filter(|n| n.starts_with('.')).count(), 0, "{:?}", dir.names());
}
