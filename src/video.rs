//! Animations from rendered frames: [`assemble`] turns a sequence of PNG frames of one size into
//! a video file.
//!
//! The output's extension picks the format:
//!
//! | extension      | written by                                              |
//! | -------------- | ------------------------------------------------------- |
//! | `.mp4`         | `ffmpeg` (H.264, yuv420p, padded to even dimensions) when it is on `PATH`; otherwise an animated PNG beside it (`OUT.png`), and [`VideoOutput::note`] says so |
//! | `.png`, `.apng`| the `png` crate: an animated PNG, every frame whole, looping forever |
//! | `.gif`         | the `gif` crate, over a fixed 252-colour palette with our ordered dithering, looping forever |
//!
//! Frames are taken in file-name order whatever order they are given in ([`sort_frames`]), so
//! `frame_10.png` comes after `frame_09.png` as long as the numbers are zero-padded (the course's
//! animations are). Every frame must have the first frame's size; the error names the first that
//! does not. The output is written under a temporary name and renamed once complete, so a failure
//! never leaves a truncated video behind.

mod apng;
mod ffmpeg;
mod gif;

use crate::image::ImageError;
use std::fmt;
use std::fs::File;
use std::io::{self, BufReader};
use std::path::{Path, PathBuf};

pub use ffmpeg::find_ffmpeg;

/// Highest frame rate accepted (GIF delays are whole hundredths of a second; APNG's are `1/fps`).
pub const MAX_FPS: u32 = 1000;

/// The kind of file written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VideoFormat {
    /// H.264 in an MP4 container, by `ffmpeg`.
    Mp4,
    /// Animated PNG, by the `png` crate.
    Apng,
    /// Animated GIF, by our encoder.
    Gif,
}

impl fmt::Display for VideoFormat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            VideoFormat::Mp4 => "MP4 (H.264, by ffmpeg)",
            VideoFormat::Apng => "animated PNG",
            VideoFormat::Gif => "animated GIF",
        })
    }
}

/// What [`assemble`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct VideoOutput {
    /// The file written: the requested one, or `OUT.png` when an MP4 was asked for without ffmpeg.
    pub path: PathBuf,
    pub format: VideoFormat,
    pub frames: usize,
    /// Size of the frames (the MP4 may be one pixel wider or taller, padded to even dimensions).
    pub width: u32,
    pub height: u32,
    pub fps: u32,
    /// Size of the file in bytes.
    pub bytes: u64,
    /// Something the user should know, e.g. that ffmpeg was not found and what was written instead.
    pub note: Option<String>,
}

impl VideoOutput {
    /// One line for humans: `out.mp4: 360 frames, 800x800 at 30 fps, MP4 (H.264, by ffmpeg), 3.2 MiB`.
    pub fn summary(&self) -> String {
        let mut s = format!(
            "{}: {} frame(s), {}x{} at {} fps, {}, {:.1} MiB",
            self.path.display(),
            self.frames,
            self.width,
            self.height,
            self.fps,
            self.format,
            self.bytes as f64 / (1024.0 * 1024.0)
        );
        if let Some(note) = &self.note {
            s += &format!(" ({note})");
        }
        s
    }
}

/// How to assemble; [`assemble`] uses `ffmpeg: find_ffmpeg()`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VideoOptions {
    /// Frames per second, 1 to [`MAX_FPS`].
    pub fps: u32,
    /// The ffmpeg executable to use for `.mp4`; `None` writes an animated PNG instead.
    pub ffmpeg: Option<PathBuf>,
}

