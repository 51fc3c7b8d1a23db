//! The wide node layout of the BVH: [`WIDTH`] child boxes per [`Node`] in structure-of-arrays
//! form, so that one node tests all its children at once with SIMD, and the `Child` word that
//! says what each child is (an inner node, by its byte offset in the node array, or a leaf's
//! range of primitive slots). [`super::collapse`] writes nodes, [`super::bvh`] walks them.

use super::aabb::Aabb;
use glam::Vec3;

/// Children per node.
pub const WIDTH: usize = 8;

/// `WIDTH` child boxes, structure of arrays: `b[0..3]` are the minimum x, y, z of the children
/// and `b[3..6]` the maxima, then what each child is. An empty slot has an inverted box and is
/// never entered. 256 bytes: four cache lines.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
pub struct Node {
    pub(super) b: [[f32; WIDTH]; 6],
    pub(super) kids: [Child; WIDTH],
}

/// A child of a node: an inner node (`count == 0`) or a leaf (`count` primitives from slot
/// `index`). An inner node's `index` is its offset in the node array in 8-byte units (node
/// index times [`Child::SCALE`]): the walk then finds a row of it at `row + 8 * index`, an
/// address the load computes itself (8 is the largest scale of x86's addressing), where a node
/// index would cost a shift on the chain from one node to the next. Eight bytes, moved as one
/// word to and from the stack.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(C, align(8))]
pub(super) struct Child {
    pub(super) index: u32,
    pub(super) count: u32,
}

impl Child {
    pub(super) const ROOT: Child = Child { index: 0, count: 0 };
    const SCALE: u32 = (size_of::<Node>() / 8) as u32;

    /// Inner node number `node`.
    fn inner(node: u32) -> Child {
        let index = node.checked_mul(Child::SCALE).expect("a BVH of more than 2^27 nodes (over 32 GiB)");
        Child { index, count: 0 }
    }

    /// The index in the node array of an inner node.
    #[inline(always)]
    pub(super) fn node(self) -> usize {
        (self.index / Child::SCALE) as usize
    }

    /// An inner node's byte offset in the node array (no division on the way: see above).
    #[inline(always)]
    pub(super) fn byte_offset(self) -> usize {
        8 * self.index as usize
    }
}

impl Node {
    pub(super) const EMPTY: Node = Node {
        b: [
            [f32::MAX; WIDTH],
            [f32::MAX; WIDTH],
            [f32::MAX; WIDTH],
            [-f32::MAX; WIDTH],
            [-f32::MAX; WIDTH],
            [-f32::MAX; WIDTH],
        ],
        kids: [Child::ROOT; WIDTH],
    };

    pub(super) fn set(&mut self, i: usize, b: &Aabb, child: u32, count: u32) {
        let b = padded(b);
        for axis in 0..3 {
            self.b[axis][i] = b.min[axis];
            self.b[axis + 3][i] = b.max[axis];
        }
        self.kids[i] = if count == 0 { Child::inner(child) } else { Child { index: child, count } };
    }

    /// The box of child `i` (inverted for an empty slot).
    pub fn child_bounds(&self, i: usize) -> Aabb {
        Aabb::new(
            Vec3::new(self.b[0][i], self.b[1][i], self.b[2][i]),
            Vec3::new(self.b[3][i], self.b[4][i], self.b[5][i]),
        )
    }

    /// `(child, count)` of slot `i` (`child` a node index where `count == 0`, else the first
    /// primitive slot), or `None` for an empty slot.
    pub fn slot(&self, i: usize) -> Option<(u32, u32)> {
        let k = self.kids[i];
        let child = if k.count == 0 { k.node() as u32 } else { k.index };
        (self.b[0][i] <= self.b[3][i]).then_some((child, k.count))
    }
}

/// Node boxes are grown by a relative hair so that no box is flat: a ray with a zero direction
/// component that lies exactly in a face plane of a flat box (an axis-aligned triangle seen
/// edge-on along an axis) then still enters it.
fn padded(b: &Aabb) -> Aabb {
    let pad = (b.min.abs().max(b.max.abs()) + b.extent()) * 1e-6 + Vec3::splat(1e-30);
    Aabb::new(b.min - pad, b.max + pad)
}
