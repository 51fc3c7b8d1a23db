//! Errors of the library. Scene problems are [`Diagnostic`]s that name the file, the line and
//! column, the path in the scene (`Objects.Mesh[3].Material`), what was found, and what would
//! have been accepted; everything else (I/O, PLY, images) carries the file it concerns.

use crate::image::ImageError;
use crate::scene::ply::PlyError;
use crate::scene::tree::SourceLoc;
use std::borrow::Cow;
use std::fmt;
use std::path::{Path, PathBuf};

/// `text` with its control characters (NUL, newline, escape, ...) written as escapes (`\0`,
/// `\n`, `\u{1b}`), for messages that echo user text: a scene value or a path with a newline
/// in it must not start a line of its own (which could forge an `error:` line), nor a NUL or an
/// escape sequence reach the terminal.
pub fn escape_controls(text: &str) -> Cow<'_, str> {
    if !text.chars().any(char::is_control) {
        return Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len() + 8);
    for c in text.chars() {
        match c {
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            '\0' => out.push_str("\\0"),
            c if c.is_control() => out.extend(c.escape_unicode()),
            c => out.push(c),
        }
    }
    Cow::Owned(out)
}

/// A path as messages show it: [`Path::display`] with control characters escaped.
pub fn shown(path: &Path) -> String {
    escape_controls(&path.display().to_string()).into_owned()
}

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
        // Every part may echo the scene (its file name, keys, values): control characters are
        // escaped, so that the one line break is the help's.
        write!(f, "{}", shown(&self.file))?;
        if let Some(loc) = self.loc {
            write!(f, ":{loc}")?;
        }
        if !self.path.is_empty() {
            write!(f, ": {}", escape_controls(&self.path))?;
        }
        write!(f, ": {}", escape_controls(&self.message))?;
        if let Some(help) = &self.help {
            write!(f, "\n  = help: {}", escape_controls(help))?;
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
    #[error("{}: {cause}", shown(.path))]
    Io { path: PathBuf, cause: std::io::Error },
    /// A PLY file named by the scene could not be read; `context` is the scene path that names it
    /// (`Objects.Mesh[2].Faces._plyFile`).
    #[error("{}: {}: {}", escape_controls(.context), shown(.path), escape_controls(&.cause.to_string()))]
    Ply { path: PathBuf, context: String, cause: Box<PlyError> },
    #[error(transparent)]
    Image(#[from] ImageError),
    /// A scene that reads fine but cannot be rendered as asked (e.g. too large for memory).
    #[error("{}", escape_controls(.0))]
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn control_characters_are_escaped_in_diagnostics() {
        assert_eq!(escape_controls("plain ü"), "plain ü");
        assert_eq!(escape_controls("a\nerror: b\0c\u{1b}[31m"), "a\\nerror: b\\0c\\u{1b}[31m");
        let d =
            Diagnostic::new(Path::new("x\nerror: forged.json"), None, "Cameras.Camera[0].ImageName", "bad \"a\0\nb\"")
                .with_help("one\ntwo");
        let s = d.to_string();
        assert_eq!(s.lines().count(), 2, "{s}");
        assert!(s.starts_with("x\\nerror: forged.json: Cameras.Camera[0].ImageName: bad \"a\\0\\nb\""), "{s}");
        assert!(s.ends_with("\n  = help: one\\ntwo"), "{s}");
        let e = Error::Io { path: "a\rb".into(), cause: std::io::Error::other("gone") };
        assert_eq!(e.to_string(), "a\\rb: gone");
    }
}
