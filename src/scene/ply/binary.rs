//! Binary bodies (either byte order): records read by their property types, those of a big
//! element of one record size in parallel pieces.

use super::header::{Element, Kind, Prop, Role, Target};
use super::out::Out;
use super::{BodyPos, PlyError};
use rayon::prelude::*;

/// How a binary element's records are split for reading in parallel (see [`binary_element`]).
#[derive(Debug, Clone, Copy)]
pub(super) struct Chunks {
    /// Elements of fewer records are read in one piece.
    pub(super) from: u64,
    /// Records per piece.
    pub(super) records: usize,
}

impl Chunks {
    /// dump_david16's 1.6M triangles (30 MB): 58 ms in one piece, 42-49 ms in these (2 threads,
    /// the file's read included).
    pub(super) const DEFAULT: Chunks = Chunks { from: 64 * 1024, records: 32 * 1024 };
}

/// Reads the records of element `el` from `*pos` on. Records of one size (every list of every
/// record as long as in the first) are read in pieces in parallel, each into a mesh of its own,
/// appended in order: the same mesh, and the same first error, as reading them one by one.
pub(super) fn binary_element(
    data: &[u8],
    pos: &mut usize,
    big: bool,
    el: &Element,
    out: &mut Out,
    chunks: Chunks,
) -> Result<(), PlyError> {
    let end = BodyPos::Byte(data.len());
    let remaining = data.len().saturating_sub(*pos);
    let fixed = el.fixed_size();
    if let Some(size) = fixed {
        // No lists: bounds-checked once for the whole element.
        if size == 0 {
            return Ok(());
        }
        let fits = (remaining / size) as u64;
        if fits < el.count {
            return Err(el.truncated(fits, end));
        }
        if el.role() == Role::Other {
            *pos += el.count as usize * size;
            return Ok(());
        }
    }
    let uniform = || fixed.or_else(|| uniform_size(data, *pos, big, el));
    if let Some(size) = (el.count >= chunks.from).then(uniform).flatten() {
        let len = el.count as usize * size; // fits: checked above or by `uniform_size`
        let first = *pos;
        *pos += len;
        if el.role() == Role::Other {
            return Ok(());
        }
        let pieces: Vec<Result<Out, PlyError>> = (0..len.div_ceil(chunks.records * size))
            .into_par_iter()
            .map(|c| {
                let mut part = out.empty_like();
                let mut at = first + c * chunks.records * size;
                let records = (c * chunks.records) as u64..(((c + 1) * chunks.records) as u64).min(el.count);
                part.reserve(el.role(), records.end as usize - records.start as usize);
                let mut v = [0.0f64; 8];
                for i in records {
                    binary_record(data, &mut at, big, el, i, &mut part, &mut v)?;
                }
                Ok(part)
            })
            .collect();
        out.reserve(el.role(), el.count as usize);
        for piece in pieces {
            out.append(piece?);
        }
        return Ok(());
    }
    let cap = el.count.min((remaining / el.min_size().max(1)) as u64);
    out.reserve(el.role(), cap as usize);
    let mut v = [0.0f64; 8];
    for i in 0..el.count {
        binary_record(data, pos, big, el, i, out, &mut v)?;
    }
    Ok(())
}

/// The size of every record of `el` (from `pos` on), when it has one list property and every
/// record's list is as long as the first's, and the data holds them all; else `None`.
fn uniform_size(data: &[u8], pos: usize, big: bool, el: &Element) -> Option<usize> {
    let mut lists = el.props.iter().filter(|p| matches!(p.kind, Kind::List { .. }));
    let (Some(list), None) = (lists.next(), lists.next()) else { return None };
    let Kind::List { count, item } = list.kind else { return None };
    let size = |p: &Prop| match p.kind {
        Kind::Scalar(t) => t.size(),
        Kind::List { .. } => 0,
    };
    let before: usize = el.props.iter().take_while(|p| !std::ptr::eq(*p, list)).map(size).sum();
    let scalars: usize = el.props.iter().map(size).sum();
    let n = count.read(data, pos.checked_add(before)?, big)?;
    if !(0.0..=f64::from(u16::MAX)).contains(&n) {
        return None;
    }
    let stride = scalars + count.size() + n as usize * item.size();
    let len = (el.count as usize).checked_mul(stride)?;
    let records = data.get(pos..pos.checked_add(len)?)?;
    // Every count read as the first was (one read per record, 13 bytes apart for triangles).
    let same = |r: &[u8]| count.read(r, before, big) == Some(n);
    records.par_chunks(stride * 4096).all(|c| c.chunks_exact(stride).all(same)).then_some(stride)
}

/// Reads record `i` of `el` at `*pos` (moving it past the record) into `out`; `v` holds the
/// vertex values read.
fn binary_record(
    data: &[u8],
    pos: &mut usize,
    big: bool,
    el: &Element,
    i: u64,
    out: &mut Out,
    v: &mut [f64; 8],
) -> Result<(), PlyError> {
    let end = BodyPos::Byte(data.len());
    let start = *pos;
    for p in &el.props {
        match p.kind {
            Kind::Scalar(ty) => {
                let x = ty.read(data, *pos, big).ok_or_else(|| el.truncated(i, end))?;
                if let Target::Slot(s) = p.target
                    && let Some(dst) = v.get_mut(usize::from(s))
                {
                    *dst = x;
                }
                *pos += ty.size();
            }
            Kind::List { count, item } => {
                let at = BodyPos::Byte(*pos);
                let n = count.read(data, *pos, big).ok_or_else(|| el.truncated(i, end))?;
                *pos += count.size();
                if n < 0.0 {
                    return Err(el.negative(i, p, n, at));
                }
                let left = data.len().saturating_sub(*pos) as u64;
                let bytes = (n as u64)
                    .checked_mul(item.size() as u64)
                    .filter(|&b| b <= left)
                    .ok_or_else(|| el.truncated(i, end))? as usize;
                if p.target == Target::Indices {
                    for off in (*pos..*pos + bytes).step_by(item.size()) {
                        let x = item.read(data, off, big).ok_or_else(|| el.truncated(i, end))?;
                        out.index(x, i, BodyPos::Byte(off))?;
                    }
                }
                *pos += bytes;
            }
        }
    }
    out.finish(el.role(), v, i, BodyPos::Byte(start))
}
