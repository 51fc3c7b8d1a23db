//! Reads XML scene files (the course format until 2024) into the generic [`Node`] tree, keeping the
//! line and column of every element, attribute and text.
//!
//! The tree is the one the JSON reader builds for the same scene, because the course's JSON is a
//! mechanical copy of its XML: an element `<A>` is the key `A`; an attribute `x="v"` is the key `_x`;
//! the text of an element without attributes or children is the string itself (trimmed), and the
//! key `_data` when it has them; an element with nothing in it is null; repeated elements are a
//! list, at the place of the first of them. Comments and processing instructions are skipped;
//! CDATA sections and character references are text. A UTF-8 byte-order mark is skipped.
//!
//! Parsing is `roxmltree`'s (it refuses DTDs, so no entity can expand into a bomb). Nesting
//! deeper than [`MAX_DEPTH`] is refused before the tree is built, so neither building nor dropping
//! it can overflow the stack. Errors say what is wrong where, in the words of this format.

use super::tree::{Node, SourceLoc, Value};
use roxmltree::{Document, Error as RoxError, NodeType, ParsingOptions, TextPos};
use std::collections::HashMap;
use std::fmt;

/// Deepest nesting of elements accepted (the JSON reader's limit).
pub const MAX_DEPTH: usize = super::json::MAX_DEPTH;

/// A syntax error with the place it was found.
#[derive(Debug, Clone, PartialEq)]
pub struct XmlError {
    pub loc: SourceLoc,
    pub message: String,
}

impl fmt::Display for XmlError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.message)
    }
}

/// Parses a whole XML document into a map with one key, the root element.
pub fn parse(text: &str) -> Result<Node, XmlError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let lines = Lines::new(text);
    if text.trim().is_empty() {
        return Err(XmlError { loc: SourceLoc { line: 1, col: 1 }, message: "the file is empty".into() });
    }
    let opts = ParsingOptions { allow_dtd: false, ..ParsingOptions::default() };
    let doc = Document::parse_with_options(text, opts).map_err(|e| error(&e, text, &lines))?;
    check_depth(&doc, &lines)?;
    let root = doc.root_element();
    let loc = lines.loc(root.range().start);
    Ok(Node::new(Value::Map(vec![(root.tag_name().name().to_string(), element(root, &lines))]), loc))
}

/// Refuses documents nested deeper than [`MAX_DEPTH`], in one pass without recursion.
fn check_depth(doc: &Document, lines: &Lines) -> Result<(), XmlError> {
    let mut depth = vec![0u32; doc.descendants().count() + 1];
    for n in doc.descendants() {
        let d = n.parent().map_or(0, |p| depth.get(p.id().get() as usize).copied().unwrap_or(0) + 1);
        if let Some(slot) = depth.get_mut(n.id().get() as usize) {
            *slot = d;
        }
        if n.is_element() && d as usize > MAX_DEPTH {
            return Err(XmlError {
                loc: lines.loc(n.range().start),
                message: format!("elements nested deeper than {MAX_DEPTH} levels"),
            });
        }
    }
    Ok(())
}

