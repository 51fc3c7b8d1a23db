//! Tests of the BVH: its invariants on random and degenerate inputs, and both walks (the
//! baseline and the AVX2 build) against brute force.

use super::*;
use crate::accel::aabb::slab;
use crate::accel::sah::MAX_LEAF;

/// A tiny deterministic generator for test data.
pub(crate) struct Lcg(u64);
impl Lcg {
    pub(crate) fn next(&mut self) -> f32 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((self.0 >> 40) as f32) / (1u64 << 24) as f32
    }
    fn v(&mut self) -> Vec3 {
        Vec3::new(self.next(), self.next(), self.next())
    }
}

fn random_boxes(n: usize, seed: u64) -> Vec<Aabb> {
    let mut r = Lcg(seed);
    (0..n)
        .map(|_| {
            let c = r.v() * 10.0;
            let e = r.v() * 0.3;
            Aabb::new(c - e, c + e)
        })
        .collect()
}

fn check_invariants(bvh: &Bvh, boxes: &[Aabb]) {
    // Every primitive is in exactly one leaf, every child lies inside its parent's slot box.
    let mut seen = vec![0u32; boxes.len()];
    fn walk(bvh: &Bvh, boxes: &[Aabb], node: usize, seen: &mut [u32]) {
        let n = &bvh.nodes[node];
        for i in 0..WIDTH {
            let Some((child, count)) = n.slot(i) else { continue };
            let b = n.child_bounds(i);
            if count > 0 {
                for s in child as usize..(child + count) as usize {
                    let p = bvh.order[s] as usize;
                    seen[p] += 1;
                    assert!(b.contains(&boxes[p]));
                }
            } else {
                let c = &bvh.nodes[child as usize];
                for j in 0..WIDTH {
                    if c.slot(j).is_some() {
                        assert!(b.contains(&c.child_bounds(j)));
                    }
                }
                walk(bvh, boxes, child as usize, seen);
            }
        }
    }
    walk(bvh, boxes, 0, &mut seen);
    assert!(seen.iter().all(|&c| c == 1));
}

#[test]
fn invariants_hold_on_random_and_degenerate_inputs() {
    for (n, seed) in [(1, 1), (2, 2), (17, 3), (1000, 4), (40_000, 5)] {
        let boxes = random_boxes(n, seed);
        check_invariants(&Bvh::build(&boxes), &boxes);
    }
    // All primitives at one spot: must still terminate with bounded leaves.
    let same = vec![Aabb::new(Vec3::ZERO, Vec3::ONE); 1000];
    let bvh = Bvh::build(&same);
    check_invariants(&bvh, &same);
    assert!(bvh.nodes.iter().flat_map(|n| n.kids).all(|c| c.count as usize <= MAX_LEAF));
    assert!(Bvh::build(&[]).is_empty());
}

#[test]
fn traversal_finds_the_same_nearest_box_as_brute_force() {
    let boxes = random_boxes(2000, 9);
    let bvh = Bvh::build(&boxes);
    let mut r = Lcg(77);
    for _ in 0..500 {
        let org = Vec3::new(r.next() * 14.0 - 2.0, r.next() * 14.0 - 2.0, -3.0);
        let dir = (Vec3::new(r.next() * 10.0, r.next() * 10.0, 10.0) - org).normalize();
        let inv = dir.recip();
        let brute =
            boxes.iter().filter_map(|b| slab(b.min, b.max, org, inv, f32::INFINITY)).fold(f32::INFINITY, f32::min);
        // Both builds of the walk.
        for avx in [false, true] {
            let mut best = f32::INFINITY;
            let leaf = &mut |first: usize, count: usize, tmax: &mut f32| {
                for s in first..first + count {
                    let b = boxes[bvh.order[s] as usize];
                    if let Some(t) = slab(b.min, b.max, org, inv, *tmax)
                        && t < best
                    {
                        best = t;
                    }
                }
                *tmax = tmax.min(best);
                false
            };
            if walk_in(&bvh, avx, true, org, dir, leaf).is_none() {
                continue;
            }
            assert_eq!(best, brute, "AVX2 {avx}");
        }
    }
}

/// The walk over `bvh` of the ray `org + t*dir`, `t >= 0`, in the baseline build or (`avx`)
/// the AVX2 one, nearest child first or not; what it returns, or `None` where this CPU has
/// no AVX2 build to run.
fn walk_in<F: Leaf>(bvh: &Bvh, avx: bool, nearest: bool, org: Vec3, dir: Vec3, leaf: &mut F) -> Option<bool> {
    let t = f32::INFINITY;
    match (avx, nearest) {
        (false, true) => Some(bvh.walk::<true, F8, _>(org, dir, t, leaf)),
        (false, false) => Some(bvh.walk::<false, F8, _>(org, dir, t, leaf)),
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the CPU has AVX2 and FMA (checked first).
        (true, true) if has_avx2_fma() => Some(unsafe { bvh.walk_avx2::<true, _>(org, dir, t, leaf) }),
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above.
        (true, false) if has_avx2_fma() => Some(unsafe { bvh.walk_avx2::<false, _>(org, dir, t, leaf) }),
        _ => None,
    }
}

