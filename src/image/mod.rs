//! Images and their files: the in-memory 8-bit [`RgbImage`], float-to-8-bit conversion, the
//! file formats (PNG in [`png`]: 8-bit, read tolerantly; OpenEXR in [`exr`]: linear float, read
//! and written; Radiance RGBE in [`hdr`] and PFM in [`pfm`]: linear float, written and read),
//! the choice of format by a file's extension and the file an `ImageName` becomes ([`output`]),
//! image comparison ([`mod@compare`]: PSNR, share of differing pixels, relative RMSE of floats) and
//! difference heat maps ([`diff`]).
//!
//! Every writer is atomic: the file is encoded in memory, written under a temporary name in the
//! target's directory and renamed over the target, so no reader ever sees a partial image.
//!
//! This module knows nothing about rendering; it only owns pixels and files. Float images are
//! [`Film`]s; 8-bit images are made from them by [`crate::develop`].

pub mod compare;
pub mod diff;
pub mod exr;
pub mod flip;
pub mod hdr;
pub mod output;
pub mod pfm;
pub mod png;

pub use self::compare::{Comparison, FloatComparison, compare, compare_float};
pub use self::diff::diff_image;
pub use self::exr::{read_exr, write_exr};
pub use self::hdr::{read_hdr, write_hdr};
pub use self::output::{AnyImage, ImageFormat, OutputName, output_file_name, read_image, read_rgb8, write_film};
pub use self::pfm::{read_pfm, write_pfm};
pub use self::png::{read_png, write_png};

use crate::film::Film;
use std::fs::{self, File};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Largest decoded image (in bytes, before reduction to RGB8 or RGB float) that the readers
/// accept, so a corrupt or hostile header cannot make us try to allocate an absurd buffer.
const MAX_DECODED_BYTES: usize = 1 << 30;

/// An 8-bit RGB image.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RgbImage {
    pub width: u32,
    pub height: u32,
    /// Row-major, top row first, RGB interleaved; `len == width * height * 3`.
    pub data: Vec<u8>,
}

impl RgbImage {
    /// A black image.
    ///
    /// # Panics
    /// If `width * height * 3` does not fit in `usize`.
    pub fn new(width: u32, height: u32) -> Self {
        let len = byte_len(width, height).expect("image dimensions overflow usize");
        Self { width, height, data: vec![0; len] }
    }

    /// The pixel at column `x`, row `y` (row 0 is the top).
    ///
    /// # Panics
    /// If `(x, y)` is outside the image.
    pub fn get(&self, x: u32, y: u32) -> [u8; 3] {
        let i = self.index(x, y);
        [self.data[i], self.data[i + 1], self.data[i + 2]]
    }

    /// Sets the pixel at column `x`, row `y` (row 0 is the top).
    ///
    /// # Panics
    /// If `(x, y)` is outside the image.
    pub fn put(&mut self, x: u32, y: u32, rgb: [u8; 3]) {
        let i = self.index(x, y);
        self.data[i..i + 3].copy_from_slice(&rgb);
    }

    fn index(&self, x: u32, y: u32) -> usize {
        assert!(x < self.width && y < self.height, "pixel ({x}, {y}) outside {}x{} image", self.width, self.height);
        (y as usize * self.width as usize + x as usize) * 3
    }
}

/// `width * height * 3`, or `None` on overflow.
fn byte_len(width: u32, height: u32) -> Option<usize> {
    (width as usize).checked_mul(height as usize)?.checked_mul(3)
}

/// Errors from reading, writing and comparing images.
///
/// The `Display` text names the file (or the sizes); the underlying cause is
/// available through [`std::error::Error::source`] (e.g. printed by
/// `anyhow`'s `{:#}` / `{:?}`).
#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    /// A file-system operation on `path` failed.
    #[error("I/O error on {}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: io::Error,
    },
    /// `path` is not a PNG the decoder understands (or is corrupt).
    #[error("cannot decode PNG {}", path.display())]
    Decode {
        path: PathBuf,
        #[source]
        source: ::png::DecodingError,
    },
    /// `path` is a valid PNG that this module refuses (e.g. too large).
    #[error("unsupported PNG {}: {reason}", path.display())]
    Unsupported { path: PathBuf, reason: String },
    /// The image could not be encoded (e.g. zero width or height).
    #[error("cannot encode PNG for {}", path.display())]
    Encode {
        path: PathBuf,
        #[source]
        source: ::png::EncodingError,
    },
    /// `path` could not be read or written as OpenEXR (corrupt, no R, G and B channels, an
    /// empty image, ...).
    #[error("cannot {} OpenEXR {}", if *.writing { "encode" } else { "decode" }, path.display())]
    Exr {
        path: PathBuf,
        writing: bool,
        #[source]
        source: ::exr::error::Error,
    },
    /// `path` is not a valid file of `format` (a Radiance HDR or PFM file), or one this module
    /// refuses (e.g. too large).
    #[error("cannot read {format} {}: {reason}", path.display())]
    Malformed { path: PathBuf, format: &'static str, reason: String },
    /// `path` has no extension of a format glint reads or writes.
    #[error("{}: unknown image format (glint {} {})", path.display(), if *.writing { "writes" } else { "reads" }, ImageFormat::LIST)]
    UnknownFormat { path: PathBuf, writing: bool },
    /// The pixel buffer length does not match the dimensions.
    #[error("invalid image: {width}x{height} needs {expected} bytes, buffer has {actual}")]
    BadBuffer { width: u32, height: u32, expected: usize, actual: usize },
    /// Two images that must have the same size do not.
    #[error("image size mismatch: {}x{} vs {}x{}", a.0, a.1, b.0, b.1)]
    SizeMismatch { a: (u32, u32), b: (u32, u32) },
}

