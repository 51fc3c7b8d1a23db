//! 8-bit RGB images: the in-memory [`RgbImage`] type, float-to-8-bit
//! conversion, atomic PNG writing, tolerant PNG reading (any colour type and
//! bit depth, reduced to RGB8), and image comparison ([`compare`], PSNR and
//! share of differing pixels) with a difference heat map ([`diff_image`]).
//!
//! This module knows nothing about rendering; it only owns pixels and files.

use std::fs::{self, File};
use std::io::{self, BufReader, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Largest decoded frame (in bytes, before reduction to RGB8) that
/// [`read_png`] accepts, so a corrupt or hostile header cannot make us try to
/// allocate an absurd buffer.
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
        source: png::DecodingError,
    },
    /// `path` is a valid PNG that this module refuses (e.g. too large).
    #[error("unsupported PNG {}: {reason}", path.display())]
    Unsupported { path: PathBuf, reason: String },
    /// The image could not be encoded (e.g. zero width or height).
    #[error("cannot encode PNG for {}", path.display())]
    Encode {
        path: PathBuf,
        #[source]
        source: png::EncodingError,
    },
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

/// Converts a linear float value to 8 bits: clamp to [0, 255], round to
/// nearest (halves away from zero; NaN -> 0).
pub fn to_u8(v: f32) -> u8 {
    if v.is_nan() { 0 } else { v.clamp(0.0, 255.0).round() as u8 }
}

/// The file a scene's `ImageName` is written to, inside the output directory.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputName {
    /// The last path component (`/` and `\\` both separate), ending in `.png`.
    pub file_name: String,
    /// The name had directory parts (`../out/a.png`), which were dropped.
    pub dropped_dirs: bool,
    /// The name did not end in `.png` (`a.exr`, `a`); it was given a `.png` extension.
    pub changed_extension: bool,
}

/// Where an `ImageName` goes: only its file name, so that no scene can write outside the output
/// directory, with `.png` as its extension. An error (saying why) when there is no file name.
pub fn output_file_name(image_name: &str) -> Result<OutputName, String> {
    let name = image_name.trim();
    if let Some(c) = name.chars().find(|c| c.is_control()) {
        return Err(format!("contains the control character {c:?}"));
    }
    let last = name.rsplit(['/', '\\']).next().unwrap_or("");
    if last.is_empty() || last == "." || last == ".." {
        return Err("has no file name".to_string());
    }
    let dropped_dirs = last.len() != name.len();
    let is_png = Path::new(last).extension().is_some_and(|e| e.eq_ignore_ascii_case("png"));
    let file_name =
        if is_png { last.to_string() } else { Path::new(last).with_extension("png").to_string_lossy().into_owned() };
    Ok(OutputName { file_name, dropped_dirs, changed_extension: !is_png })
}

/// Writes a PNG atomically: the image is encoded into a temporary file in the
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

    let name = path.file_name().ok_or_else(|| ImageError::Io {
        path: path.to_path_buf(),
        source: io::Error::new(io::ErrorKind::InvalidInput, "path has no file name"),
    })?;
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let tmp_name = format!(".{}.tmp-{}-{n}", name.to_string_lossy(), std::process::id());
    let tmp = path.with_file_name(tmp_name);

    let mut file = File::create_new(&tmp).map_err(io_err(path))?;
    let result = file.write_all(&encoded).and_then(|()| {
        drop(file);
        fs::rename(&tmp, path)
    });
    if let Err(source) = result {
        // Best effort: the original error is what matters.
        let _ = fs::remove_file(&tmp);
        return Err(ImageError::Io { path: path.to_path_buf(), source });
    }
    Ok(())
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

/// The result of [`compare`].
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// `10 * log10(255^2 / mse)`; `f64::INFINITY` when identical.
    pub psnr_db: f64,
    /// Mean squared error over all `w * h * 3` 8-bit channel values.
    pub mse: f64,
    /// Share of pixels (0..=1) where any channel differs by more than
    /// `threshold` levels.
    pub differing_share: f64,
    /// The threshold used for `differing_share`.
    pub threshold: u8,
    /// Largest absolute channel difference.
    pub max_diff: u8,
    /// `(x, y)` of the first pixel (row-major) with `max_diff`; `(0, 0)` when
    /// identical.
    pub worst_pixel: (u32, u32),
}

impl Comparison {
    /// One line for humans, e.g. `PSNR 48.21 dB, 0.35% of pixels differ by
    /// more than 8 levels (max 37 at 120,44)`; PSNR reads `inf` if identical.
    pub fn summary(&self) -> String {
        let psnr = if self.psnr_db.is_finite() { format!("{:.2}", self.psnr_db) } else { "inf".to_string() };
        format!(
            "PSNR {psnr} dB, {:.2}% of pixels differ by more than {} levels (max {} at {},{})",
            self.differing_share * 100.0,
            self.threshold,
            self.max_diff,
            self.worst_pixel.0,
            self.worst_pixel.1
        )
    }
}

