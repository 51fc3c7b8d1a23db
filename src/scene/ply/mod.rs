//! PLY (Stanford polygon file) mesh reader.
//!
//! This module owns turning the bytes of a `.ply` file into a [`PlyMesh`]:
//! vertex positions, optional normals and texture coordinates, and a list of
//! triangles. It knows nothing about scenes, materials or transforms.
//!
//! Accepted subset of the format:
//! - Header: first line `ply`; `format ascii 1.0`, `format binary_little_endian 1.0`
//!   or `format binary_big_endian 1.0`; `element NAME COUNT`; `property TYPE NAME`;
//!   `property list COUNT_TYPE ITEM_TYPE NAME` (integer count type); `comment` and
//!   `obj_info` lines (ignored); `end_header`. Lines may end in `\n` or `\r\n`.
//! - Scalar types: `char uchar short ushort int uint float double` and
//!   `int8 uint8 int16 uint16 int32 uint32 float32 float64`.
//! - `vertex` (required) must have scalar `x`, `y`, `z`; `nx ny nz` give normals;
//!   `u v`, `s t`, `texture_u texture_v` or `texture_s texture_t` give uvs. Every
//!   other property (colours, lists, ...) is skipped.
//! - `face` (optional: without it the mesh has no triangles) must have an integer
//!   list `vertex_indices` or `vertex_index`; its other properties are skipped.
//!   Polygons are fan-triangulated `(0, i, i + 1)`. A face with fewer than 3
//!   indices counts once in [`PlyMesh::skipped_faces`], and so does each fan
//!   triangle dropped for repeating an index. Indices outside `0..vertex_count`
//!   are an error.
//! - Vertex values that are read (positions, normals, uvs) must be finite and at
//!   most [`MAX_VALUE`] in size (the square of a larger one overflows an f32); NaN,
//!   infinities and huge values are an error.
//! - Any other element, in any order, is skipped.
//!
//! The records of a big binary element are read in parallel pieces when they all have one size
//! (vertices always; faces when every face has as many indices as the first).
//!
//! Header counts are never trusted for allocation: reservations are capped by
//! what the remaining bytes could hold, so a lying header fails fast with
//! [`PlyError::Truncated`]. Element and face numbers in errors are 0-based.
//!
//! [`read_ply`] reads a file in the order its problems show: the first line (a file that is not
//! PLY costs a few bytes, however large), then the header (at most [`MAX_HEADER_BYTES`], parsed
//! before any of the body is read), then the body. Files over [`MAX_PLY_BYTES`] are refused
//! before anything is read. Bytes after the body the header declares are counted
//! ([`PlyMesh::trailing_bytes`]) for the caller to warn about.
//!
//! The reader's parts: `header` (the header and the meaning of its properties), `ascii` and
//! `binary` (the two kinds of body; the binary one reads big elements in parallel pieces),
//! and `out` (the mesh being built, which checks values and indices and triangulates faces).

mod ascii;
mod binary;
mod header;
mod out;
#[cfg(test)]
mod tests;

use ascii::{Tokens, ascii_element};
use binary::{Chunks, binary_element};
use header::{Format, Role, parse_header, setup_face, setup_vertex};
use out::Out;
use std::fmt;
use std::path::Path;

/// A triangle mesh read from a PLY file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlyMesh {
    /// Vertex positions, in file order.
    pub positions: Vec<[f32; 3]>,
    /// Per-vertex normals; `Some` only if the vertex element has `nx`, `ny`, `nz`.
    pub normals: Option<Vec<[f32; 3]>>,
    /// Per-vertex texture coordinates; `Some` only if the vertex element has
    /// `u`/`v`, `s`/`t`, `texture_u`/`texture_v` or `texture_s`/`texture_t`.
    pub uvs: Option<Vec<[f32; 2]>>,
    /// Triangles as 0-based vertex indices.
    pub triangles: Vec<[u32; 3]>,
    /// Faces with fewer than 3 indices, plus every fan triangle dropped because
    /// it repeats a vertex index.
    pub skipped_faces: usize,
    /// Bytes after the body the header declares (for ascii files, from the first one that is
    /// not white space): data the header does not describe, ignored.
    pub trailing_bytes: u64,
}