/// The tree of one element (see the module doc for the mapping).
fn element(e: roxmltree::Node, lines: &Lines) -> Node {
    let loc = lines.loc(e.range().start);
    let mut entries: Vec<(String, Node)> = Vec::new();
    for a in e.attributes() {
        let aloc = lines.loc(a.range().start);
        entries.push((format!("_{}", a.name()), Node::new(Value::Text(a.value().to_string()), aloc)));
    }
    let mut text = String::new();
    let mut text_loc = None;
    // Where each child element's name is in `entries`, so that wide elements stay linear.
    let mut index: HashMap<&str, usize> = HashMap::new();
    for c in e.children() {
        match c.node_type() {
            NodeType::Element => {
                let child = element(c, lines);
                let name = c.tag_name().name();
                match index.get(name) {
                    Some(&i) => {
                        let first = &mut entries[i].1;
                        if let Value::List(items) = &mut first.value {
                            items.push(child);
                        } else {
                            let loc = first.loc;
                            let one = std::mem::replace(first, Node::new(Value::Null, loc));
                            *first = Node::new(Value::List(vec![one, child]), loc);
                        }
                    }
                    None => {
                        index.insert(name, entries.len());
                        entries.push((name.to_string(), child));
                    }
                }
            }
            NodeType::Text => {
                let piece = c.text().unwrap_or_default();
                if text_loc.is_none() && !piece.trim().is_empty() {
                    // Where the first non-blank character is, in the file.
                    let raw = &lines.text[c.range()];
                    let skip = raw.len() - raw.trim_start().len();
                    text_loc = Some(lines.loc(c.range().start + skip));
                }
                text.push_str(piece);
            }
            _ => {}
        }
    }
    let text = text.trim();
    if entries.is_empty() {
        if text.is_empty() {
            return Node::new(Value::Null, loc);
        }
        return Node::new(Value::Text(text.to_string()), text_loc.unwrap_or(loc));
    }
    if !text.is_empty() {
        entries.push(("_data".to_string(), Node::new(Value::Text(text.to_string()), text_loc.unwrap_or(loc))));
    }
    Node::new(Value::Map(entries), loc)
}

/// Line starts of the text, to turn byte offsets into lines and columns.
struct Lines<'a> {
    text: &'a str,
    starts: Vec<usize>,
    /// The last column computed, as (byte offset, column), so that many nodes on one long line are
    /// counted incrementally rather than each from the line start.
    last: std::cell::Cell<(usize, u32)>,
}

impl<'a> Lines<'a> {
    fn new(text: &'a str) -> Self {
        let starts = std::iter::once(0).chain(text.match_indices('\n').map(|(i, _)| i + 1)).collect();
        Lines { text, starts, last: std::cell::Cell::new((0, 1)) }
    }

    /// 1-based line and column (in characters) of a byte offset.
    fn loc(&self, at: usize) -> SourceLoc {
        let at = at.min(self.text.len());
        let line = self.starts.partition_point(|&s| s <= at).max(1);
        let start = self.starts[line - 1];
        let (from, mut col) = match self.last.get() {
            (p, c) if p >= start && p <= at => (p, c),
            _ => (start, 1),
        };
        let bytes = self.text.as_bytes().get(from..at).unwrap_or_default();
        col = col.saturating_add(bytes.iter().filter(|&&b| b & 0xC0 != 0x80).count() as u32);
        self.last.set((at, col));
        SourceLoc { line: line as u32, col }
    }

    fn end(&self) -> SourceLoc {
        self.loc(self.text.len())
    }
}

fn at(p: TextPos) -> SourceLoc {
    SourceLoc { line: p.row, col: p.col }
}

