//! Reads JSON scene files into the generic [`Node`] tree, keeping the line and column of every value.
//!
//! A small hand-written parser rather than serde: we need source locations for every node, and the
//! course format uses only a plain subset of JSON. Numbers, `true` and `false` are kept as text (the
//! course writes every scalar as a string anyway); `null` becomes [`Value::Null`]. Nesting deeper than
//! [`MAX_DEPTH`] is refused rather than overflowing the stack. A UTF-8 byte-order mark is skipped.
//! Errors say what was expected and found, where an unclosed object or list began when the file
//! ends early, and what is wrong for the usual near-JSON mistakes (comments, single quotes,
//! trailing commas, unquoted keys).

use super::tree::{Node, SourceLoc, Value};
use std::cell::Cell;
use std::fmt;

/// Deepest nesting accepted; real scenes nest five or six levels.
pub const MAX_DEPTH: usize = 256;

/// A syntax error with the place it was found.
#[derive(Debug, Clone, PartialEq)]
pub struct JsonError {
    pub loc: SourceLoc,
    pub message: String,
}

impl fmt::Display for JsonError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.message)
    }
}

/// Appends `s` to `out` as a JSON string literal: quotes, backslashes and control characters
/// escaped, and U+2028 / U+2029 too (valid in JSON, but line ends to JavaScript, where records and
/// reports end up).
pub fn write_string(s: &str, out: &mut String) {
    use std::fmt::Write as _;
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if (c as u32) < 0x20 || c == '\u{2028}' || c == '\u{2029}' => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
}

/// Parses a whole JSON document.
pub fn parse(text: &str) -> Result<Node, JsonError> {
    let bom = if text.starts_with('\u{feff}') { 3 } else { 0 };
    let mut p =
        Parser { s: text.as_bytes(), pos: bom, line: 1, line_start: bom, col: Cell::new((bom, 0)), open: Vec::new() };
    p.skip_ws();
    if p.pos >= p.s.len() {
        return Err(p.error("the file is empty (expected a JSON object)"));
    }
    let node = p.value(0).map_err(|mut e| {
        if p.pos >= p.s.len()
            && let Some((what, at)) = p.open.last()
        {
            e.message += &format!("; the file ends inside the {what} that begins at {at} (is it truncated?)");
        }
        e
    })?;
    p.skip_ws();
    if p.pos < p.s.len() {
        return Err(p.error("unexpected text after the end of the JSON document"));
    }
    Ok(node)
}

struct Parser<'a> {
    s: &'a [u8],
    pos: usize,
    line: u32,
    line_start: usize,
    /// The last column computed, as (byte position, characters since the line start), so that
    /// columns on long lines are counted incrementally rather than from the line start each time.
    col: Cell<(usize, u32)>,
    /// The objects and lists open around the current position: what they are and where they begin.
    open: Vec<(&'static str, SourceLoc)>,
}

