//! Errors of the library. Scene problems are [`Diagnostic`]s that name the file, the line and
//! column, the path in the scene (`Objects.Mesh[3].Material`), what was found, and what would
//! have been accepted; everything else (I/O, PLY, images) carries the file it concerns.

use crate::image::ImageError;
use crate::scene::ply::PlyError;
use crate::scene::tree::SourceLoc;
use std::fmt;
use std::path::{Path, PathBuf};

/// One problem in a scene file.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostic {
    pub file: PathBuf,
    pub loc: Option<SourceLoc>,
    /// Where in the scene, e.g. `Objects.Mesh[3].Material` (empty for the whole file).
    pub path: String,
    pub message: String,
    /// What would have been accepted, if that helps.
    pub help: Option<String>,
}

impl Diagnostic {
    /// A diagnostic without help.
    pub fn new(file: &Path, loc: Option<SourceLoc>, path: &str, message: impl Into<String>) -> Self {
        Diagnostic { file: file.to_path_buf(), loc, path: path.to_string(), message: message.into(), help: None }
    }

    /// The same diagnostic with a line saying what would have been accepted.
    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(loc) = self.loc {
            write!(f, ":{loc}")?;
        }
        if !self.path.is_empty() {
            write!(f, ": {}", self.path)?;
        }
        write!(f, ": {}", self.message)?;
        if let Some(help) = &self.help {
            write!(f, "\n  = help: {help}")?;
        }
        Ok(())
    }
}

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Problems in the scene file itself (at least one).
    #[error("{}", join(.0))]
    Scene(Vec<Diagnostic>),
    /// (The cause is part of the message, not a `source()`, so that it is printed once.)
    #[error("{}: {cause}", .path.display())]
    Io { path: PathBuf, cause: std::io::Error },
    /// A PLY file named by the scene could not be read; `context` is the scene path that names it
    /// (`Objects.Mesh[2].Faces._plyFile`).
    #[error("{context}: {}: {cause}", .path.display())]
    Ply { path: PathBuf, context: String, cause: Box<PlyError> },
    #[error(transparent)]
    Image(#[from] ImageError),
    /// A scene that reads fine but cannot be rendered as asked (e.g. too large for memory).
    #[error("{0}")]
    Render(String),
}

fn join(d: &[Diagnostic]) -> String {
    d.iter().map(ToString::to_string).collect::<Vec<_>>().join("\n")
}

impl From<Diagnostic> for Error {
    fn from(d: Diagnostic) -> Self {
        Error::Scene(vec![d])
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