fn io_err(path: &Path) -> impl FnOnce(io::Error) -> ImageError + '_ {
    move |source| ImageError::Io { path: path.to_path_buf(), source }
}

fn check_buffer(img: &RgbImage) -> Result<(), ImageError> {
    let expected = byte_len(img.width, img.height);
    if expected == Some(img.data.len()) {
        Ok(())
    } else {
        Err(ImageError::BadBuffer {
            width: img.width,
            height: img.height,
            expected: expected.unwrap_or(usize::MAX),
            actual: img.data.len(),
        })
    }
}

/// Refuses a film whose pixel buffer does not match its size (3 channels counted as "bytes" in
/// the error), before a float writer touches the disk.
fn check_film(film: &Film) -> Result<(), ImageError> {
    let expected = (film.width as usize).checked_mul(film.height as usize);
    if expected == Some(film.pixels.len()) {
        Ok(())
    } else {
        Err(ImageError::BadBuffer {
            width: film.width,
            height: film.height,
            expected: expected.map_or(usize::MAX, |n| n.saturating_mul(3)),
            actual: film.pixels.len().saturating_mul(3),
        })
    }
}

/// Converts a linear float value to 8 bits: clamp to [0, 255], round to
/// nearest (halves away from zero; NaN -> 0).
pub fn to_u8(v: f32) -> u8 {
    if v.is_nan() { 0 } else { v.clamp(0.0, 255.0).round() as u8 }
}

/// Writes `bytes` to `path` atomically: into a temporary file in the same directory
/// (`.NAME.tmp-<pid>-<n>`), which is flushed to the disk (`fsync`) and then renamed over `path`,
/// and the directory flushed after the rename: a crash or power cut at any moment leaves either
/// the old image or the new one, never an empty or partial file under `path`. On any error the
/// temporary file is removed and `path` is left untouched; a render killed before its rename
/// leaves the temporary file, which [`remove_stale_temp_files`] removes on the next run.
fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), ImageError> {
    let name = path.file_name().ok_or_else(|| ImageError::Io {
        path: path.to_path_buf(),
        source: io::Error::new(io::ErrorKind::InvalidInput, "path has no file name"),
    })?;
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let tmp_name = format!(".{}.tmp-{}-{n}", name.to_string_lossy(), std::process::id());
    let tmp = path.with_file_name(tmp_name);

    let mut file = File::create_new(&tmp).map_err(io_err(path))?;
    let result = file.write_all(bytes).and_then(|()| file.sync_all()).and_then(|()| {
        drop(file);
        fs::rename(&tmp, path)
    });
    if let Err(source) = result {
        // Best effort: the original error is what matters.
        let _ = fs::remove_file(&tmp);
        return Err(ImageError::Io { path: path.to_path_buf(), source });
    }
    sync_dir(path);
    Ok(())
}