fn check_pair(a: &RgbImage, b: &RgbImage) -> Result<(), ImageError> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(ImageError::SizeMismatch { a: (a.width, a.height), b: (b.width, b.height) });
    }
    check_buffer(a)?;
    check_buffer(b)
}

/// Maximum absolute channel difference of two pixels.
fn pixel_diff(pa: &[u8], pb: &[u8]) -> u8 {
    pa.iter().zip(pb).map(|(&x, &y)| x.abs_diff(y)).max().unwrap_or(0)
}

/// Compares two images of the same size; `threshold` is in 8-bit levels.
pub fn compare(a: &RgbImage, b: &RgbImage, threshold: u8) -> Result<Comparison, ImageError> {
    check_pair(a, b)?;
    let mut sum_sq: u64 = 0;
    let mut differing: u64 = 0;
    let mut max_diff = 0;
    let mut worst = 0;
    for (i, (pa, pb)) in a.data.chunks_exact(3).zip(b.data.chunks_exact(3)).enumerate() {
        for (&x, &y) in pa.iter().zip(pb) {
            let d = u64::from(x.abs_diff(y));
            sum_sq += d * d;
        }
        let d = pixel_diff(pa, pb);
        if d > threshold {
            differing += 1;
        }
        if d > max_diff {
            max_diff = d;
            worst = i;
        }
    }
    let pixels = a.data.len() / 3;
    let (mse, differing_share) =
        if pixels == 0 { (0.0, 0.0) } else { (sum_sq as f64 / a.data.len() as f64, differing as f64 / pixels as f64) };
    let psnr_db = if mse == 0.0 { f64::INFINITY } else { 10.0 * (255.0 * 255.0 / mse).log10() };
    let w = a.width.max(1) as usize;
    Ok(Comparison {
        psnr_db,
        mse,
        differing_share,
        threshold,
        max_diff,
        worst_pixel: ((worst % w) as u32, (worst / w) as u32),
    })
}

/// Colour ramp stops (difference in levels, colour). Blue is reached at 8
/// levels, the CLI's threshold, so anything bluer than blue is "within
/// tolerance"; red means 64 levels or more.
const RAMP: [(u8, [u8; 3]); 5] =
    [(0, [0, 0, 0]), (8, [0, 0, 255]), (16, [0, 255, 0]), (32, [255, 255, 0]), (64, [255, 0, 0])];

/// Differences at or below this many levels are drawn as a dim gray copy of
/// the first image instead of on the ramp.
const DIM_LIMIT: u8 = 2;

fn ramp(d: u8) -> [u8; 3] {
    for pair in RAMP.windows(2) {
        let ((d0, c0), (d1, c1)) = (pair[0], pair[1]);
        if d <= d1 {
            let t = i32::from(d - d0);
            let span = i32::from(d1 - d0);
            return std::array::from_fn(|k| {
                let (lo, hi) = (i32::from(c0[k]), i32::from(c1[k]));
                (lo + (hi - lo) * t / span) as u8
            });
        }
    }
    RAMP[RAMP.len() - 1].1
}

