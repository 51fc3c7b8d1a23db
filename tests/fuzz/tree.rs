//! Structure-aware mutations for scenes: parse a seed into glint's own tree, change values, keys
//! and shapes, and write it back as JSON. Unlike byte mutations, these keep the JSON valid, so they
//! reach the loader, `build` and the renderer with scenes that are wrong in meaning: dangling and
//! repeated ids, wrong counts of numbers, extreme values, missing keys, elements of the wrong kind.

use super::mutate::Rng;
use glint::scene::json;
use glint::scene::tree::{Node, Value};

/// Values that ids, indices, counts and coordinates should survive.
const VALUES: &[&str] = &[
    "0",
    "-1",
    "1",
    "2",
    "3",
    "7",
    "12",
    "1e-30",
    "1e30",
    "3.4e38",
    "-3.4e38",
    "1e-45",
    "1e38",
    "1e400",
    "nan",
    "-0",
    "65536",
    "4294967296",
    "0.000001",
    "1e9",
];

/// Keys to add, with values that stress them.
const ADDITIONS: &[(&str, &str)] = &[
    ("Transformations", "t1 s1 r1 c1"),
    ("Transformations", "s1 s1 s1 s1 s1 s1 s1 s1"),
    ("_resetTransform", "true"),
    ("NumSamples", "0"),
    ("_type", "lookAt"),
    ("_type", "dielectric"),
    ("_type", "conductor"),
    ("_type", "mirror"),
    ("_shadingMode", "smooth"),
    ("_vertexOffset", "-2"),
    ("_plyFile", "missing.ply"),
    ("_plyFile", "."),
    ("_baseMeshId", "1"),
    ("MotionBlur", "1 0 0"),
    ("RefractionIndex", "0"),
    ("MaxRecursionDepth", "4000000000"),
    ("Unknown", "1"),
];

/// Mutates the meaning of a scene; `None` when the seed is not JSON.
pub fn mutate_tree(rng: &mut Rng, bytes: &[u8]) -> Option<Vec<u8>> {
    let mut root = json::parse(std::str::from_utf8(bytes).ok()?).ok()?;
    for _ in 0..1 + rng.below(3) {
        let target = rng.below(count(&root));
        let mut seen = 0;
        visit(&mut root, &mut seen, target, rng);
    }
    let mut out = String::new();
    write(&root, &mut out);
    Some(out.into_bytes())
}

fn count(n: &Node) -> usize {
    1 + match &n.value {
        Value::Map(entries) => entries.iter().map(|(_, v)| count(v)).sum(),
        Value::List(items) => items.iter().map(count).sum(),
        _ => 0,
    }
}

/// Mutates the `target`-th node in pre-order.
fn visit(n: &mut Node, seen: &mut usize, target: usize, rng: &mut Rng) -> bool {
    if *seen == target {
        change(n, rng);
        return true;
    }
    *seen += 1;
    match &mut n.value {
        Value::Map(entries) => entries.iter_mut().any(|(_, v)| visit(v, seen, target, rng)),
        Value::List(items) => items.iter_mut().any(|v| visit(v, seen, target, rng)),
        _ => false,
    }
}

fn change(n: &mut Node, rng: &mut Rng) {
    let text = |v: String| Value::Text(v);
    n.value = match std::mem::replace(&mut n.value, Value::Null) {
        Value::Text(s) => {
            let mut toks: Vec<String> = s.split_whitespace().map(String::from).collect();
            match rng.below(6) {
                0 if !toks.is_empty() => {
                    let i = rng.below(toks.len());
                    toks[i] = rng.pick(VALUES).to_string();
                    text(toks.join(" "))
                }
                1 => {
                    if rng.chance(50) {
                        toks.pop();
                    } else {
                        toks.push(rng.pick(VALUES).to_string());
                    }
                    text(toks.join(" "))
                }
                2 => text(rng.pick(VALUES).to_string()),
                3 => {
                    let k = *rng.pick(&[0.0, -1.0, 1e20, 1e-20, 0.5]);
                    let scaled = toks.iter().map(|t| t.parse::<f64>().map_or(t.clone(), |v| format!("{}", v * k)));
                    text(scaled.collect::<Vec<_>>().join(" "))
                }
                4 => rng
                    .pick(&[Value::Null, Value::Map(Vec::new()), Value::List(Vec::new()), text(String::new())])
                    .clone(),
                _ => Value::Map(vec![("_data".into(), Node::new(text(s), n.loc))]),
            }
        }
        Value::Map(mut entries) => match rng.below(5) {
            0 | 1 if !entries.is_empty() => {
                entries.remove(rng.below(entries.len()));
                Value::Map(entries)
            }
            2 => {
                let (k, v) = *rng.pick(ADDITIONS);
                entries.push((k.into(), Node::new(text(v.into()), n.loc)));
                Value::Map(entries)
            }
            3 => {
                let copy = Node::new(Value::Map(entries), n.loc);
                Value::List(vec![copy.clone(), copy])
            }
            _ => rng.pick(&[Value::Null, text("1".into()), Value::List(Vec::new())]).clone(),
        },
        Value::List(mut items) => match rng.below(3) {
            0 if !items.is_empty() => {
                let i = rng.below(items.len());
                let copy = items[i].clone();
                items.push(copy);
                Value::List(items)
            }
            1 if !items.is_empty() => {
                items.remove(rng.below(items.len()));
                Value::List(items)
            }
            _ => {
                items.reverse();
                Value::List(items)
            }
        },
        Value::Null => text("1".into()),
    };
}

fn write(n: &Node, out: &mut String) {
    match &n.value {
        Value::Null => out.push_str("null"),
        Value::Text(s) => quote(s, out),
        Value::Map(entries) => {
            out.push('{');
            for (i, (k, v)) in entries.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                quote(k, out);
                out.push_str(": ");
                write(v, out);
            }
            out.push('}');
        }
        Value::List(items) => {
            out.push('[');
            for (i, v) in items.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                write(v, out);
            }
            out.push(']');
        }
    }
}

fn quote(s: &str, out: &mut String) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
}
