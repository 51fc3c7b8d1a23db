//! `source`: turns the bytes of a scene file into the generic tree, choosing the reader.
//!
//! A file named `.json` is read as JSON and one named `.xml` as XML (either case); any other name
//! is read as XML when its first character (after a byte-order mark and blanks) is `<`, else as
//! JSON. Problems are located [`Diagnostic`]s (`malformed JSON: ...`, `malformed XML: ...`, not
//! UTF-8), with a hint when the file is recognisably something else (UTF-16, an archive, a PLY
//! mesh, a PNG, a scene of the other format).

use super::tree::{Node, SourceLoc};
use super::{json, xml};
use crate::error::Diagnostic;
use std::path::Path;

/// The two spellings of a scene file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Json,
    Xml,
}

impl Format {
    /// The format a file is read as (see the module doc).
    pub fn of(file: &Path, bytes: &[u8]) -> Format {
        match Format::from_extension(file) {
            Some(f) => f,
            None => {
                let text = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes);
                if text.trim_ascii_start().starts_with(b"<") { Format::Xml } else { Format::Json }
            }
        }
    }

    /// The format a file name asks for: `.json` or `.xml` (any case), else none.
    pub fn from_extension(file: &Path) -> Option<Format> {
        let ext = file.extension()?.to_str()?;
        if ext.eq_ignore_ascii_case("json") {
            Some(Format::Json)
        } else if ext.eq_ignore_ascii_case("xml") {
            Some(Format::Xml)
        } else {
            None
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Format::Json => "JSON",
            Format::Xml => "XML",
        }
    }
}

/// Reads a scene file's bytes into the tree; `file` names it in messages and picks the format.
pub fn parse(bytes: &[u8], file: &Path) -> Result<(Node, Format), Diagnostic> {
    let format = Format::of(file, bytes);
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let at = e.valid_up_to();
        let loc = loc_of_offset(bytes, at);
        let byte = bytes.get(at).copied().unwrap_or(0);
        Diagnostic::new(
            file,
            Some(loc),
            "",
            format!("the file is not UTF-8 text (byte 0x{byte:02x} is not valid here)"),
        )
        .with_help(sniff(bytes, format).unwrap_or(match format {
            Format::Json => "a scene file is JSON text: {\"Scene\": {...}}",
            Format::Xml => "glint reads XML scenes in UTF-8 (or its ASCII subset) only; save the file as UTF-8",
        }))
    })?;
    let parsed = match format {
        Format::Json => json::parse(text).map_err(|e| (e.loc, e.message)),
        Format::Xml => xml::parse(text).map_err(|e| (e.loc, e.message)),
    };
    let root = parsed.map_err(|(loc, message)| {
        let d = Diagnostic::new(file, Some(loc), "", format!("malformed {}: {message}", format.name()));
        match sniff(bytes, format) {
            Some(help) => d.with_help(help),
            None => d,
        }
    })?;
    Ok((root, format))
}

/// 1-based line and column (in characters) of a byte offset.
fn loc_of_offset(bytes: &[u8], at: usize) -> SourceLoc {
    let before = bytes.get(..at).unwrap_or(bytes);
    let line_start = before.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let col = String::from_utf8_lossy(&before[line_start..]).chars().count() + 1;
    SourceLoc { line: line as u32, col: col as u32 }
}

/// What a file that is not a scene of `format` looks like, when that is recognisable.
fn sniff(bytes: &[u8], format: Format) -> Option<&'static str> {
    let start = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes).trim_ascii_start();
    if bytes.starts_with(b"\xff\xfe") || bytes.starts_with(b"\xfe\xff") {
        Some("this file is UTF-16 text; save it as UTF-8")
    } else if bytes.starts_with(b"\x1f\x8b") || bytes.starts_with(b"PK\x03\x04") {
        Some("this is a compressed archive (gzip or zip); unpack it first")
    } else if start.starts_with(b"ply") {
        Some("this is a PLY mesh, not a scene; a scene names it in Objects.Mesh.Faces._plyFile")
    } else if start.starts_with(b"\x89PNG") {
        Some("this is a PNG image, not a scene file")
    } else if format == Format::Json && start.starts_with(b"<") {
        Some("this looks like an XML scene; name the file .xml and glint reads it as XML")
    } else if format == Format::Xml && start.starts_with(b"{") {
        Some("this looks like a JSON scene; name the file .json and glint reads it as JSON")
    } else if bytes.contains(&0) {
        Some(match format {
            Format::Json => "this looks like a binary file; a scene file is JSON text: {\"Scene\": {...}}",
            Format::Xml => "this looks like a binary file; an XML scene file is text: <Scene>...</Scene>",
        })
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_extension_decides_and_content_decides_without_one() {
        assert_eq!(Format::of(Path::new("a.JSON"), b"<Scene/>"), Format::Json);
        assert_eq!(Format::of(Path::new("a.Xml"), b"{}"), Format::Xml);
        assert_eq!(Format::of(Path::new("scene"), b"\xef\xbb\xbf \n<Scene/>"), Format::Xml);
        assert_eq!(Format::of(Path::new("scene.txt"), b"{\"Scene\": {}}"), Format::Json);
    }

    #[test]
    fn errors_name_the_format_and_hint_at_the_other() {
        let e = parse(b"<Scene><A></Scene>", Path::new("s.xml")).unwrap_err();
        assert!(e.message.starts_with("malformed XML: expected the closing tag </A>"), "{}", e.message);
        assert_eq!(e.loc, Some(SourceLoc { line: 1, col: 11 }));
        let e = parse(b"{\"Scene\": {}}", Path::new("s.xml")).unwrap_err();
        assert!(e.help.as_deref().unwrap_or("").contains("JSON scene"), "{e}");
        let e = parse(b"<Scene/>", Path::new("s.json")).unwrap_err();
        assert!(e.help.as_deref().unwrap_or("").contains("name the file .xml"), "{e}");
        let e = parse(b"<Scene>\xe9</Scene>", Path::new("s.xml")).unwrap_err();
        assert!(e.message.contains("not UTF-8") && e.loc == Some(SourceLoc { line: 1, col: 8 }), "{e}");
    }
}
