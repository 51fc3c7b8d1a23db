//! `convert`: writes the generic tree back out as JSON or XML, for `glint convert IN -o OUT`.
//!
//! Keys keep their order. JSON is written as the tree is. XML follows the course's mapping the
//! other way (key `_x` with a string -> attribute `x`, `_data` -> the element's text, a list ->
//! repeated elements); what XML cannot say is an error naming the key: a list inside a list, a key
//! that is not an XML name, characters XML does not allow. A key given twice is written once (the
//! loader reads the first), with a note.
//!
//! [`convert_file`] also carries the meaning across: an XML scene is rewritten into the JSON
//! spelling first ([`dialect::normalize_xml`]), and a JSON scene written as XML marks the materials
//! XML would read differently ([`dialect::mark_plain_for_xml`]), so both files render the same.

use super::source::{self, Format};
use super::tree::{Node, Value};
use super::{dialect, json};
use crate::error::{Diagnostic, Error, Result};
use std::fmt::Write as _;
use std::path::Path;

/// A tree as JSON text (two-space indents, one key per line, a newline at the end).
pub fn to_json(root: &Node) -> String {
    let mut out = String::new();
    json_value(root, 0, &mut out);
    out.push('\n');
    out
}

fn json_value(n: &Node, depth: usize, out: &mut String) {
    match &n.value {
        Value::Null => out.push_str("null"),
        Value::Text(s) => json::write_string(s, out),
        Value::Map(entries) if entries.is_empty() => out.push_str("{}"),
        Value::List(items) if items.is_empty() => out.push_str("[]"),
        Value::Map(entries) => {
            out.push('{');
            for (i, (k, v)) in entries.iter().enumerate() {
                out.push_str(if i == 0 { "\n" } else { ",\n" });
                indent(depth + 1, out);
                json::write_string(k, out);
                out.push_str(": ");
                json_value(v, depth + 1, out);
            }
            out.push('\n');
            indent(depth, out);
            out.push('}');
        }
        Value::List(items) => {
            out.push('[');
            for (i, v) in items.iter().enumerate() {
                out.push_str(if i == 0 { "\n" } else { ",\n" });
                indent(depth + 1, out);
                json_value(v, depth + 1, out);
            }
            out.push('\n');
            indent(depth, out);
            out.push(']');
        }
    }
}

fn indent(depth: usize, out: &mut String) {
    for _ in 0..depth {
        out.push_str("  ");
    }
}

/// Why a tree cannot be written as XML: the key path and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct XmlWriteError {
    pub node: Option<super::tree::SourceLoc>,
    pub path: String,
    pub message: String,
}

/// A tree as XML text (four-space indents), with notes on what was left out; the root must be a
/// map of one key, the root element.
pub fn to_xml(root: &Node) -> std::result::Result<(String, Vec<(String, String)>), XmlWriteError> {
    let fail = |n: &Node, path: &str, message: String| XmlWriteError { node: Some(n.loc), path: path.into(), message };
    let (name, top) = match &root.value {
        Value::Map(entries) if entries.len() == 1 => (&entries[0].0, &entries[0].1),
        Value::Map(entries) => {
            let keys: Vec<&str> = entries.iter().take(5).map(|(k, _)| k.as_str()).collect();
            return Err(fail(
                root,
                "",
                format!("XML has one root element, but this root has {} keys ({})", entries.len(), keys.join(", ")),
            ));
        }
        _ => return Err(fail(root, "", format!("the root is {}, not an object", root.kind_name()))),
    };
    if let Value::List(_) = top.value {
        return Err(fail(top, name, "XML has one root element, not a list of them".into()));
    }
    let mut w = XmlWriter { out: String::new(), notes: Vec::new() };
    w.element(name, top, name, 0)?;
    Ok((w.out, w.notes))
}

struct XmlWriter {
    out: String,
    notes: Vec<(String, String)>,
}

