//! MP4 through the `ffmpeg` program: the frames are linked as `000000.png`, `000001.png`, ... in
//! a fresh temporary folder and read by ffmpeg's image2 demuxer, encoded as H.264 in yuv420p
//! (what every player plays) after padding odd widths or heights by one black pixel, which
//! yuv420p needs. ffmpeg runs non-interactively (`-nostdin`, standard input closed, `-y`, errors
//! only) into a temporary file that is renamed over the output once ffmpeg succeeds.

use super::{VideoError, io_err};
use crate::report::atomic::TempOutput;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicU64, Ordering};

/// The `ffmpeg` executable on `PATH`, if any (nothing is run to find it).
pub fn find_ffmpeg() -> Option<PathBuf> {
    let name = if cfg!(windows) { "ffmpeg.exe" } else { "ffmpeg" };
    std::env::split_paths(&std::env::var_os("PATH")?).map(|dir| dir.join(name)).find(|p| is_executable(p))
}

#[cfg(unix)]
fn is_executable(p: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    fs::metadata(p).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
}

#[cfg(not(unix))]
fn is_executable(p: &Path) -> bool {
    p.is_file()
}

/// A temporary folder, removed with everything in it on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new() -> std::io::Result<TempDir> {
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("glint-video-{}-{n}", std::process::id()));
        fs::create_dir(&dir)?;
        Ok(TempDir(dir))
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = fs::remove_dir_all(&self.0);
    }
}

/// Links (or, where links are unavailable, copies) `frame` as `link`.
fn link(frame: &Path, link: &Path) -> std::io::Result<()> {
    let target = fs::canonicalize(frame)?;
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(&target, link)
    }
    #[cfg(not(unix))]
    {
        fs::hard_link(&target, link).or_else(|_| fs::copy(&target, link).map(|_| ()))
    }
}

/// The last `max` characters of `s`, at a character boundary, trimmed.
fn tail(s: &str, max: usize) -> String {
    let s = s.trim();
    let start = s.char_indices().rev().nth(max.saturating_sub(1)).map_or(0, |(i, _)| i);
    s[start..].replace('\n', " | ")
}

/// Encodes `frames` (already sorted and checked for size) into `out` with `exe`.
pub(super) fn encode_mp4(exe: &Path, frames: &[PathBuf], out: &Path, fps: u32) -> Result<(), VideoError> {
    let dir = TempDir::new().map_err(io_err(&std::env::temp_dir()))?;
    for (i, frame) in frames.iter().enumerate() {
        link(frame, &dir.0.join(format!("{i:06}.png"))).map_err(io_err(frame))?;
    }
    let tmp = TempOutput::new(out).map_err(io_err(out))?;
    let output = Command::new(exe)
        .args(["-hide_banner", "-loglevel", "error", "-nostdin", "-y"])
        .args(["-framerate", &fps.to_string(), "-start_number", "0", "-f", "image2", "-i"])
        .arg(dir.0.join("%06d.png"))
        .args(["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264", "-pix_fmt", "yuv420p"])
        .args(["-r", &fps.to_string(), "-movflags", "+faststart", "-f", "mp4"])
        .arg(tmp.path())
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .output()
        .map_err(io_err(exe))?;
    if !output.status.success() {
        return Err(VideoError::Ffmpeg {
            path: out.to_path_buf(),
            status: output.status.to_string(),
            stderr: tail(&String::from_utf8_lossy(&output.stderr), 600),
        });
    }
    tmp.commit().map_err(io_err(out))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tail_keeps_the_end_on_char_boundaries() {
        assert_eq!(tail("  abc\n", 10), "abc");
        assert_eq!(tail("line1\nline2", 7), "1 | line2");
        assert_eq!(tail("ééé", 2), "éé");
        assert_eq!(tail("", 5), "");
    }

    #[test]
    fn missing_ffmpeg_is_an_io_error_naming_it() {
        let dir = std::env::temp_dir().join(format!("glint-ffmpeg-missing-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let frame = dir.join("f.png");
        crate::image::write_png(&frame, &crate::image::RgbImage::new(2, 2)).unwrap();
        let exe = dir.join("no-such-ffmpeg");
        let err = encode_mp4(&exe, &[frame], &dir.join("o.mp4"), 30).unwrap_err();
        assert!(err.to_string().contains("no-such-ffmpeg"), "{err}");
        assert!(!dir.join("o.mp4").exists());
        fs::remove_dir_all(&dir).unwrap();
    }
}
