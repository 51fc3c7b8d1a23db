//! Reading values out of the tree: strings, lists of numbers, whole numbers in a range, ids and
//! flags, each failing with a [`Diagnostic`] that says what was found and what is accepted; and the
//! bookkeeping of a load (errors kept so checking goes on, warnings, unknown and repeated keys).
//!
//! Every scalar of the format is a string: `"0 0 -1"` is three numbers. `{"_data": "..."}` (an
//! element that also has attributes) is accepted wherever a plain string is. Numbers must be
//! finite and at most [`NUMBER_LIMIT`] in size, so `nan`, `inf`, `1e400` and `1e39` are refused:
//! glint renders in f32, where the square of a larger number (a dot product, a length) overflows.

use super::{Ctx, R};
use crate::error::Diagnostic;
use crate::scene::tree::{Node, Value};
use glam::Vec3;

/// Largest size of a number in a scene (and of a PLY coordinate): its square still fits an f32.
pub const NUMBER_LIMIT: f64 = 1e18;

impl Ctx {
    pub(super) fn diag(&self, node: Option<&Node>, path: &str, message: impl Into<String>) -> Diagnostic {
        Diagnostic::new(&self.file, node.map(|n| n.loc), path, message)
    }

    /// Records an error and yields `None`, so checking can go on.
    pub(super) fn keep<T>(&mut self, r: R<T>) -> Option<T> {
        r.map_err(|d| self.errors.push(d)).ok()
    }

    pub(super) fn warn(&mut self, d: Diagnostic) {
        self.warnings.push(d);
    }

    /// Warns about keys not in `known`, and about keys given twice (the first one is read).
    pub(super) fn check_keys(&mut self, node: &Node, path: &str, known: &[&str]) {
        let Value::Map(entries) = &node.value else { return };
        for (i, (k, v)) in entries.iter().enumerate() {
            if !known.contains(&k.as_str()) {
                let d = self.diag(Some(v), &format!("{path}.{k}"), "unknown key, ignored");
                let d = d.with_help(format!("keys read here: {}", known.join(", ")));
                self.warn(d);
            } else if let Some((_, first)) = entries[..i].iter().find(|(f, _)| f == k) {
                let d = self.diag(
                    Some(v),
                    &format!("{path}.{k}"),
                    format!("key given twice; the first one (at {}) is used", first.loc),
                );
                self.warn(d);
            }
        }
    }