/// Errors of [`assemble`]; each names the file it concerns.
#[derive(Debug, thiserror::Error)]
pub enum VideoError {
    #[error("no frames to assemble")]
    NoFrames,
    #[error("frame rate {0} is out of range (1 to {MAX_FPS} frames per second)")]
    BadFps(u32),
    #[error("{}: unknown video format (use .mp4, .png, .apng or .gif)", .0.display())]
    UnknownFormat(PathBuf),
    #[error(
        "{}: frame is {}x{}, but the first frame ({}) is {}x{}; all frames must have the same size",
        .frame.display(), .size.0, .size.1, .first.display(), .first_size.0, .first_size.1
    )]
    SizeMismatch { frame: PathBuf, size: (u32, u32), first: PathBuf, first_size: (u32, u32) },
    #[error("{}: {reason}", .path.display())]
    TooLarge { path: PathBuf, reason: String },
    #[error("{}: the output is one of the frames", .0.display())]
    OutputIsFrame(PathBuf),
    #[error(transparent)]
    Image(#[from] ImageError),
    #[error("{}: {source}", .path.display())]
    Io { path: PathBuf, source: io::Error },
    #[error("{}: cannot encode: {source}", .path.display())]
    Encode { path: PathBuf, source: png::EncodingError },
    /// ffmpeg ran and failed; `stderr` is the end of what it said.
    #[error("{}: ffmpeg failed ({status}): {stderr}", .path.display())]
    Ffmpeg { path: PathBuf, status: String, stderr: String },
}

pub(crate) fn io_err(path: &Path) -> impl FnOnce(io::Error) -> VideoError + '_ {
    move |source| VideoError::Io { path: path.to_path_buf(), source }
}

/// Sorts frames by file name (then by the whole path, for equal names in different folders).
pub fn sort_frames(frames: &mut [PathBuf]) {
    frames.sort_by(|a, b| a.file_name().cmp(&b.file_name()).then_with(|| a.cmp(b)));
}

/// Assembles `frames` (sorted by file name here) into `out` at `fps` frames per second, using
/// ffmpeg from `PATH` for `.mp4`. See the module documentation for the formats.
pub fn assemble(frames: &[PathBuf], out: &Path, fps: u32) -> Result<VideoOutput, VideoError> {
    assemble_with(frames, out, &VideoOptions { fps, ffmpeg: find_ffmpeg() })
}

/// [`assemble`] with the ffmpeg to use (or none) given.
pub fn assemble_with(frames: &[PathBuf], out: &Path, opts: &VideoOptions) -> Result<VideoOutput, VideoError> {
    if frames.is_empty() {
        return Err(VideoError::NoFrames);
    }
    if !(1..=MAX_FPS).contains(&opts.fps) {
        return Err(VideoError::BadFps(opts.fps));
    }
    let format = format_of(out)?;
    let mut frames = frames.to_vec();
    sort_frames(&mut frames);
    refuse_overwriting_frames(out, &frames)?;
    let (width, height) = common_size(&frames)?;
    let (path, format, note) = match (format, &opts.ffmpeg) {
        (VideoFormat::Mp4, Some(exe)) => {
            ffmpeg::encode_mp4(exe, &frames, out, opts.fps)?;
            (out.to_path_buf(), VideoFormat::Mp4, None)
        }
        (VideoFormat::Mp4, None) => {
            let png = out.with_extension("png");
            refuse_overwriting_frames(&png, &frames)?;
            apng::encode(&frames, &png, opts.fps, (width, height))?;
            let note = format!("ffmpeg not found on PATH: wrote an animated PNG instead of {}", out.display());
            (png, VideoFormat::Apng, Some(note))
        }
        (VideoFormat::Apng, _) => {
            apng::encode(&frames, out, opts.fps, (width, height))?;
            (out.to_path_buf(), VideoFormat::Apng, None)
        }
        (VideoFormat::Gif, _) => {
            gif::encode(&frames, out, opts.fps, (width, height))?;
            (out.to_path_buf(), VideoFormat::Gif, None)
        }
    };
    let bytes = std::fs::metadata(&path).map_err(io_err(&path))?.len();
    Ok(VideoOutput { path, format, frames: frames.len(), width, height, fps: opts.fps, bytes, note })
}