impl XmlWriter {
    fn element(&mut self, name: &str, n: &Node, path: &str, depth: usize) -> std::result::Result<(), XmlWriteError> {
        let fail = |message: String| XmlWriteError { node: Some(n.loc), path: path.into(), message };
        if !is_xml_name(name) {
            return Err(fail(format!("the key \"{name}\" cannot be an XML element name")));
        }
        self.indent(depth);
        let _ = write!(self.out, "<{name}");
        match &n.value {
            Value::Null => self.out.push_str("/>\n"),
            Value::Text(s) => {
                self.out.push('>');
                xml_text(s, false, &mut self.out).map_err(fail)?;
                let _ = writeln!(self.out, "</{name}>");
            }
            Value::List(_) => return Err(fail("a list inside a list cannot be written as XML".into())),
            Value::Map(entries) => {
                let mut seen: Vec<&str> = Vec::new();
                let mut children = Vec::new();
                let mut text = None;
                for (k, v) in entries {
                    if seen.contains(&k.as_str()) {
                        self.notes.push((format!("{path}.{k}"), "key given twice; only the first is written".into()));
                        continue;
                    }
                    seen.push(k);
                    match (&v.value, k.strip_prefix('_')) {
                        (Value::Text(s), Some("data")) => text = Some(s),
                        (Value::Text(s), Some(attr)) if is_xml_name(attr) => {
                            let _ = write!(self.out, " {attr}=\"");
                            xml_text(s, true, &mut self.out).map_err(|m| XmlWriteError {
                                node: Some(v.loc),
                                path: format!("{path}.{k}"),
                                message: m,
                            })?;
                            self.out.push('"');
                        }
                        _ => children.push((k, v)),
                    }
                }
                if children.is_empty() && text.is_none() {
                    self.out.push_str("/>\n");
                    return Ok(());
                }
                self.out.push('>');
                if let Some(t) = text {
                    xml_text(t, false, &mut self.out).map_err(fail)?;
                }
                if !children.is_empty() {
                    self.out.push('\n');
                    for (k, v) in children {
                        match &v.value {
                            Value::List(items) => {
                                for (i, item) in items.iter().enumerate() {
                                    self.element(k, item, &format!("{path}.{k}[{}]", i + 1), depth + 1)?;
                                }
                            }
                            _ => self.element(k, v, &format!("{path}.{k}"), depth + 1)?,
                        }
                    }
                    self.indent(depth);
                }
                let _ = writeln!(self.out, "</{name}>");
            }
        }
        Ok(())
    }

    fn indent(&mut self, depth: usize) {
        for _ in 0..depth {
            self.out.push_str("    ");
        }
    }
}

/// Whether `s` is an XML name glint writes: a letter or `_`, then letters, digits, `_`, `-`, `.`.
fn is_xml_name(s: &str) -> bool {
    let mut chars = s.chars();
    chars.next().is_some_and(|c| c.is_alphabetic() || c == '_')
        && chars.all(|c| c.is_alphanumeric() || matches!(c, '_' | '-' | '.'))
}

/// Escaped text or attribute value; characters XML 1.0 does not allow are an error.
fn xml_text(s: &str, attribute: bool, out: &mut String) -> std::result::Result<(), String> {
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' if attribute => out.push_str("&quot;"),
            '\n' | '\t' | '\r' if attribute => {
                let _ = write!(out, "&#{};", c as u32);
            }
            '\r' => out.push_str("&#13;"),
            c if (c as u32) < 0x20 && !matches!(c, '\n' | '\t') || matches!(c, '\u{fffe}' | '\u{ffff}') => {
                return Err(format!("character U+{:04X} cannot be written in XML", c as u32));
            }
            c => out.push(c),
        }
    }
    Ok(())
}

/// Converts the scene file `input` into `output`, the format of each chosen by its extension
/// (`output` must end in `.json` or `.xml`); returns notes on what was changed or left out.
/// `output` is written whole or not at all.
pub fn convert_file(input: &Path, output: &Path) -> Result<Vec<Diagnostic>> {
    let to = Format::from_extension(output).ok_or_else(|| {
        Diagnostic::new(output, None, "", "the output must be named .json or .xml (that picks its format)")
    })?;
    if input == output
        || std::fs::canonicalize(input).ok().is_some_and(|a| std::fs::canonicalize(output).ok() == Some(a))
    {
        return Err(Diagnostic::new(output, None, "", "the output is the input file; give another name").into());
    }
    let bytes = super::load::read_scene_bytes(input)?;
    let (mut root, from) = source::parse(&bytes, input)?;
    let mut notes = if from == Format::Xml { dialect::normalize_xml(&mut root, input) } else { Vec::new() };
    if from == Format::Xml {
        tidy_text(&mut root);
    }
    let text = match to {
        Format::Json => to_json(&root),
        Format::Xml => {
            if from == Format::Json {
                for path in dialect::mark_plain_for_xml(&mut root) {
                    let message = "written with type=\"plain\": XML scenes without material types read a \
                                   material with a MirrorReflectance or a Transparency as a mirror or a dielectric";
                    notes.push(Diagnostic::new(output, None, &path, message));
                }
            }
            let (text, left_out) = to_xml(&root).map_err(|e| {
                Diagnostic::new(input, e.node, &e.path, format!("cannot be written as XML: {}", e.message))
            })?;
            notes.extend(left_out.into_iter().map(|(path, m)| Diagnostic::new(input, None, &path, m)));
            text
        }
    };
    write_atomically(output, text.as_bytes()).map_err(|cause| Error::Io { path: output.to_path_buf(), cause })?;
    Ok(notes)
}