    /// A section of the scene (`Cameras`, `Objects`, ...) that holds `what`: `None` when it is
    /// absent or null, and an error (then `None`) when it is not an object.
    pub(super) fn section<'n>(&mut self, scene: &'n Node, key: &str, what: &str) -> Option<&'n Node> {
        let n = scene.get(key)?;
        match &n.value {
            Value::Map(_) => Some(n),
            Value::Null => None,
            _ => {
                let d =
                    self.diag(Some(n), &format!("Scene.{key}"), format!("expected an object, found {}", n.kind_name()));
                self.errors.push(d.with_help(format!("{key} is an object holding {what}")));
                None
            }
        }
    }

    /// [`Ctx::check_keys`] for an object, whose `Textures` are read but not rendered yet.
    pub(super) fn check_object_keys(&mut self, node: &Node, path: &str, known: &[&str]) {
        self.check_keys(node, path, known);
    }

    /// An object's material with its `Textures` (see `textures`); errors are recorded.
    pub(super) fn object_material(&mut self, node: &Node, path: &str, material: u32) -> R<u32> {
        let mut tex = std::mem::take(&mut self.tex);
        let r = self.textured_material(node, path, material, self.material_count, &mut tex);
        self.tex = tex;
        r
    }

    pub(super) fn text<'n>(&self, node: &'n Node, path: &str) -> R<&'n str> {
        match &node.value {
            Value::Text(s) => Ok(s),
            // `{"_data": "..."}` is the element-with-attributes spelling of a value.
            Value::Map(_) => match node.get("_data").and_then(Node::text) {
                Some(s) => Ok(s),
                None => Err(self.diag(Some(node), path, "expected a string, found an object")),
            },
            _ => Err(self.diag(Some(node), path, format!("expected a string, found {}", node.kind_name()))),
        }
    }

    /// The child `key` of an element, which must be an object.
    pub(super) fn require<'n>(&self, parent: &'n Node, path: &str, key: &str) -> R<&'n Node> {
        if !matches!(parent.value, Value::Map(_)) {
            return Err(self.diag(Some(parent), path, format!("expected an object, found {}", parent.kind_name())));
        }
        parent.get(key).ok_or_else(|| self.diag(Some(parent), path, format!("missing required key \"{key}\"")))
    }

    /// Whitespace-separated numbers, all finite and within f32 range; `count` checks how many.
    pub(super) fn numbers(&self, node: &Node, path: &str, count: Option<usize>) -> R<Vec<f64>> {
        let text = self.text(node, path)?;
        let mut out = Vec::with_capacity(count.unwrap_or(0));
        for (i, tok) in text.split_ascii_whitespace().enumerate() {
            let item = i + 1;
            match tok.parse::<f64>() {
                Ok(v) if v.is_finite() && v.abs() <= NUMBER_LIMIT => out.push(v),
                Ok(v) if v.is_finite() => {
                    return Err(self
                        .diag(Some(node), path, format!("number {item} is \"{}\", too large", abbreviate(tok)))
                        .with_help("numbers up to 1e18 in size are accepted (glint computes in 32-bit floats)"));
                }
                Ok(_) => {
                    return Err(self.diag(
                        Some(node),
                        path,
                        format!("number {item} is \"{}\"; only finite numbers are accepted", abbreviate(tok)),
                    ));
                }
                Err(_) => {
                    return Err(self.diag(
                        Some(node),
                        path,
                        format!("\"{}\" (item {item}) is not a number", abbreviate(tok)),
                    ));
                }
            }
        }
        match count {
            Some(n) if out.len() != n => Err(self.diag(
                Some(node),
                path,
                format!("expected {n} number{}, found {} in \"{}\"", plural(n), out.len(), abbreviate(text)),
            )),
            _ => Ok(out),
        }
    }

    pub(super) fn vec3_of(&self, node: &Node, path: &str) -> R<Vec3> {
        let v = self.numbers(node, path, Some(3))?;
        Ok(Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32))
    }

    pub(super) fn vec3(&self, parent: &Node, path: &str, key: &str) -> R<Vec3> {
        let n = self.require(parent, path, key)?;
        self.vec3_of(n, &format!("{path}.{key}"))
    }

    pub(super) fn opt_vec3(&self, parent: &Node, path: &str, key: &str, default: Vec3) -> R<Vec3> {
        match parent.get(key) {
            None => Ok(default),
            Some(n) => self.vec3_of(n, &format!("{path}.{key}")),
        }
    }

    pub(super) fn f64_of(&self, node: &Node, path: &str) -> R<f64> {
        Ok(self.numbers(node, path, Some(1))?[0])
    }

    pub(super) fn opt_f32(&self, parent: &Node, path: &str, key: &str, default: f32) -> R<f32> {
        match parent.get(key) {
            None => Ok(default),
            Some(n) => Ok(self.f64_of(n, &format!("{path}.{key}"))? as f32),
        }
    }

    /// A whole number from `lo` to `hi`.
    pub(super) fn int_of(&self, node: &Node, path: &str, lo: i64, hi: i64) -> R<i64> {
        let text = self.text(node, path)?.trim();
        let expected = format!("expected a whole number from {lo} to {hi}");
        match text.parse::<i128>() {
            Ok(v) if (i128::from(lo)..=i128::from(hi)).contains(&v) => Ok(v as i64),
            Ok(_) => Err(self.diag(Some(node), path, format!("{expected}, found {}", abbreviate(text)))),
            Err(_) => Err(self.diag(Some(node), path, format!("{expected}, found \"{}\"", abbreviate(text)))),
        }
    }

    pub(super) fn opt_int(&self, parent: &Node, path: &str, key: &str, lo: i64, hi: i64) -> R<Option<i64>> {
        match parent.get(key) {
            None => Ok(None),
            Some(n) => self.int_of(n, &format!("{path}.{key}"), lo, hi).map(Some),
        }
    }

    /// `true`/`false` (also `1`/`0`; empty is false).
    pub(super) fn flag(&self, parent: &Node, path: &str, key: &str) -> R<bool> {
        let Some(n) = parent.get(key) else { return Ok(false) };
        let p = format!("{path}.{key}");
        match self.text(n, &p)?.trim().to_ascii_lowercase().as_str() {
            "true" | "1" => Ok(true),
            "false" | "0" | "" => Ok(false),
            other => Err(self.diag(Some(n), &p, format!("expected true or false, found \"{}\"", abbreviate(other)))),
        }
    }

    pub(super) fn id_of(&self, node: &Node, path: &str) -> R<String> {
        match node.get("_id") {
            Some(n) => Ok(self.text(n, &format!("{path}._id"))?.trim().to_string()),
            None if matches!(node.value, Value::Map(_)) => Err(self.diag(Some(node), path, "missing \"_id\"")),
            None => Err(self.diag(
                Some(node),
                path,
                format!("expected an object with an \"_id\", found {}", node.kind_name()),
            )),
        }
    }
}

/// Each element of a repeated key, with its path (`Objects.Mesh[2]`, 1-based, or `Objects.Mesh`
/// for a single element).
pub(super) fn elements<'n>(parent: &'n Node, path: &str, key: &str) -> Vec<(&'n Node, String)> {
    match parent.get(key) {
        None => Vec::new(),
        Some(n) => match &n.value {
            Value::List(items) => {
                items.iter().enumerate().map(|(i, it)| (it, format!("{path}.{key}[{}]", i + 1))).collect()
            }
            Value::Null => Vec::new(),
            _ => vec![(n, format!("{path}.{key}"))],
        },
    }
}

/// Where the object element `node` at `path` was written: its path, `_id` and `Material`.
pub(super) fn origin_of(node: &Node, path: &str) -> crate::scene::desc::Origin {
    let text = |key: &str| node.get(key).and_then(Node::text).unwrap_or("").trim().to_string();
    crate::scene::desc::Origin { path: path.to_string(), id: text("_id"), material: text("Material") }
}

/// At most 60 characters of `s`, for messages.
pub(super) fn abbreviate(s: &str) -> String {
    if s.chars().count() <= 60 { s.to_string() } else { format!("{}...", s.chars().take(57).collect::<String>()) }
}

/// Ids for a help line: sorted as numbers would be, at most 20 of them.
pub(super) fn id_list<'a>(ids: impl IntoIterator<Item = &'a str>) -> String {
    let mut ids: Vec<&str> = ids.into_iter().collect();
    ids.sort_by_key(|s| (s.len(), s.to_string()));
    if ids.len() <= 20 { ids.join(", ") } else { format!("{}, ... ({} in all)", ids[..20].join(", "), ids.len()) }
}

pub(super) fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}
