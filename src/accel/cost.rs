//! The cost model of the wide tree, by the surface area heuristic: what it costs to stand for a
//! subtree of the binary SAH tree with at most `i` children of a wide node ([`Costs`]), for every
//! `i` up to [`WIDTH`]. The builder ([`super::sah`]) works the costs out for each node as it
//! makes it ([`inner_costs`]); [`super::collapse`] follows the cheapest choices (`distribute`).
//!
//! Costs are in units of one test of a block of primitives (a packet of four triangles in a
//! mesh, one object at the top level), scaled by the surface area of the box tested.

use super::node::WIDTH;

/// `costs[i - 1]`: the cost of standing for a subtree with at most `i` roots.
pub type Costs = [f32; WIDTH];

/// What visiting a wide node costs against testing one block of primitives. Between 1 and 8
/// the trees differ little and trace alike (bench-rays); 2.5 was among the best.
const NODE_COST: f32 = 2.5;

/// The costs of an inner binary node with halves costing `left` and `right`, box area `area`,
/// and `as_leaf` for all its primitives in one leaf (infinite where that would be too big).
pub fn inner_costs(left: &Costs, right: &Costs, area: f32, as_leaf: f32) -> Costs {
    let as_node = NODE_COST * area + distribute(left, right, WIDTH).0;
    let mut costs = [as_leaf.min(as_node); WIDTH];
    for i in 2..=WIDTH {
        costs[i - 1] = distribute(left, right, i).0.min(costs[i - 2]);
    }
    costs
}

/// The cheapest way to give at most `j` roots (`j >= 2`) between two halves: its cost and how
/// many roots go to the left half (the first of equals).
#[inline]
pub(super) fn distribute(left: &Costs, right: &Costs, j: usize) -> (f32, usize) {
    let mut best = (f32::INFINITY, 1);
    for k in 1..j {
        let c = left[k - 1] + right[j - k - 1];
        if c < best.0 {
            best = (c, k);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use crate::accel::aabb::Aabb;
    use crate::accel::sah::build_tree;
    use glam::Vec3;

    fn boxes(n: usize) -> Vec<Aabb> {
        (0..n).map(|i| Aabb::new(Vec3::new(i as f32, 0.0, 0.0), Vec3::new(i as f32 + 0.5, 1.0, 1.0))).collect()
    }

    #[test]
    fn more_roots_never_cost_more_and_the_root_covers_everything() {
        let b = boxes(300);
        let mut order = vec![0; b.len()];
        let root = build_tree(b.len(), |i| b[i], 4, |_| false, &mut order);
        let costs = root.costs();
        assert!(costs.windows(2).all(|w| w[1] <= w[0]), "{costs:?}");
        assert_eq!(root.slots(), (0, 300));
    }
}