/// Joins the lines of multi-line texts (an XML file's `VertexData`, `Faces`) with single spaces, as
/// the course's JSON files write them; every such value is a list of numbers or ids.
fn tidy_text(n: &mut Node) {
    match &mut n.value {
        Value::Text(s) if s.contains('\n') => *s = s.split_ascii_whitespace().collect::<Vec<_>>().join(" "),
        Value::Map(entries) => entries.iter_mut().for_each(|(_, v)| tidy_text(v)),
        Value::List(items) => items.iter_mut().for_each(tidy_text),
        _ => {}
    }
}

/// Writes a file through a temporary one beside it and a rename.
fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{json, xml};

    /// A tree without locations, to compare trees read from different files.
    fn shape(n: &Node) -> String {
        match &n.value {
            Value::Null => "null".into(),
            Value::Text(s) => format!("{s:?}"),
            Value::List(items) => format!("[{}]", items.iter().map(shape).collect::<Vec<_>>().join(",")),
            Value::Map(e) => {
                format!("{{{}}}", e.iter().map(|(k, v)| format!("{k}:{}", shape(v))).collect::<Vec<_>>().join(","))
            }
        }
    }

    #[test]
    fn json_and_xml_round_trip_the_tree() {
        let doc = r#"{"Scene": {"Cameras": {"Camera": [{"_id": "1", "Position": "0 0 0"}, {"_id": "2", "NearPlane": null}]},
            "Transformations": {"Translation": {"_id": "t", "_data": "1 < 2 & \"q\""}}, "Note": "tab\there"}}"#;
        let tree = json::parse(doc).unwrap();
        assert_eq!(shape(&json::parse(&to_json(&tree)).unwrap()), shape(&tree));
        let (xml_text, notes) = to_xml(&tree).unwrap();
        assert!(notes.is_empty());
        assert!(xml_text.contains("<Camera id=\"1\">\n"), "{xml_text}");
        assert!(xml_text.contains("<Translation id=\"t\">1 &lt; 2 &amp; \"q\"</Translation>"), "{xml_text}");
        // Attributes come first when XML is read, so compare against the tree in that order.
        let back = xml::parse(&xml_text).unwrap();
        assert_eq!(shape(back.at_path("Scene.Cameras").unwrap()), shape(tree.at_path("Scene.Cameras").unwrap()));
        assert_eq!(back.at_path("Scene.Transformations.Translation._data").and_then(Node::text), Some("1 < 2 & \"q\""));
        assert_eq!(back.at_path("Scene.Note").and_then(Node::text), Some("tab\there"));
    }

    #[test]
    fn converting_xml_writes_the_json_meaning_on_one_line() {
        let dir = std::env::temp_dir().join(format!("glint-convert-unit-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (input, output) = (dir.join("old.xml"), dir.join("old.json"));
        let xml = "<Scene>\n  <Materials><Material id=\"1\"><MirrorReflectance>1 1 1</MirrorReflectance></Material></Materials>\n  <VertexData>\n    0 0 0\n    1 0 0\n  </VertexData>\n</Scene>\n";
        std::fs::write(&input, xml).unwrap();
        let notes = convert_file(&input, &output).unwrap();
        assert!(notes[0].message.contains("read as a mirror"), "{notes:?}");
        let json = std::fs::read_to_string(&output).unwrap();
        assert!(json.contains("\"_id\": \"1\",\n        \"_type\": \"mirror\""), "{json}");
        assert!(json.contains("\"VertexData\": \"0 0 0 1 0 0\""), "{json}");
        assert!(convert_file(&input, &input).unwrap_err().to_string().contains("the output is the input file"));
    }

    #[test]
    fn what_xml_cannot_say_is_an_error_naming_the_key() {
        let err = |doc: &str| to_xml(&json::parse(doc).unwrap()).unwrap_err();
        let e = err(r#"{"Scene": {"A": [["1"]]}}"#);
        assert_eq!((e.path.as_str(), e.message.contains("list inside a list")), ("Scene.A[1]", true));
        assert!(err(r#"{"Scene": {"a b": "1"}}"#).message.contains("\"a b\" cannot be an XML element name"));
        assert!(err(r#"{"Scene": {}, "Other": {}}"#).message.contains("one root element"));
        assert!(err(r#"{"Scene": {"A": "\u0001"}}"#).message.contains("U+0001"));
        let (text, notes) = to_xml(&json::parse(r#"{"S": {"A": "1", "A": "2", "_id": "3"}}"#).unwrap()).unwrap();
        assert_eq!(text, "<S id=\"3\">\n    <A>1</A>\n</S>\n");
        assert_eq!(notes, [("S.A".to_string(), "key given twice; only the first is written".to_string())]);
    }
}