impl Parser<'_> {
    fn loc(&self) -> SourceLoc {
        // Columns count characters, not bytes: every byte but UTF-8 continuation bytes.
        let (mut at, mut col) = self.col.get();
        if at < self.line_start || at > self.pos {
            (at, col) = (self.line_start, 0);
        }
        let chars = self.s.get(at..self.pos).unwrap_or_default().iter().filter(|&&b| b & 0xC0 != 0x80).count();
        col = col.saturating_add(chars as u32);
        self.col.set((self.pos, col));
        SourceLoc { line: self.line, col: col.saturating_add(1) }
    }

    fn error(&self, message: impl Into<String>) -> JsonError {
        JsonError { loc: self.loc(), message: message.into() }
    }

    fn peek(&self) -> Option<u8> {
        self.s.get(self.pos).copied()
    }

    fn skip_ws(&mut self) {
        while let Some(c) = self.peek() {
            match c {
                b'\n' => {
                    self.pos += 1;
                    self.line += 1;
                    self.line_start = self.pos;
                }
                b' ' | b'\t' | b'\r' => self.pos += 1,
                _ => break,
            }
        }
    }

    fn describe(&self) -> String {
        match self.peek() {
            None => "the end of the file".into(),
            Some(c) if c.is_ascii_graphic() => format!("'{}'", c as char),
            Some(c) if c >= 0x80 => {
                match std::str::from_utf8(&self.s[self.pos..]).ok().and_then(|s| s.chars().next()) {
                    Some(ch) => format!("'{ch}'"),
                    None => format!("byte 0x{c:02x}"),
                }
            }
            Some(c) => format!("byte 0x{c:02x}"),
        }
    }

    /// What is probably meant, for the usual near-JSON mistakes at the current position.
    fn hint(&self, key: bool) -> &'static str {
        match self.peek() {
            Some(b'/') | Some(b'#') => " (JSON has no comments)",
            Some(b'\'') => " (JSON strings and keys use double quotes)",
            Some(b'N' | b'I') if !key => {
                " (NaN and Infinity are not JSON; write numbers in quotes as the course files do)"
            }
            Some(c) if c.is_ascii_alphabetic() || c == b'_' => {
                if key {
                    " (keys must be in double quotes)"
                } else {
                    " (strings must be in double quotes)"
                }
            }
            _ => "",
        }
    }

    fn value(&mut self, depth: usize) -> Result<Node, JsonError> {
        if depth > MAX_DEPTH {
            return Err(self.error(format!("nesting deeper than {MAX_DEPTH} levels")));
        }
        let loc = self.loc();
        let value = match self.peek() {
            Some(b'{') => self.object(depth)?,
            Some(b'[') => self.array(depth)?,
            Some(b'"') => Value::Text(self.string()?),
            Some(b'-' | b'0'..=b'9') => Value::Text(self.number()?),
            Some(b't') => self.keyword("true", Value::Text("true".into()))?,
            Some(b'f') => self.keyword("false", Value::Text("false".into()))?,
            Some(b'n') => self.keyword("null", Value::Null)?,
            _ => {
                return Err(self.error(format!(
                    "expected a JSON value, found {}{}",
                    self.describe(),
                    self.hint(false)
                )));
            }
        };
        Ok(Node::new(value, loc))
    }

    fn keyword(&mut self, word: &str, value: Value) -> Result<Value, JsonError> {
        if self.s[self.pos..].starts_with(word.as_bytes()) {
            self.pos += word.len();
            Ok(value)
        } else {
            Err(self.error(format!("expected a JSON value, found {}{}", self.describe(), self.hint(false))))
        }
    }

    fn object(&mut self, depth: usize) -> Result<Value, JsonError> {
        self.open.push(("object", self.loc()));
        self.pos += 1;
        let mut entries = Vec::new();
        self.skip_ws();
        if self.peek() == Some(b'}') {
            self.pos += 1;
            self.open.pop();
            return Ok(Value::Map(entries));
        }
        loop {
            self.skip_ws();
            if self.peek() == Some(b'}') {
                return Err(self.error("expected a key in quotes, found '}' (JSON allows no comma before '}')"));
            }
            if self.peek() != Some(b'"') {
                return Err(self.error(format!(
                    "expected a key in quotes, found {}{}",
                    self.describe(),
                    self.hint(true)
                )));
            }
            let key = self.string()?;
            self.skip_ws();
            if self.peek() != Some(b':') {
                let found = self.describe();
                return Err(self.error(format!("expected ':' after key \"{}\", found {found}", abbreviate(&key))));
            }
            self.pos += 1;
            self.skip_ws();
            let v = self.value(depth + 1)?;
            entries.push((key, v));
            self.skip_ws();
            match self.peek() {
                Some(b',') => self.pos += 1,
                Some(b'}') => {
                    self.pos += 1;
                    self.open.pop();
                    return Ok(Value::Map(entries));
                }
                _ => {
                    return Err(self.error(format!(
                        "expected ',' or '}}' in an object, found {}{}",
                        self.describe(),
                        self.hint(true)
                    )));
                }
            }
        }
    }

    fn array(&mut self, depth: usize) -> Result<Value, JsonError> {
        self.open.push(("list", self.loc()));
        self.pos += 1;
        let mut items = Vec::new();
        self.skip_ws();
        if self.peek() == Some(b']') {
            self.pos += 1;
            self.open.pop();
            return Ok(Value::List(items));
        }
        loop {
            self.skip_ws();
            if self.peek() == Some(b']') {
                return Err(self.error("expected a JSON value, found ']' (JSON allows no comma before ']')"));
            }
            items.push(self.value(depth + 1)?);
            self.skip_ws();
            match self.peek() {
                Some(b',') => self.pos += 1,
                Some(b']') => {
                    self.pos += 1;
                    self.open.pop();
                    return Ok(Value::List(items));
                }
                _ => {
                    return Err(self.error(format!(
                        "expected ',' or ']' in a list, found {}{}",
                        self.describe(),
                        self.hint(false)
                    )));
                }
            }
        }
    }

    fn number(&mut self) -> Result<String, JsonError> {
        let start = self.pos;
        while let Some(c) = self.peek() {
            if c.is_ascii_digit() || matches!(c, b'-' | b'+' | b'.' | b'e' | b'E') {
                self.pos += 1;
            } else {
                break;
            }
        }
        let text = std::str::from_utf8(&self.s[start..self.pos]).unwrap_or_default();
        if text.parse::<f64>().is_err() {
            self.pos = start;
            return Err(self.error(format!("malformed number '{}'", abbreviate(text))));
        }
        Ok(text.to_string())
    }

    fn string(&mut self) -> Result<String, JsonError> {
        let open = self.loc();
        self.pos += 1;
        let mut out = String::new();
        loop {
            let start = self.pos;
            while let Some(c) = self.peek() {
                if c == b'"' || c == b'\\' || c < 0x20 {
                    break;
                }
                self.pos += 1;
            }
            match std::str::from_utf8(&self.s[start..self.pos]) {
                Ok(chunk) => out.push_str(chunk),
                Err(_) => {
                    self.pos = start;
                    return Err(self.error("the string is not valid UTF-8"));
                }
            }
            match self.peek() {
                Some(b'"') => {
                    self.pos += 1;
                    return Ok(out);
                }
                Some(b'\\') => {
                    self.pos += 1;
                    self.escape(&mut out)?;
                }
                Some(b'\n') | None => {
                    return Err(JsonError { loc: open, message: "unterminated string".into() });
                }
                Some(c) => return Err(self.error(format!("control character 0x{c:02x} inside a string"))),
            }
        }
    }

    fn escape(&mut self, out: &mut String) -> Result<(), JsonError> {
        let c = self.peek().ok_or_else(|| self.error("unterminated string"))?;
        self.pos += 1;
        match c {
            b'"' => out.push('"'),
            b'\\' => out.push('\\'),
            b'/' => out.push('/'),
            b'b' => out.push('\u{8}'),
            b'f' => out.push('\u{c}'),
            b'n' => out.push('\n'),
            b'r' => out.push('\r'),
            b't' => out.push('\t'),
            b'u' => {
                let hi = self.hex4()?;
                let code = if (0xD800..0xDC00).contains(&hi) && self.s[self.pos..].starts_with(b"\\u") {
                    self.pos += 2;
                    let lo = self.hex4()?;
                    0x10000 + ((hi - 0xD800) << 10) + (lo.wrapping_sub(0xDC00) & 0x3FF)
                } else {
                    hi
                };
                out.push(char::from_u32(code).unwrap_or('\u{FFFD}'));
            }
            _ => {
                self.pos -= 1;
                return Err(self.error(format!("unknown escape '\\{}' in a string", c as char)));
            }
        }
        Ok(())
    }

    fn hex4(&mut self) -> Result<u32, JsonError> {
        let digits = self.s.get(self.pos..self.pos + 4).ok_or_else(|| self.error("truncated \\u escape"))?;
        let text = std::str::from_utf8(digits).map_err(|_| self.error("bad \\u escape"))?;
        let v = u32::from_str_radix(text, 16).map_err(|_| self.error(format!("bad \\u escape '{text}'")))?;
        self.pos += 4;
        Ok(v)
    }
}

