//! A small writer of Mitsuba 3 scene XML: elements with attributes and children, escaped, indented,
//! and the typed properties Mitsuba reads (`float`, `integer`, `rgb`, `point`, ...), with numbers
//! written so that they read back as the same `f32`.

use glam::Vec3;
use std::fmt::Write;

/// One XML element.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Element {
    pub name: &'static str,
    pub attrs: Vec<(&'static str, String)>,
    pub children: Vec<Element>,
    /// A comment written before the element (what it was in the glint scene).
    pub comment: Option<String>,
}

impl Element {
    pub fn new(name: &'static str) -> Element {
        Element { name, ..Element::default() }
    }

    /// `<NAME type="KIND">`: a plugin (`bsdf`, `shape`, `emitter`, ...).
    pub fn plugin(name: &'static str, kind: &str) -> Element {
        Element::new(name).attr("type", kind)
    }

    pub fn attr(mut self, key: &'static str, value: impl Into<String>) -> Element {
        self.attrs.push((key, value.into()));
        self
    }

    pub fn child(mut self, c: Element) -> Element {
        self.children.push(c);
        self
    }

    pub fn comment(mut self, text: impl Into<String>) -> Element {
        self.comment = Some(text.into());
        self
    }

    /// `<float name=".." value=".."/>`.
    pub fn float(self, name: &str, v: f32) -> Element {
        self.child(Element::new("float").attr("name", name).attr("value", num(v)))
    }

    pub fn integer(self, name: &str, v: i64) -> Element {
        self.child(Element::new("integer").attr("name", name).attr("value", v.to_string()))
    }

    /// An integer given by a parameter that `mitsuba -D name=value` can override.
    pub fn integer_param(self, name: &str, param: &str) -> Element {
        self.child(Element::new("integer").attr("name", name).attr("value", format!("${param}")))
    }

    pub fn boolean(self, name: &str, v: bool) -> Element {
        self.child(Element::new("boolean").attr("name", name).attr("value", v.to_string()))
    }

    pub fn string(self, name: &str, v: &str) -> Element {
        self.child(Element::new("string").attr("name", name).attr("value", v))
    }

    pub fn rgb(self, name: &str, v: Vec3) -> Element {
        self.child(Element::new("rgb").attr("name", name).attr("value", triple(v)))
    }

    /// A reflectance: `rgb`, or where a channel exceeds 1 an unbounded `srgb` texture (Mitsuba
    /// refuses plain RGB reflectances outside [0, 1]).
    pub fn reflectance(self, name: &str, v: Vec3) -> Element {
        if v.max_element() <= 1.0 {
            return self.rgb(name, v);
        }
        let t = Element::plugin("texture", "srgb").attr("name", name).rgb("color", v).boolean("unbounded", true);
        self.child(t)
    }

    pub fn point(self, name: &str, v: Vec3) -> Element {
        self.child(Element::new("point").attr("name", name).attr("value", triple(v)))
    }

    pub fn vector(self, name: &str, v: Vec3) -> Element {
        self.child(Element::new("vector").attr("name", name).attr("value", triple(v)))
    }

    /// The document: an XML declaration, then the element.
    pub fn document(&self) -> String {
        let mut s = String::from("<?xml version=\"1.0\" encoding=\"utf-8\"?>\n");
        self.write(&mut s, 0);
        s
    }

    fn write(&self, out: &mut String, depth: usize) {
        let pad = "    ".repeat(depth);
        if let Some(c) = &self.comment {
            // "--" may not appear inside a comment.
            let _ = writeln!(out, "{pad}<!-- {} -->", escape(&c.replace("--", "- -")));
        }
        let _ = write!(out, "{pad}<{}", self.name);
        for (k, v) in &self.attrs {
            let _ = write!(out, " {k}=\"{}\"", escape(v));
        }
        if self.children.is_empty() {
            out.push_str("/>\n");
            return;
        }
        out.push_str(">\n");
        for c in &self.children {
            c.write(out, depth + 1);
        }
        let _ = writeln!(out, "{pad}</{}>", self.name);
    }
}

/// `v` as the shortest text that reads back as the same `f32`.
pub fn num(v: f32) -> String {
    if v == 0.0 { "0".into() } else { format!("{v}") }
}

/// `x, y, z`.
pub fn triple(v: Vec3) -> String {
    format!("{}, {}, {}", num(v.x), num(v.y), num(v.z))
}

fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            c if c.is_control() && c != '\t' => out.extend(c.escape_unicode()),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elements_are_escaped_and_read_back() {
        let e = Element::plugin("bsdf", "diffuse")
            .attr("id", "a\"<b>&")
            .rgb("reflectance", Vec3::new(0.1, 2.5, 1e-7))
            .comment("x -- y");
        let text = e.document();
        let doc = roxmltree::Document::parse(&text).expect("well-formed");
        let root = doc.root_element();
        assert_eq!(root.attribute("id"), Some("a\"<b>&"));
        let rgb = root.first_element_child().expect("child");
        assert_eq!(rgb.attribute("value"), Some("0.1, 2.5, 0.0000001"));
        assert!(text.contains("<!-- x - - y -->"));
    }

    #[test]
    fn numbers_round_trip() {
        for v in [0.1f32, 1.0 / 3.0, 31.831, -4.12529, 1e-9, 3.0e8] {
            assert_eq!(num(v).parse::<f32>().unwrap(), v);
        }
    }
}
