//! Files that appear whole or not at all: written under a temporary name in the target's
//! directory (`.NAME.tmp-<pid>-<n>`) and renamed over the target once complete, as
//! [`crate::image::write_png`] does. Used by the report writers and the video encoders.

use std::fs::{self, File};
use std::io;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// A temporary file beside `target`; removed on drop unless [`TempOutput::commit`] renamed it.
#[derive(Debug)]
pub(crate) struct TempOutput {
    tmp: PathBuf,
    target: PathBuf,
    committed: bool,
}

impl TempOutput {
    /// Picks the temporary name (nothing is created yet). Fails when `target` has no file name.
    pub(crate) fn new(target: &Path) -> io::Result<TempOutput> {
        let name =
            target.file_name().ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "path has no file name"))?;
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let tmp_name = format!(".{}.tmp-{}-{n}", name.to_string_lossy(), std::process::id());
        Ok(TempOutput { tmp: target.with_file_name(tmp_name), target: target.to_path_buf(), committed: false })
    }

    /// Where the data goes until [`TempOutput::commit`].
    pub(crate) fn path(&self) -> &Path {
        &self.tmp
    }

    /// Creates the temporary file (it must not exist yet).
    pub(crate) fn create(&self) -> io::Result<File> {
        File::create_new(&self.tmp)
    }

    /// Flushes the temporary file to the disk, renames it over the target and flushes the
    /// directory (a power cut leaves the old file or the new one, never an empty one).
    pub(crate) fn commit(mut self) -> io::Result<()> {
        File::open(&self.tmp)?.sync_all()?;
        fs::rename(&self.tmp, &self.target)?;
        self.committed = true;
        crate::image::sync_dir(&self.target);
        Ok(())
    }
}

impl Drop for TempOutput {
    fn drop(&mut self) {
        if !self.committed {
            // Best effort: it may never have been created.
            let _ = fs::remove_file(&self.tmp);
        }
    }
}

/// Writes `bytes` to `target` atomically.
pub(crate) fn write_atomic(target: &Path, bytes: &[u8]) -> io::Result<()> {
    use std::io::Write;
    let out = TempOutput::new(target)?;
    let mut file = out.create()?;
    file.write_all(bytes)?;
    drop(file);
    out.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_whole_file_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("glint-atomic-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let target = dir.join("a.txt");
        write_atomic(&target, b"hello").unwrap();
        assert_eq!(fs::read(&target).unwrap(), b"hello");
        {
            let t = TempOutput::new(&target).unwrap();
            t.create().unwrap();
            assert!(t.path().exists());
        }
        let names: Vec<_> = fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names, vec![std::ffi::OsString::from("a.txt")]);
        assert!(write_atomic(&dir.join("missing/b.txt"), b"x").is_err());
        fs::remove_dir_all(&dir).unwrap();
    }
}
