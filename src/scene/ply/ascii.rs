//! Ascii bodies: whitespace-separated tokens, parsed by their property types, with line numbers
//! for errors.

use super::header::{Element, Kind, Prop, Target, Ty};
use super::out::Out;
use super::{BodyPos, PlyError};

/// Whitespace-separated tokens of an ascii body, tracking line numbers.
pub(super) struct Tokens<'a> {
    pub(super) data: &'a [u8],
    pub(super) pos: usize,
    pub(super) line: usize,
}

impl<'a> Tokens<'a> {
    fn next_token(&mut self) -> Option<&'a [u8]> {
        while let Some(&b) = self.data.get(self.pos) {
            if !b.is_ascii_whitespace() {
                break;
            }
            self.line += usize::from(b == b'\n');
            self.pos += 1;
        }
        let start = self.pos;
        let token_byte = |b: &u8| !b.is_ascii_whitespace();
        while self.data.get(self.pos).is_some_and(token_byte) {
            self.pos += 1;
        }
        self.data.get(start..self.pos).filter(|t| !t.is_empty())
    }

    pub(super) fn value(&mut self, ty: Ty, el: &Element, index: u64, prop: &Prop) -> Result<f64, PlyError> {
        let Some(tok) = self.next_token() else {
            return Err(el.truncated(index, BodyPos::Line(self.line)));
        };
        ty.parse(tok).ok_or_else(|| PlyError::BadNumber {
            line: self.line,
            element: el.name.clone(),
            index,
            property: prop.name.clone(),
            found: String::from_utf8_lossy(tok.get(..40).unwrap_or(tok)).into_owned(),
            expected: ty.expected(),
        })
    }
}

pub(super) fn ascii_element(tok: &mut Tokens, el: &Element, out: &mut Out) -> Result<(), PlyError> {
    if el.props.is_empty() {
        return Ok(());
    }
    let remaining = tok.data.len().saturating_sub(tok.pos);
    let cap = el.count.min((remaining / (2 * el.props.len())) as u64 + 1);
    out.reserve(el.role(), cap as usize);
    let mut v = [0.0f64; 8];
    for i in 0..el.count {
        for p in &el.props {
            match p.kind {
                Kind::Scalar(ty) => {
                    let x = tok.value(ty, el, i, p)?;
                    if let Target::Slot(s) = p.target
                        && let Some(dst) = v.get_mut(usize::from(s))
                    {
                        *dst = x;
                    }
                }
                Kind::List { count, item } => {
                    let n = tok.value(count, el, i, p)?;
                    if n < 0.0 {
                        return Err(el.negative(i, p, n, BodyPos::Line(tok.line)));
                    }
                    for _ in 0..n as u64 {
                        let x = tok.value(item, el, i, p)?;
                        if p.target == Target::Indices {
                            out.index(x, i, BodyPos::Line(tok.line))?;
                        }
                    }
                }
            }
        }
        out.finish(el.role(), &v, i, BodyPos::Line(tok.line))?;
    }
    Ok(())
}