/// Whether the ray meets box `b` grown by `grow` (a fraction of its coordinates' size and of
/// the ray origin's) at some `t >= 0`, in exact arithmetic (f64 holds every difference and
/// quotient of these floats closely enough: the test's margins are far wider).
fn meets(b: &Aabb, org: Vec3, dir: Vec3, grow: f64) -> bool {
    let (mut near, mut far) = (0.0f64, f64::INFINITY);
    for a in 0..3 {
        let size = (b.min[a].abs().max(b.max[a].abs()) + org[a].abs() + (b.max[a] - b.min[a])) as f64;
        let (lo, hi) = (b.min[a] as f64 - grow * size, b.max[a] as f64 + grow * size);
        let (o, d) = (org[a] as f64, dir[a] as f64);
        if d == 0.0 {
            if o < lo || o > hi {
                return false;
            }
            continue;
        }
        let (t0, t1) = ((lo - o) / d, (hi - o) / d);
        near = near.max(t0.min(t1));
        far = far.min(t0.max(t1));
    }
    near <= far
}

/// The leaves `(first, count)` whose boxes, and those of all the nodes above them, the ray
/// meets by [`meets`] with the boxes grown by `grow`: what a walk must visit (`grow` = 0)
/// and at most may (a small `grow`).
fn leaves_met(bvh: &Bvh, org: Vec3, dir: Vec3, grow: f64) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut todo = vec![0];
    while let Some(node) = todo.pop() {
        for i in 0..WIDTH {
            let Some((child, count)) = bvh.nodes[node].slot(i) else { continue };
            if !meets(&bvh.nodes[node].child_bounds(i), org, dir, grow) {
                continue;
            }
            if count > 0 { out.push((child as usize, count as usize)) } else { todo.push(child as usize) }
        }
    }
    out.sort();
    out
}

/// Both builds of the walk, closest hit and any hit, enter every box the ray meets (exactly
/// computed) and little more: the fused slab test of the AVX2 build and the baseline's
/// subtract-then-multiply stay conservative, the ray along an axis and from inside boxes
/// included.
#[test]
fn both_walks_enter_every_box_the_ray_meets_and_little_more() {
    // The boxes near the world's origin, and the same boxes far from it.
    let near = random_boxes(3000, 21);
    let shift = Vec3::new(3e4, -2e4, 1e4);
    let far: Vec<Aabb> = near.iter().map(|b| Aabb::new(b.min + shift, b.max + shift)).collect();
    let mut r = Lcg(5);
    let mut total = 0;
    for (boxes, at) in [(&near, Vec3::ZERO), (&far, shift)] {
        let bvh = Bvh::build(boxes);
        for k in 0..400 {
            // Rays from inside and outside the boxes, some along an axis (zero direction parts),
            // some from far away.
            let far_away = if k % 5 == 0 { 1e4 } else { 1.0 };
            let org = at + Vec3::new(r.next() * 14.0 - 2.0, r.next() * 14.0 - 2.0, r.next() * 14.0 - 2.0) * far_away;
            let mut dir = Vec3::new(r.next() - 0.5, r.next() - 0.5, r.next() - 0.5);
            if k % 7 == 0 {
                dir.x = 0.0;
            }
            if k % 5 == 0 {
                dir = (at + Vec3::splat(5.0) + dir - org).normalize();
            }
            let must = leaves_met(&bvh, org, dir, 0.0);
            let may = leaves_met(&bvh, org, dir, 1e-5);
            total += must.len();
            for (avx, nearest) in [(false, true), (false, false), (true, true), (true, false)] {
                let mut seen = Vec::new();
                let leaf = &mut |first: usize, count: usize, _: &mut f32| {
                    seen.push((first, count));
                    false
                };
                let Some(ended) = walk_in(&bvh, avx, nearest, org, dir, leaf) else { continue };
                assert!(!ended, "this leaf never ends the walk");
                seen.sort();
                let what = format!("ray {k} ({org}, {dir}), AVX2 {avx}, nearest first {nearest}");
                assert!(must.iter().all(|l| seen.binary_search(l).is_ok()), "{what}: a leaf met is not visited");
                assert!(seen.iter().all(|l| may.binary_search(l).is_ok()), "{what}: a leaf not met is visited");
            }
        }
    }
    // The rays reach leaves (the test compares something).
    assert!(total > 500, "{total} leaf visits");
}