/// A roxmltree error in this reader's words.
fn error(e: &RoxError, text: &str, lines: &Lines) -> XmlError {
    let (loc, message) = match e {
        RoxError::UnexpectedCloseTag(expected, found, p) => {
            (at(*p), format!("expected the closing tag </{expected}>, found </{found}> (tags are not nested properly)"))
        }
        RoxError::UnknownEntityReference(name, p) => (
            at(*p),
            format!(
                "unknown entity &{name}; (XML knows &lt; &gt; &amp; &quot; &apos; and &#...; character references)"
            ),
        ),
        RoxError::MalformedEntityReference(p) => {
            (at(*p), "a '&' that does not begin an entity (write &amp; for a literal '&')".into())
        }
        RoxError::EntityReferenceLoop(p) => (at(*p), "entities nested too deeply (an entity loop?)".into()),
        RoxError::InvalidAttributeValue(p) => (at(*p), "an attribute value cannot contain '<'".into()),
        RoxError::DuplicatedAttribute(name, p) => (at(*p), format!("attribute \"{name}\" is given twice")),
        RoxError::NoRootNode => (lines.end(), "the file has no XML element (expected <Scene>...</Scene>)".into()),
        RoxError::UnclosedRootNode | RoxError::UnexpectedEndOfStream => {
            (lines.end(), "the file ends inside an element that is not closed (is it truncated?)".into())
        }
        RoxError::DtdDetected => {
            let p = text.find("<!DOCTYPE").unwrap_or(0);
            (lines.loc(p), "a DOCTYPE (DTD) is not accepted in scene files".into())
        }
        RoxError::NodesLimitReached | RoxError::AttributesLimitReached | RoxError::NamespacesLimitReached => {
            (SourceLoc { line: 1, col: 1 }, format!("the document is too large ({e})"))
        }
        RoxError::NonXmlChar(c, p) => (at(*p), format!("character U+{:04X} is not allowed in XML", *c as u32)),
        RoxError::UnknownToken(p) => {
            let rest = lines_offset(text, lines, *p).map_or("", |o| &text[o..]);
            let what = if rest.starts_with('<') {
                "unexpected markup (a second root element? a scene has one, <Scene>)"
            } else {
                "unexpected text outside the root element"
            };
            (at(*p), what.to_string())
        }
        RoxError::InvalidChar(expected, found, p) => {
            (at(*p), format!("expected '{}', found {}", char::from(*expected), shown(*found)))
        }
        RoxError::InvalidChar2(expected, found, p) => (at(*p), format!("expected {expected}, found {}", shown(*found))),
        RoxError::InvalidString(expected, p) => (at(*p), format!("expected \"{expected}\"")),
        RoxError::InvalidComment(p) => (at(*p), "a comment cannot contain \"--\"".into()),
        other => {
            let msg = other.to_string();
            let msg = match msg.rfind(" at ") {
                Some(i) => msg[..i].to_string(),
                None => msg,
            };
            (at(other.pos()), msg)
        }
    };
    XmlError { loc, message }
}

/// A byte for messages: the character when it is printable ASCII.
fn shown(b: u8) -> String {
    if b.is_ascii_graphic() { format!("'{}'", char::from(b)) } else { format!("byte 0x{b:02x}") }
}

