//! `Scene.Transformations` and the references to them (`"Transformations": "r1 t2 s3"`).
//!
//! ```json
//! "Transformations": {"Translation": {"_id": "1", "_data": "tx ty tz"},
//!                     "Scaling": {"_id": "1", "_data": "sx sy sz"},
//!                     "Rotation": {"_id": "1", "_data": "degrees x y z"},
//!                     "Composite": {"_id": "1", "_data": "16 numbers, row-major"}}
//! ```
//! An object's references apply left to right: "r1 t1 s2" is M = S2 * T1 * R1. Every matrix, and
//! every composition of them, must be invertible with finite 32-bit forms both ways, or it could
//! not place anything; such matrices are errors, not warnings.

use super::values::{abbreviate, elements, id_list};
use super::{Ctx, R, Transforms};
use crate::geometry::transform::{Transform, build};
use crate::scene::tree::Node;
use glam::{DMat4, DVec4};

/// Why a matrix cannot place an object, or `None` when it can.
pub(super) fn unusable(m: &DMat4) -> Option<&'static str> {
    if !m.is_finite() {
        return Some("is not finite (its numbers overflow)");
    }
    if (m.row(3) - DVec4::W).abs().max_element() > 1e-9 {
        return Some("is projective (its last row is not 0 0 0 1), which is not supported");
    }
    if Transform::from_dmat4(*m).is_none() {
        return Some("is singular (not invertible)");
    }
    let inverse = m.inverse();
    let f32_ok = |m: DMat4| m.as_mat4().is_finite() && m.as_mat4().determinant().is_normal();
    if !f32_ok(*m) || !f32_ok(inverse) {
        return Some("is singular or too close to singular for 32-bit floats");
    }
    None
}

impl Ctx {
    pub(super) fn transformations(&mut self, scene: &Node) -> Transforms {
        let mut out = Transforms::new();
        let Some(t) = self.section(scene, "Transformations", "Translation, Scaling, Rotation and Composite") else {
            return out;
        };
        let path = "Scene.Transformations";
        self.check_keys(t, path, &["Translation", "Scaling", "Rotation", "Composite"]);
        for (key, letter, count) in
            [("Translation", 't', 3), ("Scaling", 's', 3), ("Rotation", 'r', 4), ("Composite", 'c', 16)]
        {
            for (node, p) in elements(t, path, key) {
                let parsed = (|| {
                    let id = self.id_of(node, &p)?;
                    let data = node.get("_data").unwrap_or(node);
                    let dpath = format!("{p}._data");
                    let v = self.numbers(data, &dpath, Some(count))?;
                    let m = match letter {
                        't' => build::translation([v[0], v[1], v[2]]),
                        's' => build::scaling([v[0], v[1], v[2]]),
                        'r' if v[1..].iter().all(|&a| a == 0.0) => {
                            return Err(self.diag(Some(data), &dpath, "rotation axis is zero"));
                        }
                        'r' => build::rotation(v[0], [v[1], v[2], v[3]]),
                        _ => {
                            let mut rows = [0.0; 16];
                            rows.copy_from_slice(&v);
                            build::composite_row_major(rows)
                        }
                    };
                    if let Some(why) = unusable(&m) {
                        let mut d = self.diag(Some(data), &dpath, format!("the transformation {why}"));
                        if letter == 's' {
                            d = d.with_help("scaling factors must be non-zero");
                        }
                        return Err(d);
                    }
                    Ok((id, m))
                })();
                let Some((id, m)) = self.keep(parsed) else { continue };
                if out.contains_key(&(letter, id.clone())) {
                    let d = self.diag(
                        node.get("_id"),
                        &format!("{p}._id"),
                        format!("{key} id {} is defined twice; the first one is used", abbreviate(&id)),
                    );
                    self.warn(d);
                    continue;
                }
                out.insert((letter, id), m);
            }
        }
        out
    }

    /// Composes an element's `Transformations` ("r1 t2 s3", applied left to right).
    pub(super) fn transform_of(&self, node: &Node, path: &str, table: &Transforms) -> R<DMat4> {
        let Some(t) = node.get("Transformations") else { return Ok(DMat4::IDENTITY) };
        let path = format!("{path}.Transformations");
        let text = self.text(t, &path)?;
        let mut m = DMat4::IDENTITY;
        for tok in text.split_ascii_whitespace() {
            let mut chars = tok.chars();
            let letter = chars.next().unwrap_or(' ').to_ascii_lowercase();
            let id = chars.as_str();
            if !"tsrc".contains(letter) || id.is_empty() {
                return Err(self
                    .diag(Some(t), &path, format!("\"{}\" is not a transformation reference", abbreviate(tok)))
                    .with_help(
                        "references are t<id>, s<id>, r<id> or c<id> (translation, scaling, rotation, composite)",
                    ));
            }
            if id.contains([',', ';']) {
                return Err(self
                    .diag(Some(t), &path, format!("\"{}\" is not a transformation reference", abbreviate(tok)))
                    .with_help("separate references with spaces: \"t1 s2 r3\""));
            }
            match table.get(&(letter, id.to_string())) {
                Some(x) => m = *x * m,
                None => {
                    let kind = match letter {
                        't' => "Translation",
                        's' => "Scaling",
                        'r' => "Rotation",
                        _ => "Composite",
                    };
                    let defined: Vec<&str> =
                        table.keys().filter(|(l, _)| *l == letter).map(|(_, i)| i.as_str()).collect();
                    let help = if defined.is_empty() {
                        format!("the scene defines no {kind}")
                    } else {
                        format!("defined {kind} ids: {}", id_list(defined))
                    };
                    return Err(self
                        .diag(
                            Some(t),
                            &path,
                            format!(
                                "\"{}\" refers to {kind} {}, which is not defined",
                                abbreviate(tok),
                                abbreviate(id)
                            ),
                        )
                        .with_help(help));
                }
            }
        }
        self.usable(m, Some(t), &path, "the transformations compose to a matrix that")
    }

    /// `m` when it can place an object; an error at `node` otherwise.
    pub(super) fn usable(&self, m: DMat4, node: Option<&Node>, path: &str, what: &str) -> R<DMat4> {
        match unusable(&m) {
            None => Ok(m),
            Some(why) => Err(self.diag(node, path, format!("{what} {why}"))),
        }
    }
}