/// At most 40 characters of `s`, for messages.
fn abbreviate(s: &str) -> String {
    if s.chars().count() <= 40 { s.to_string() } else { format!("{}...", s.chars().take(37).collect::<String>()) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_nested_values_with_locations() {
        let doc = "{\n  \"Scene\": {\n    \"A\": \"1 2 3\",\n    \"B\": [ {\"_id\": \"1\"}, {\"_id\": \"2\"} ],\n    \"C\": null, \"D\": 4.5\n  }\n}";
        let root = parse(doc).unwrap();
        let scene = root.get("Scene").unwrap();
        assert_eq!(scene.loc, SourceLoc { line: 2, col: 12 });
        let a = scene.get("A").unwrap();
        assert_eq!(a.text(), Some("1 2 3"));
        assert_eq!(a.loc, SourceLoc { line: 3, col: 10 });
        assert_eq!(scene.get("B").unwrap().items().len(), 2);
        assert_eq!(scene.get("C").unwrap().value, Value::Null);
        assert_eq!(scene.get("D").unwrap().text(), Some("4.5"));
    }

    #[test]
    fn escapes_and_unicode() {
        let root = parse(r#"{"k": "a\"b\\c\n\u00e9\ud83d\ude00"}"#).unwrap();
        assert_eq!(root.get("k").unwrap().text(), Some("a\"b\\c\né😀"));
    }

    #[test]
    fn errors_point_at_the_problem() {
        let e = parse("{\n  \"a\": \"1\",\n  \"b\" \"2\"\n}").unwrap_err();
        assert_eq!(e.loc, SourceLoc { line: 3, col: 7 });
        assert!(e.message.contains("expected ':'"), "{}", e.message);
        assert!(parse("").unwrap_err().message.contains("empty"));
        assert!(parse("{\"a\": \"1\"").unwrap_err().message.contains("end of the file"));
        assert!(parse("{\"a\": \"1\n\"}").unwrap_err().message.contains("unterminated"));
        assert!(parse("{} x").unwrap_err().message.contains("after the end"));
        assert!(parse("{\"a\": 1.2.3}").unwrap_err().message.contains("malformed number"));
    }

    #[test]
    fn near_json_mistakes_get_a_hint() {
        let msg = |doc: &str| parse(doc).unwrap_err().message;
        assert!(msg("{\"a\": \"1\",}").contains("no comma before '}'"));
        assert!(msg("[1, 2,]").contains("no comma before ']'"));
        assert!(msg("{// note\n}").contains("no comments"));
        assert!(msg("{'a': '1'}").contains("double quotes"));
        assert!(msg("{a: \"1\"}").contains("keys must be in double quotes"));
        assert!(msg("{\"a\": abc}").contains("strings must be in double quotes"));
        assert!(msg("{\"a\": NaN}").contains("NaN and Infinity are not JSON"));
    }

    #[test]
    fn truncation_names_the_unclosed_object() {
        let e = parse("{\"Scene\": {\n  \"Cameras\": {\"a\": [\"1\",").unwrap_err();
        assert_eq!(e.loc.line, 2);
        assert!(e.message.contains("the list that begins at 2:20"), "{}", e.message);
        assert!(e.message.contains("truncated"), "{}", e.message);
    }

    #[test]
    fn byte_order_mark_is_skipped_and_columns_count_characters() {
        let root = parse("\u{feff}{\"k\": \"1\"}").unwrap();
        assert_eq!(root.loc, SourceLoc { line: 1, col: 1 });
        assert_eq!(root.get("k").unwrap().loc, SourceLoc { line: 1, col: 7 });
        let e = parse("{\"é\": \"ü\" x}").unwrap_err();
        assert_eq!(e.loc, SourceLoc { line: 1, col: 11 });
    }

    #[test]
    fn long_lines_parse_in_linear_time() {
        // 200 000 values on one line: quadratic column counting would take minutes.
        let doc = format!("[{}\"x\"]", "\"1\",".repeat(200_000));
        let t = std::time::Instant::now();
        let root = parse(&doc).unwrap();
        assert_eq!(root.items().len(), 200_001);
        assert!(t.elapsed().as_secs_f64() < 5.0, "{:?}", t.elapsed());
    }

    #[test]
    fn deep_nesting_is_refused_not_overflowed() {
        let doc = "[".repeat(100_000);
        assert!(parse(&doc).unwrap_err().message.contains("nesting"));
    }

    #[test]
    fn binary_garbage_is_an_error() {
        let garbage: Vec<u8> = (0..200u32).map(|i| (i * 37 % 251) as u8).collect();
        let text = String::from_utf8_lossy(&garbage);
        assert!(parse(&text).is_err());
    }
}