/// Flushes the directory of `path` to the disk, so that a rename into it survives a power cut.
/// Best effort: the file itself is complete already, and not every system can sync a directory.
pub(crate) fn sync_dir(path: &Path) {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

/// Whether `name` is one of our temporary files (`.NAME.tmp-<pid>-<n>`), and if so its pid.
fn temp_file_pid(name: &str) -> Option<u32> {
    let rest = name.strip_prefix('.')?;
    let (target, tail) = rest.rsplit_once(".tmp-")?;
    let (pid, n) = tail.split_once('-')?;
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    (!target.is_empty() && digits(pid) && digits(n)).then(|| pid.parse().ok()).flatten()
}

/// Whether process `pid` is running. Only Linux can tell (`/proc`); elsewhere every process
/// counts as running, so that nothing another run may still be writing is removed.
fn process_alive(pid: u32) -> bool {
    if !Path::new("/proc/self").exists() {
        return true;
    }
    Path::new("/proc").join(pid.to_string()).exists()
}

/// Removes the temporary files of our own naming (`.NAME.tmp-<pid>-<n>`, see
/// [`write_atomically`]) in `dir` whose process is no longer running: what a run killed between
/// creating a temporary file and renaming it left behind. Files of running processes (another
/// glint writing into the same directory, or this one) and every other file stay. Returns the
/// names removed.
pub fn remove_stale_temp_files(dir: &Path) -> io::Result<Vec<String>> {
    let own = std::process::id();
    let mut removed = Vec::new();
    for entry in fs::read_dir(dir)? {
        let Ok(entry) = entry else { continue };
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(pid) = temp_file_pid(&name) else { continue };
        if pid == own || process_alive(pid) || !entry.file_type().is_ok_and(|t| t.is_file()) {
            continue;
        }
        if fs::remove_file(entry.path()).is_ok() {
            removed.push(name);
        }
    }
    removed.sort();
    Ok(removed)
}

/// Helpers of the tests of this module's files.
#[cfg(test)]
pub(crate) mod testing {
    use crate::film::Film;
    use glam::Vec3;
    use std::fs;
    use std::path::PathBuf;
    use std::sync::atomic::{AtomicU64, Ordering};

    /// A unique scratch directory, removed on drop.
    pub(crate) struct TempDir(pub(crate) PathBuf);

    impl TempDir {
        pub(crate) fn new(tag: &str) -> Self {
            static N: AtomicU64 = AtomicU64::new(0);
            let nanos =
                std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos()).unwrap_or(0);
            let dir = std::env::temp_dir().join(format!(
                "glint-image-{tag}-{}-{nanos}-{}",
                std::process::id(),
                N.fetch_add(1, Ordering::Relaxed)
            ));
            fs::create_dir_all(&dir).unwrap();
            TempDir(dir)
        }

        pub(crate) fn entries(&self) -> Vec<String> {
            let mut v: Vec<String> =
                fs::read_dir(&self.0).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
            v.sort();
            v
        }
    }

    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = fs::remove_dir_all(&self.0);
        }
    }

    /// An 8-bit test pattern.
    pub(crate) fn gradient(w: u32, h: u32) -> super::RgbImage {
        let mut img = super::RgbImage::new(w, h);
        for y in 0..h {
            for x in 0..w {
                img.put(x, y, [(x * 37) as u8, (y * 59) as u8, ((x + y) * 11) as u8]);
            }
        }
        img
    }

    /// A float test pattern with values no 8-bit or 16-bit format holds: tiny, huge, negative,
    /// subnormal, with every mantissa bit in use.
    pub(crate) fn hdr_film(w: u32, h: u32) -> Film {
        let pixels = (0..w * h)
            .map(|i| {
                let t = i as f32;
                Vec3::new(t * 1.000_123_4 + 0.1, (t * 0.37).sin() * 1e4, 1.0 / (t + 3.0) - 0.05)
            })
            .collect();
        let mut f = Film { width: w, height: h, pixels };
        f.pixels[0] = Vec3::new(1e-40, 6.5e4, 3.4e38);
        f
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn stale_temp_files_are_recognised_by_their_name() {
        use super::temp_file_pid;
        assert_eq!(temp_file_pid(".out.png.tmp-1234-0"), Some(1234));
        assert_eq!(temp_file_pid(".a.tmp-b.exr.tmp-7-12"), Some(7));
        for other in ["out.png.tmp-1-0", ".out.png.tmp-1", ".out.png.tmp--0", ".tmp-1-0", ".x.tmp-1-0a", ".x.tmp-a-0"] {
            assert_eq!(temp_file_pid(other), None, "{other}");
        }
    }

    use super::testing::gradient;
    use super::*;

    #[test]
    fn to_u8_rounds_and_clamps() {
        assert_eq!(to_u8(0.0), 0);
        assert_eq!(to_u8(0.49), 0);
        assert_eq!(to_u8(0.5), 1);
        assert_eq!(to_u8(127.5), 128);
        assert_eq!(to_u8(254.4), 254);
        assert_eq!(to_u8(254.6), 255);
        assert_eq!(to_u8(255.0), 255);
        assert_eq!(to_u8(300.0), 255);
        assert_eq!(to_u8(f32::INFINITY), 255);
        assert_eq!(to_u8(-3.0), 0);
        assert_eq!(to_u8(f32::NEG_INFINITY), 0);
        assert_eq!(to_u8(f32::NAN), 0);
    }

    #[test]
    fn get_put() {
        let mut img = RgbImage::new(3, 2);
        assert_eq!(img.data.len(), 18);
        assert!(img.data.iter().all(|&v| v == 0));
        img.put(2, 1, [1, 2, 3]);
        assert_eq!(img.get(2, 1), [1, 2, 3]);
        assert_eq!(&img.data[15..18], &[1, 2, 3]);
        assert_eq!(img.get(0, 1), [0, 0, 0]);
    }

    #[test]
    #[should_panic(expected = "outside")]
    fn get_out_of_bounds_panics() {
        RgbImage::new(3, 2).get(3, 0);
    }

    #[test]
    fn bad_buffers_are_named() {
        let mut bad = gradient(3, 3);
        bad.data.pop();
        assert!(matches!(check_buffer(&bad), Err(ImageError::BadBuffer { expected: 27, actual: 26, .. })));
        let mut film = Film::new(2, 2);
        film.pixels.pop();
        assert!(matches!(check_film(&film), Err(ImageError::BadBuffer { expected: 12, actual: 9, .. })));
    }
}
