//! Turning the binary SAH tree of [`super::sah`] into the 8-wide nodes of [`super::node`], by
//! dynamic programming over the binary tree (after Ylitie, Karras and Laine, "Efficient
//! incoherent ray traversal on GPUs through compressed wide BVHs", 2017): for every binary node
//! and every `i` up to `WIDTH`, the cheapest way, by the surface area heuristic of the wide tree
//! ([`super::cost`]), to stand for its subtree with at most `i` children of a wide node, each a
//! wide node or a leaf. Unlike opening the largest child until a node is full, this weighs a wide
//! node against the grandchildren it could pull up instead, and merges small subtrees into one
//! leaf (of up to [`MAX_LEAF`](super::sah::MAX_LEAF) primitives) where that is cheaper.
//!
//! The builder works out each node's costs as it makes the node
//! ([`inner_costs`](super::cost::inner_costs)), so the plan costs no pass of its own;
//! [`collapse`] then follows the cheapest choices down from the root, working each choice out
//! again from the costs of the node's halves (`cost::distribute`).

use super::cost::distribute;
use super::node::{Node, WIDTH};
use super::sah::BuildNode;

/// Whether `n` is best a leaf when it stands alone.
fn is_leaf(n: &BuildNode) -> bool {
    match n {
        BuildNode::Leaf { .. } => true,
        // `costs[0]` is the smaller of the two choices, the leaf on a tie.
        BuildNode::Inner { .. } => n.costs()[0] == n.leaf_cost(),
    }
}

/// Up to `WIDTH` roots, in slot order.
struct Roots<'a> {
    items: [Option<&'a BuildNode>; WIDTH],
    len: usize,
}

impl<'a> Roots<'a> {
    fn push(&mut self, n: &'a BuildNode) {
        self.items[self.len] = Some(n);
        self.len += 1;
    }
}

/// Appends the roots that stand for `n` with at most `i` of them.
fn roots<'a>(n: &'a BuildNode, mut i: usize, out: &mut Roots<'a>) {
    let BuildNode::Inner { children, .. } = n else {
        out.push(n);
        return;
    };
    let costs = n.costs();
    // Where more roots cost no less than fewer, the plan took fewer.
    while i > 1 && costs[i - 1] == costs[i - 2] {
        i -= 1;
    }
    if i == 1 {
        out.push(n);
        return;
    }
    let k = distribute(&children[0].costs(), &children[1].costs(), i).1;
    roots(&children[0], k, out);
    roots(&children[1], i - k, out);
}

/// Writes the wide tree for the binary tree at `root` into `out`: the root first, then depth
/// first.
pub fn collapse(root: &BuildNode, out: &mut Vec<Node>) {
    emit(root, out);
}

/// Writes the wide node standing for binary node `n` (as a wide node whatever its own plan:
/// the root) and everything below it; returns its index.
fn emit(n: &BuildNode, out: &mut Vec<Node>) -> u32 {
    let at = out.len();
    out.push(Node::EMPTY);
    let mut kids = Roots { items: [None; WIDTH], len: 0 };
    match n {
        // A binary leaf at the root: one child.
        BuildNode::Leaf { .. } => roots(n, 1, &mut kids),
        BuildNode::Inner { children, .. } => {
            let k = distribute(&children[0].costs(), &children[1].costs(), WIDTH).1;
            roots(&children[0], k, &mut kids);
            roots(&children[1], WIDTH - k, &mut kids);
        }
    }
    let mut node = Node::EMPTY;
    for (i, k) in kids.items[..kids.len].iter().flatten().enumerate() {
        if is_leaf(k) {
            let (start, count) = k.slots();
            node.set(i, k.bounds(), start as u32, count as u32);
        } else {
            let child = emit(k, out);
            node.set(i, k.bounds(), child, 0);
        }
    }
    out[at] = node;
    at as u32
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::aabb::Aabb;
    use crate::accel::bvh::Bvh;
    use crate::accel::sah::MAX_LEAF;
    use glam::Vec3;

    fn boxes(n: usize) -> Vec<Aabb> {
        (0..n).map(|i| Aabb::new(Vec3::new(i as f32, 0.0, 0.0), Vec3::new(i as f32 + 0.5, 1.0, 1.0))).collect()
    }

    #[test]
    fn the_wide_leaves_tile_the_slots_and_stay_small() {
        for n in [1, 2, 7, 8, 9, 64, 1000] {
            let b = boxes(n);
            let bvh = Bvh::build_blocks(n, |i| b[i], 4, |_| false);
            let mut leaves = bvh.leaves();
            leaves.sort();
            let mut next = 0;
            for (first, count) in leaves {
                assert_eq!(first, next, "n = {n}");
                assert!(count as usize <= MAX_LEAF, "n = {n}: a leaf of {count}");
                next += count;
            }
            assert_eq!(next as usize, n);
        }
    }

    #[test]
    fn a_row_of_small_boxes_fills_wide_nodes() {
        // 64 boxes far apart (the builder pairs them in leaves): full wide nodes over the
        // leaves and a root over those beat any tree with emptier nodes.
        let b: Vec<Aabb> = (0..64)
            .map(|i| Aabb::new(Vec3::new(10.0 * i as f32, 0.0, 0.0), Vec3::new(10.0 * i as f32 + 0.1, 0.1, 0.1)))
            .collect();
        let bvh = Bvh::build(&b);
        let leaves = bvh.leaves().len();
        assert!(leaves <= 64);
        assert!(bvh.node_count() <= 1 + leaves.div_ceil(WIDTH), "{} nodes over {leaves} leaves", bvh.node_count());
    }
}