/// Where in the body of a file an error was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BodyPos {
    /// Byte offset from the start of the file (binary formats).
    Byte(usize),
    /// 1-based line number in the file (ascii format).
    Line(usize),
}

impl fmt::Display for BodyPos {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BodyPos::Byte(b) => write!(f, "byte {b}"),
            BodyPos::Line(l) => write!(f, "line {l}"),
        }
    }
}

const TYPE_NAMES: &str = "char uchar short ushort int uint float double \
                          int8 uint8 int16 uint16 int32 uint32 float32 float64";

/// Everything that can go wrong reading a PLY file.
#[derive(Debug, thiserror::Error)]
pub enum PlyError {
    #[error("cannot read PLY file: {0}")]
    Io(#[from] std::io::Error),
    #[error("not a PLY file: the first line must be `ply`")]
    NotPly,
    #[error("PLY header has no `end_header` line")]
    MissingEndHeader,
    #[error("PLY header has no `end_header` line in its first {} (no header is that long)", crate::scene::load::format_bytes(MAX_HEADER_BYTES as u64))]
    HeaderTooLong,
    #[error("the PLY file is {}; glint reads PLY files up to {}", crate::scene::load::format_bytes(*.0), crate::scene::load::format_bytes(MAX_PLY_BYTES))]
    TooLarge(u64),
    #[error("PLY header has no `format` line (e.g. `format binary_little_endian 1.0`)")]
    MissingFormat,
    #[error(
        "PLY header line {line}: unsupported format `{found}`; accepted: `ascii 1.0`, \
         `binary_little_endian 1.0`, `binary_big_endian 1.0`"
    )]
    UnsupportedFormat { line: usize, found: String },
    #[error("PLY header line {line}: unknown property type `{found}`; accepted: {}", TYPE_NAMES)]
    UnknownType { line: usize, found: String },
    #[error("PLY header line {line}: {message}")]
    BadHeader { line: usize, message: String },
    #[error("PLY header has no `vertex` element")]
    MissingVertexElement,
    #[error("PLY element `vertex` has no `{0}` property (x, y and z are required)")]
    MissingVertexProperty(&'static str),
    #[error("PLY element `face` has no list property `vertex_indices` or `vertex_index`")]
    MissingFaceIndices,
    #[error(
        "PLY body ends at {at} while reading {element} {index} (0-based) of the {count} its \
         header declares: the file is truncated, or its header claims more than it holds"
    )]
    Truncated { element: String, index: u64, count: u64, at: BodyPos },
    #[error(
        "PLY line {line}: found `{found}` for property `{property}` of {element} {index} \
         (0-based); expected {expected}"
    )]
    BadNumber { line: usize, element: String, index: u64, property: String, found: String, expected: &'static str },
    #[error("PLY {at}: list `{property}` of {element} {index} (0-based) has negative count {count}")]
    NegativeListCount { at: BodyPos, element: String, index: u64, property: String, count: i64 },
    #[error(
        "PLY {at}: face {face} (0-based) has vertex index {index}, out of range for \
         {vertex_count} vertices"
    )]
    IndexOutOfRange { at: BodyPos, face: u64, index: i64, vertex_count: u64 },
    #[error(
        "PLY {at}: vertex {vertex} (0-based) has {what} {value}; only finite numbers up to 1e18 \
         in size are accepted"
    )]
    NotFinite { at: BodyPos, vertex: u64, what: &'static str, value: f64 },
}

/// Largest size of a vertex value accepted.
pub const MAX_VALUE: f64 = 1e18;

/// Largest PLY file read (the course's biggest is a few MB; 1.6 million triangles in binary take
/// about 50 MB).
pub const MAX_PLY_BYTES: u64 = 4 << 30;