/// A difference heat map the size of the inputs: per pixel the maximum
/// channel `|a - b|` on a colour ramp (black at 0 -> blue at 8 -> green at 16
/// -> yellow at 32 -> red at >= 64 levels). Pixels that differ by at most 2
/// levels show a dim gray copy of `a` (luma / 4) so the picture stays
/// recognisable.
pub fn diff_image(a: &RgbImage, b: &RgbImage) -> Result<RgbImage, ImageError> {
    check_pair(a, b)?;
    let mut data = Vec::with_capacity(a.data.len());
    for (pa, pb) in a.data.chunks_exact(3).zip(b.data.chunks_exact(3)) {
        let d = pixel_diff(pa, pb);
        if d <= DIM_LIMIT {
            // Rec. 709 luma weights in 1/1024ths, then quartered.
            let luma = (218 * u32::from(pa[0]) + 732 * u32::from(pa[1]) + 74 * u32::from(pa[2])) / 1024;
            let g = (luma / 4) as u8;
            data.extend_from_slice(&[g, g, g]);
        } else {
            data.extend_from_slice(&ramp(d));
        }
    }
    Ok(RgbImage { width: a.width, height: a.height, data })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unique scratch directory, removed on drop.
    struct TempDir(PathBuf);

    impl TempDir {
        fn new(tag: &str) -> Self {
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

        fn entries(&self) -> Vec<String> {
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

    fn gradient(w: u32, h: u32) -> RgbImage {
        let mut img = RgbImage::new(w, h);
        for y in 0..h {
            for x in 0..w {
                img.put(x, y, [(x * 37) as u8, (y * 59) as u8, ((x + y) * 11) as u8]);
            }
        }
        img
    }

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

    #[test]
    fn output_names_stay_in_the_output_directory() {
        let ok = |n: &str| output_file_name(n).unwrap();
        assert_eq!(
            ok("a.png"),
            OutputName { file_name: "a.png".into(), dropped_dirs: false, changed_extension: false }
        );
        let up = ok("../../etc/x.PNG");
        assert_eq!((up.file_name.as_str(), up.dropped_dirs), ("x.PNG", true));
        assert_eq!(ok("/abs/dir/y.png").file_name, "y.png");
        assert_eq!(ok("..\\win\\z.png").file_name, "z.png");
        let exr = ok("sub/hdr.exr");
        assert_eq!((exr.file_name.as_str(), exr.dropped_dirs, exr.changed_extension), ("hdr.png", true, true));
        assert_eq!(ok("noext").file_name, "noext.png");
        for bad in ["", "..", ".", "dir/", "../..", "a/b/..", "x\0.png", "a\nb.png"] {
            assert!(output_file_name(bad).is_err(), "{bad:?}");
        }
    }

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

    #[test]
    fn compare_identical() {
        let a = gradient(5, 4);
        let c = compare(&a, &a.clone(), 8).unwrap();
        assert_eq!(c.psnr_db, f64::INFINITY);
        assert_eq!(c.mse, 0.0);
        assert_eq!(c.differing_share, 0.0);
        assert_eq!(c.max_diff, 0);
        assert_eq!(c.threshold, 8);
        assert_eq!(c.summary(), "PSNR inf dB, 0.00% of pixels differ by more than 8 levels (max 0 at 0,0)");
    }

    #[test]
    fn compare_known_mse() {
        let a = RgbImage::new(1, 1);
        let mut b = RgbImage::new(1, 1);
        b.put(0, 0, [255, 0, 0]);
        let c = compare(&a, &b, 8).unwrap();
        assert!((c.mse - 255.0 * 255.0 / 3.0).abs() < 1e-9);
        assert!((c.psnr_db - 10.0 * 3f64.log10()).abs() < 1e-9);
        assert!((c.psnr_db - 4.771).abs() < 1e-3);
        assert_eq!(c.differing_share, 1.0);
        assert_eq!(c.max_diff, 255);
        assert_eq!(c.worst_pixel, (0, 0));
        assert_eq!(c.summary(), "PSNR 4.77 dB, 100.00% of pixels differ by more than 8 levels (max 255 at 0,0)");
    }

    #[test]
    fn differing_share_counts_pixels_and_respects_threshold() {
        let a = RgbImage::new(2, 2);
        let mut b = RgbImage::new(2, 2);
        b.put(0, 0, [9, 9, 0]); // two channels over the threshold: one pixel
        b.put(1, 0, [0, 0, 8]); // exactly at the threshold: not counted
        let c = compare(&a, &b, 8).unwrap();
        assert_eq!(c.differing_share, 0.25);
        assert_eq!(c.max_diff, 9);
        assert_eq!(c.worst_pixel, (0, 0));

        // Worst pixel is the first one with the maximum, in row-major order.
        b.put(1, 1, [0, 20, 0]);
        b.put(0, 1, [20, 0, 0]);
        let c = compare(&a, &b, 8).unwrap();
        assert_eq!(c.differing_share, 0.75);
        assert_eq!((c.max_diff, c.worst_pixel), (20, (0, 1)));

        // Threshold 0 counts every differing pixel.
        assert_eq!(compare(&a, &b, 0).unwrap().differing_share, 1.0);
    }

    #[test]
    fn size_mismatch_is_an_error() {
        let (a, b) = (RgbImage::new(4, 3), RgbImage::new(3, 4));
        let err = compare(&a, &b, 8).unwrap_err();
        assert!(matches!(err, ImageError::SizeMismatch { .. }), "{err:?}");
        assert_eq!(err.to_string(), "image size mismatch: 4x3 vs 3x4");
        assert!(diff_image(&a, &b).is_err());
    }

    #[test]
    fn diff_image_colours() {
        let a = gradient(6, 5);
        let d = diff_image(&a, &a).unwrap();
        assert_eq!((d.width, d.height, d.data.len()), (6, 5, 90));
        for px in d.data.chunks_exact(3) {
            assert_ne!(px, [255, 0, 0]);
            assert!(px[0] == px[1] && px[1] == px[2] && px[0] < 64, "{px:?}");
        }

        let mut b = a.clone();
        b.put(0, 0, [a.get(0, 0)[0].wrapping_add(128), 0, 0]);
        let mut c = a.clone();
        let p = a.get(1, 0);
        c.put(1, 0, [p[0], p[1], p[2] ^ 8]); // 8 levels -> pure blue
        let d = diff_image(&a, &b).unwrap();
        assert_eq!(d.get(0, 0), [255, 0, 0]);
        assert_eq!(diff_image(&a, &c).unwrap().get(1, 0), [0, 0, 255]);
        assert_eq!(ramp(3), [0, 0, 95]);
        assert_eq!(ramp(16), [0, 255, 0]);
        assert_eq!(ramp(32), [255, 255, 0]);
        assert_eq!(ramp(64), [255, 0, 0]);
        assert_eq!(ramp(255), [255, 0, 0]);
    }
}
