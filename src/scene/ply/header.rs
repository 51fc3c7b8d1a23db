//! The PLY header: its lines (format, elements, properties and their types), and which
//! properties of the `vertex` and `face` elements the reader fills the mesh from.

use super::{BodyPos, PlyError};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Ty {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Ty {
    fn from_name(s: &str) -> Option<Ty> {
        Some(match s {
            "char" | "int8" => Ty::I8,
            "uchar" | "uint8" => Ty::U8,
            "short" | "int16" => Ty::I16,
            "ushort" | "uint16" => Ty::U16,
            "int" | "int32" => Ty::I32,
            "uint" | "uint32" => Ty::U32,
            "float" | "float32" => Ty::F32,
            "double" | "float64" => Ty::F64,
            _ => return None,
        })
    }

    pub(super) fn size(self) -> usize {
        match self {
            Ty::I8 | Ty::U8 => 1,
            Ty::I16 | Ty::U16 => 2,
            Ty::I32 | Ty::U32 | Ty::F32 => 4,
            Ty::F64 => 8,
        }
    }

    fn is_int(self) -> bool {
        !matches!(self, Ty::F32 | Ty::F64)
    }

    pub(super) fn expected(self) -> &'static str {
        match self {
            Ty::I8 => "an integer from -128 to 127 (char)",
            Ty::U8 => "an integer from 0 to 255 (uchar)",
            Ty::I16 => "an integer from -32768 to 32767 (short)",
            Ty::U16 => "an integer from 0 to 65535 (ushort)",
            Ty::I32 => "an integer from -2147483648 to 2147483647 (int)",
            Ty::U32 => "an integer from 0 to 4294967295 (uint)",
            Ty::F32 | Ty::F64 => "a number",
        }
    }

    /// Parses one ascii token; `None` if it is not a valid value of this type.
    pub(super) fn parse(self, tok: &[u8]) -> Option<f64> {
        let s = std::str::from_utf8(tok).ok()?;
        if !self.is_int() {
            return s.parse::<f64>().ok();
        }
        let v: i64 = s.parse().ok()?;
        let fits = match self {
            Ty::I8 => i8::try_from(v).is_ok(),
            Ty::U8 => u8::try_from(v).is_ok(),
            Ty::I16 => i16::try_from(v).is_ok(),
            Ty::U16 => u16::try_from(v).is_ok(),
            Ty::I32 => i32::try_from(v).is_ok(),
            _ => u32::try_from(v).is_ok(),
        };
        fits.then_some(v as f64)
    }

    /// Reads one binary value at `off`; `None` if it does not fit in `b`.
    pub(super) fn read(self, b: &[u8], off: usize, big: bool) -> Option<f64> {
        macro_rules! get {
            ($t:ty) => {{
                const N: usize = size_of::<$t>();
                let a: [u8; N] = b.get(off..off.checked_add(N)?)?.try_into().ok()?;
                if big { <$t>::from_be_bytes(a) } else { <$t>::from_le_bytes(a) }
            }};
        }
        Some(match self {
            Ty::I8 => f64::from(get!(i8)),
            Ty::U8 => f64::from(get!(u8)),
            Ty::I16 => f64::from(get!(i16)),
            Ty::U16 => f64::from(get!(u16)),
            Ty::I32 => f64::from(get!(i32)),
            Ty::U32 => f64::from(get!(u32)),
            Ty::F32 => f64::from(get!(f32)),
            Ty::F64 => get!(f64),
        })
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Kind {
    Scalar(Ty),
    List { count: Ty, item: Ty },
}

/// What to do with one property's values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Target {
    Ignore,
    /// Vertex value slot: 0..3 position, 3..6 normal, 6..8 uv.
    Slot(u8),
    /// The face's vertex index list.
    Indices,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Role {
    Vertex,
    Face,
    Other,
}

#[derive(Debug)]
pub(super) struct Prop {
    pub(super) name: String,
    pub(super) kind: Kind,
    pub(super) line: usize,
    pub(super) target: Target,
}

#[derive(Debug)]
pub(super) struct Element {
    pub(super) name: String,
    pub(super) count: u64,
    pub(super) props: Vec<Prop>,
}

impl Element {
    pub(super) fn role(&self) -> Role {
        match self.name.as_str() {
            "vertex" => Role::Vertex,
            "face" => Role::Face,
            _ => Role::Other,
        }
    }

    /// Record size when the element has no list properties.
    pub(super) fn fixed_size(&self) -> Option<usize> {
        self.props.iter().try_fold(0, |acc, p| match p.kind {
            Kind::Scalar(t) => Some(acc + t.size()),
            Kind::List { .. } => None,
        })
    }

    /// Smallest possible binary record (lists empty).
    pub(super) fn min_size(&self) -> usize {
        let size = |p: &Prop| match p.kind {
            Kind::Scalar(t) | Kind::List { count: t, .. } => t.size(),
        };
        self.props.iter().map(size).sum()
    }

    pub(super) fn truncated(&self, index: u64, at: BodyPos) -> PlyError {
        let (element, count) = (self.name.clone(), self.count);
        PlyError::Truncated { element, index, count, at }
    }

    pub(super) fn negative(&self, index: u64, prop: &Prop, count: f64, at: BodyPos) -> PlyError {
        let (element, property, count) = (self.name.clone(), prop.name.clone(), count as i64);
        PlyError::NegativeListCount { at, element, index, property, count }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Format {
    Ascii,
    Binary { big: bool },
}

pub(super) struct Header {
    pub(super) format: Format,
    pub(super) elements: Vec<Element>,
    pub(super) body_start: usize,
    pub(super) body_line: usize,
}

pub(super) fn parse_header(data: &[u8]) -> Result<Header, PlyError> {
    let first_end = data.iter().position(|&b| b == b'\n').unwrap_or(data.len());
    if !data.starts_with(b"ply") || data[..first_end].trim_ascii() != b"ply" {
        return Err(PlyError::NotPly);
    }
    let mut lines: Vec<&[u8]> = Vec::new();
    let mut pos = 0;
    let body_start = loop {
        if pos >= data.len() {
            return Err(PlyError::MissingEndHeader);
        }
        let end = data[pos..].iter().position(|&b| b == b'\n').map_or(data.len(), |i| pos + i);
        let line = data[pos..end].trim_ascii();
        pos = (end + 1).min(data.len());
        if line == b"end_header" {
            break pos;
        }
        lines.push(line);
    };

    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    for (i, raw) in lines.iter().enumerate().skip(1) {
        let line = i + 1;
        let bad = |message: String| PlyError::BadHeader { line, message };
        let text = std::str::from_utf8(raw).map_err(|_| bad("line is not ASCII text".into()))?;
        let words: Vec<&str> = text.split_ascii_whitespace().collect();
        match words.as_slice() {
            [] | ["comment", ..] | ["obj_info", ..] => {}
            ["format", rest @ ..] => {
                if format.is_some() {
                    return Err(bad("second `format` line".into()));
                }
                let v1 = |v: &str| matches!(v, "1.0" | "1");
                format = Some(match rest {
                    ["ascii", v] if v1(v) => Format::Ascii,
                    ["binary_little_endian", v] if v1(v) => Format::Binary { big: false },
                    ["binary_big_endian", v] if v1(v) => Format::Binary { big: true },
                    _ => {
                        let found = rest.join(" ");
                        return Err(PlyError::UnsupportedFormat { line, found });
                    }
                });
            }
            ["element", name, count] => {
                let count = count.parse::<u64>().map_err(|_| {
                    bad(format!("element `{name}` has count `{count}`; expected a non-negative integer"))
                })?;
                if elements.iter().any(|e| e.name == *name) {
                    return Err(bad(format!("duplicate element `{name}`")));
                }
                let name = name.to_string();
                let props = Vec::new();
                elements.push(Element { name, count, props });
            }
            ["element", ..] => {
                return Err(bad(format!("expected `element NAME COUNT`, found `{text}`")));
            }
            ["property", rest @ ..] => {
                let Some(el) = elements.last_mut() else {
                    return Err(bad("`property` line before any `element` line".into()));
                };
                let ty = |s: &str| {
                    let found = s.to_string();
                    Ty::from_name(s).ok_or(PlyError::UnknownType { line, found })
                };
                let (kind, name) = match rest {
                    ["list", count, item, name] => {
                        let (count_ty, item) = (ty(count)?, ty(item)?);
                        if !count_ty.is_int() {
                            return Err(bad(format!(
                                "list `{name}` has count type `{count}`; it must be an integer type"
                            )));
                        }
                        (Kind::List { count: count_ty, item }, *name)
                    }
                    [t, name] if *t != "list" => (Kind::Scalar(ty(t)?), *name),
                    _ => {
                        return Err(bad(format!(
                            "expected `property TYPE NAME` or \
                             `property list COUNT_TYPE ITEM_TYPE NAME`, found `{text}`"
                        )));
                    }
                };
                if el.props.iter().any(|p| p.name == name) {
                    let message = format!("duplicate property `{name}` in element `{}`", el.name);
                    return Err(bad(message));
                }
                let name = name.to_string();
                let target = Target::Ignore;
                el.props.push(Prop { name, kind, line, target });
            }
            [other, ..] => {
                return Err(bad(format!(
                    "unknown keyword `{other}`; expected format, element, property, \
                     comment, obj_info or end_header"
                )));
            }
        }
    }
    Ok(Header { format: format.ok_or(PlyError::MissingFormat)?, elements, body_start, body_line: lines.len() + 2 })
}

/// Marks the position/normal/uv properties; returns whether normals and uvs exist.
pub(super) fn setup_vertex(el: &mut Element) -> Result<(bool, bool), PlyError> {
    let find = |name: &str| match el.props.iter().enumerate().find(|(_, p)| p.name == name) {
        Some((_, p)) if matches!(p.kind, Kind::List { .. }) => Err(PlyError::BadHeader {
            line: p.line,
            message: format!("property `{name}` of element `vertex` must be a scalar, not a list"),
        }),
        found => Ok(found.map(|(i, _)| i)),
    };
    let mut slots = Vec::new();
    for (name, slot) in [("x", 0), ("y", 1), ("z", 2)] {
        slots.push((find(name)?.ok_or(PlyError::MissingVertexProperty(name))?, slot));
    }
    let normals = match (find("nx")?, find("ny")?, find("nz")?) {
        (Some(a), Some(b), Some(c)) => {
            slots.extend([(a, 3), (b, 4), (c, 5)]);
            true
        }
        _ => false,
    };
    let mut uvs = false;
    for (u, v) in [("u", "v"), ("s", "t"), ("texture_u", "texture_v"), ("texture_s", "texture_t")] {
        if let (Some(a), Some(b)) = (find(u)?, find(v)?) {
            slots.extend([(a, 6), (b, 7)]);
            uvs = true;
            break;
        }
    }
    for (i, slot) in slots {
        if let Some(p) = el.props.get_mut(i) {
            p.target = Target::Slot(slot);
        }
    }
    Ok((normals, uvs))
}

/// Marks the face's vertex index list.
pub(super) fn setup_face(el: &mut Element) -> Result<(), PlyError> {
    let names = ["vertex_indices", "vertex_index"];
    let p = (names.iter())
        .find_map(|n| el.props.iter().position(|p| p.name == *n))
        .and_then(|i| el.props.get_mut(i))
        .ok_or(PlyError::MissingFaceIndices)?;
    match p.kind {
        Kind::List { item, .. } if item.is_int() => {
            p.target = Target::Indices;
            Ok(())
        }
        _ => Err(PlyError::BadHeader {
            line: p.line,
            message: format!("face property `{}` must be a list of an integer type", p.name),
        }),
    }
}