/// The format asked for by `out`'s extension.
pub fn format_of(out: &Path) -> Result<VideoFormat, VideoError> {
    let ext = out.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("mp4") => Ok(VideoFormat::Mp4),
        Some("png" | "apng") => Ok(VideoFormat::Apng),
        Some("gif") => Ok(VideoFormat::Gif),
        _ => Err(VideoError::UnknownFormat(out.to_path_buf())),
    }
}

/// The size shared by all frames, read from their headers only.
fn common_size(frames: &[PathBuf]) -> Result<(u32, u32), VideoError> {
    let first_size = png_size(&frames[0])?;
    for frame in &frames[1..] {
        let size = png_size(frame)?;
        if size != first_size {
            return Err(VideoError::SizeMismatch { frame: frame.clone(), size, first: frames[0].clone(), first_size });
        }
    }
    Ok(first_size)
}

/// Refuses to write over one of the frames (before anything is read).
fn refuse_overwriting_frames(out: &Path, frames: &[PathBuf]) -> Result<(), VideoError> {
    let Ok(target) = std::fs::canonicalize(out) else { return Ok(()) };
    if frames.iter().any(|f| std::fs::canonicalize(f).is_ok_and(|f| f == target)) {
        return Err(VideoError::OutputIsFrame(out.to_path_buf()));
    }
    Ok(())
}

/// Width and height from a PNG's header.
fn png_size(path: &Path) -> Result<(u32, u32), VideoError> {
    let file = File::open(path).map_err(|source| ImageError::Io { path: path.to_path_buf(), source })?;
    let reader = png::Decoder::new(BufReader::new(file))
        .read_info()
        .map_err(|source| ImageError::Decode { path: path.to_path_buf(), source })?;
    Ok(reader.info().size())
}

/// Reads frame `path`, which [`common_size`] found to be `size`.
pub(crate) fn read_frame(path: &Path, size: (u32, u32)) -> Result<crate::image::RgbImage, VideoError> {
    let img = crate::image::read_png(path)?;
    if (img.width, img.height) != size {
        // Changed on disk since its header was read.
        return Err(VideoError::SizeMismatch {
            frame: path.to_path_buf(),
            size: (img.width, img.height),
            first: path.to_path_buf(),
            first_size: size,
        });
    }
    Ok(img)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_by_extension() {
        assert_eq!(format_of(Path::new("a/b.MP4")).unwrap(), VideoFormat::Mp4);
        assert_eq!(format_of(Path::new("b.apng")).unwrap(), VideoFormat::Apng);
        assert_eq!(format_of(Path::new("b.png")).unwrap(), VideoFormat::Apng);
        assert_eq!(format_of(Path::new("b.gif")).unwrap(), VideoFormat::Gif);
        let err = format_of(Path::new("b.avi")).unwrap_err();
        assert!(err.to_string().contains("b.avi"), "{err}");
        assert!(format_of(Path::new("noext")).is_err());
    }

    #[test]
    fn frames_sort_by_name() {
        let mut f: Vec<PathBuf> =
            ["z/f_002.png", "a/f_010.png", "b/f_001.png", "a/f_002.png"].map(PathBuf::from).into();
        sort_frames(&mut f);
        let names: Vec<_> = f.iter().map(|p| p.to_str().unwrap()).collect();
        assert_eq!(names, ["b/f_001.png", "a/f_002.png", "z/f_002.png", "a/f_010.png"]);
    }

    #[test]
    fn bad_arguments_are_refused_before_any_work() {
        let out = Path::new("/nonexistent/x.png");
        assert!(matches!(assemble_with(&[], out, &VideoOptions { fps: 30, ffmpeg: None }), Err(VideoError::NoFrames)));
        let frames = [PathBuf::from("/nonexistent/f.png")];
        let opts = VideoOptions { fps: 0, ffmpeg: None };
        assert!(matches!(assemble_with(&frames, out, &opts), Err(VideoError::BadFps(0))));
        let err = assemble_with(&frames, out, &VideoOptions { fps: 30, ffmpeg: None }).unwrap_err();
        assert!(err.to_string().contains("f.png"), "{err}");
    }
}