/// The byte offset of a line and column, if it is in the text.
fn lines_offset(text: &str, lines: &Lines, p: TextPos) -> Option<usize> {
    let start = *lines.starts.get((p.row as usize).checked_sub(1)?)?;
    let skip = (p.col as usize).checked_sub(1)?;
    text[start..].char_indices().nth(skip).map(|(i, _)| start + i)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text_at<'a>(n: &'a Node, path: &str) -> Option<&'a str> {
        n.at_path(path).and_then(Node::text)
    }

    #[test]
    fn elements_attributes_and_text_map_like_the_json_spelling() {
        let doc = "<Scene>\n  <Cameras>\n    <Camera id=\"1\" type=\"lookAt\">\n      <Position> 0 0 1 </Position>\n    </Camera>\n  </Cameras>\n  <Transformations><Translation id=\"1\">0 0 -2</Translation></Transformations>\n  <VertexData>\n    1 2 3\n  </VertexData>\n  <TexCoordData/>\n</Scene>";
        let root = parse(doc).unwrap();
        let scene = root.get("Scene").unwrap();
        assert_eq!(scene.loc, SourceLoc { line: 1, col: 1 });
        let cam = scene.at_path("Cameras.Camera").unwrap();
        assert_eq!(cam.loc, SourceLoc { line: 3, col: 5 });
        assert_eq!(text_at(cam, "_id"), Some("1"));
        assert_eq!(cam.get("_type").unwrap().loc, SourceLoc { line: 3, col: 20 });
        assert_eq!(text_at(cam, "Position"), Some("0 0 1"));
        assert_eq!(cam.get("Position").unwrap().loc, SourceLoc { line: 4, col: 18 });
        let t = scene.at_path("Transformations.Translation").unwrap();
        assert_eq!(text_at(t, "_data"), Some("0 0 -2"));
        assert_eq!(text_at(scene, "VertexData"), Some("1 2 3"));
        assert_eq!(scene.get("VertexData").unwrap().loc, SourceLoc { line: 9, col: 5 });
        assert_eq!(scene.get("TexCoordData").unwrap().value, Value::Null);
        let keys: Vec<&str> = match &cam.value {
            Value::Map(e) => e.iter().map(|(k, _)| k.as_str()).collect(),
            _ => panic!(),
        };
        assert_eq!(keys, ["_id", "_type", "Position"]);
    }

    #[test]
    fn repeated_elements_are_a_list_in_file_order() {
        let root = parse("<S><M id=\"1\"/><X>a</X><M id=\"2\"/><M id=\"3\"/></S>").unwrap();
        let s = root.get("S").unwrap();
        let m = s.get("M").unwrap();
        assert_eq!(m.items().len(), 3);
        assert_eq!(m.loc, SourceLoc { line: 1, col: 4 });
        assert_eq!(text_at(s, "M[3]._id"), Some("3"));
        let keys: Vec<&str> = match &s.value {
            Value::Map(e) => e.iter().map(|(k, _)| k.as_str()).collect(),
            _ => panic!(),
        };
        assert_eq!(keys, ["M", "X"]);
    }

    #[test]
    fn comments_cdata_entities_bom_and_crlf() {
        let doc = "\u{feff}<?xml version=\"1.0\"?>\r\n<!-- a scene -->\r\n<S>\r\n  <A><![CDATA[1 < 2]]></A>\r\n  <B k=\"&quot;x&#x41;&amp;\">&lt;&#65;&gt;</B>\r\n  <C><!-- no -->7</C>\r\n</S>\r\n";
        let root = parse(doc).unwrap();
        let s = root.get("S").unwrap();
        assert_eq!(s.loc, SourceLoc { line: 3, col: 1 });
        assert_eq!(text_at(s, "A"), Some("1 < 2"));
        assert_eq!(text_at(s, "B._k"), Some("\"xA&"));
        assert_eq!(text_at(s, "B._data"), Some("<A>"));
        assert_eq!(text_at(s, "C"), Some("7"));
        assert_eq!(s.get("C").unwrap().loc, SourceLoc { line: 6, col: 17 });
    }

    #[test]
    fn errors_point_at_the_problem() {
        let e = parse("<S>\n  <A>1</B>\n</S>").unwrap_err();
        assert_eq!(e.loc.line, 2);
        assert!(e.message.contains("expected the closing tag </A>, found </B>"), "{}", e.message);
        let e = parse("<S>\n  <A>1</A>\n").unwrap_err();
        assert!(e.message.contains("truncated"), "{}", e.message);
        assert_eq!(e.loc.line, 3);
        let e = parse("<S/>\n<T/>").unwrap_err();
        assert_eq!(e.loc, SourceLoc { line: 2, col: 1 });
        assert!(e.message.contains("second root"), "{}", e.message);
        let e = parse("<S>&nbsp;</S>").unwrap_err();
        assert!(e.message.contains("unknown entity &nbsp;"), "{}", e.message);
        assert_eq!(e.loc, SourceLoc { line: 1, col: 4 });
        let e = parse("<!DOCTYPE S [<!ENTITY a \"aa\">]>\n<S>&a;</S>").unwrap_err();
        assert!(e.message.contains("DOCTYPE"), "{}", e.message);
        assert!(parse("").unwrap_err().message.contains("empty"));
        assert!(parse("  \n ").unwrap_err().message.contains("empty"));
        assert!(parse("just text").is_err());
        assert!(parse("<S a=\"1\" a=\"2\"/>").unwrap_err().message.contains("given twice"));
    }

    #[test]
    fn deep_nesting_is_refused_not_overflowed() {
        let doc = format!("{}{}", "<a>".repeat(100_000), "</a>".repeat(100_000));
        let e = parse(&doc).unwrap_err();
        assert!(e.message.contains("nested deeper"), "{}", e.message);
        let ok = format!("{}{}", "<a>".repeat(MAX_DEPTH), "</a>".repeat(MAX_DEPTH));
        assert!(parse(&ok).is_ok());
    }

    #[test]
    fn long_lines_parse_in_linear_time() {
        let doc = format!("<S>{}</S>", "<M id=\"1\">1 2 3</M>".repeat(100_000));
        let t = std::time::Instant::now();
        let root = parse(&doc).unwrap();
        assert_eq!(root.get("S").unwrap().get("M").unwrap().items().len(), 100_000);
        assert!(t.elapsed().as_secs_f64() < 5.0, "{:?}", t.elapsed());
    }
}