/// Longest header read looking for `end_header`.
pub const MAX_HEADER_BYTES: usize = 1 << 20;

/// Reads and parses the PLY file at `path` (a regular file: not a directory or a device, up to
/// [`MAX_PLY_BYTES`]): the first line, then the header, then the body (see the module docs).
pub fn read_ply(path: &Path) -> Result<PlyMesh, PlyError> {
    use std::io::Read;
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(PlyError::Io(std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a regular file")));
    }
    if meta.len() > MAX_PLY_BYTES {
        return Err(PlyError::TooLarge(meta.len()));
    }
    let mut file = std::fs::File::open(path)?;
    let mut data = Vec::new();
    // The first line: `ply`, perhaps with white space around it.
    let mut chunk = 64;
    loop {
        let start = data.len();
        (&mut file).take(chunk as u64).read_to_end(&mut data)?;
        let eof = data.len() - start < chunk;
        let line_end = data.iter().position(|&b| b == b'\n');
        let line = &data[..line_end.unwrap_or(data.len())];
        if !line.starts_with(b"ply") || !line[3..].iter().all(u8::is_ascii_whitespace) {
            return Err(PlyError::NotPly);
        }
        // The header, up to `end_header`: parsed (and so checked) before the body is read.
        if let Some(end) = header_end(&data) {
            parse_header(&data[..end])?;
            break;
        }
        if eof {
            return Err(PlyError::MissingEndHeader);
        }
        if data.len() >= MAX_HEADER_BYTES {
            return Err(PlyError::HeaderTooLong);
        }
        chunk = (2 * chunk).min(MAX_HEADER_BYTES - data.len());
    }
    data.reserve_exact((meta.len() as usize).saturating_sub(data.len()));
    file.read_to_end(&mut data)?;
    parse_ply(&data)
}

/// Where the header's `end_header` line ends, once `data` holds it.
fn header_end(data: &[u8]) -> Option<usize> {
    let mut pos = 0;
    while let Some(i) = data[pos..].iter().position(|&b| b == b'\n') {
        let end = pos + i;
        if data[pos..end].trim_ascii() == b"end_header" {
            return Some(end + 1);
        }
        pos = end + 1;
    }
    None
}

/// Parses a whole PLY file held in memory.
pub fn parse_ply(data: &[u8]) -> Result<PlyMesh, PlyError> {
    parse_with(data, Chunks::DEFAULT)
}

fn parse_with(data: &[u8], chunks: Chunks) -> Result<PlyMesh, PlyError> {
    let mut header = parse_header(data)?;
    let mut out = Out { mesh: PlyMesh::default(), vertex_count: None, idx: Vec::new() };
    for el in &mut header.elements {
        match el.role() {
            Role::Vertex => {
                let (normals, uvs) = setup_vertex(el)?;
                out.mesh.normals = normals.then(Vec::new);
                out.mesh.uvs = uvs.then(Vec::new);
                out.vertex_count = Some(el.count);
            }
            Role::Face => setup_face(el)?,
            Role::Other => {}
        }
    }
    if out.vertex_count.is_none() {
        return Err(PlyError::MissingVertexElement);
    }
    let mut pos = header.body_start;
    let mut tokens = Tokens { data, pos, line: header.body_line };
    for el in &header.elements {
        match header.format {
            Format::Ascii => ascii_element(&mut tokens, el, &mut out)?,
            Format::Binary { big } => binary_element(data, &mut pos, big, el, &mut out, chunks)?,
        }
    }
    let rest = match header.format {
        Format::Ascii => {
            let rest = data.get(tokens.pos..).unwrap_or_default();
            rest.iter().position(|b| !b.is_ascii_whitespace()).map_or(0, |i| rest.len() - i)
        }
        Format::Binary { .. } => data.len().saturating_sub(pos),
    };
    out.mesh.trailing_bytes = rest as u64;
    Ok(out.mesh)
}
