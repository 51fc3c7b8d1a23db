//! Ray-triangle intersection (Möller-Trumbore on a precomputed vertex and two edges).

use super::Tolerance;
use crate::accel::lanes::{Lanes, Ray8, cross3, dot3, splat3, sub3};
use glam::{Vec3, Vec4};

/// A triangle laid out for intersection: one vertex and the two edges from it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriAccel {
    pub v0: Vec3,
    pub e1: Vec3,
    pub e2: Vec3,
}

impl TriAccel {
    pub fn new(a: Vec3, b: Vec3, c: Vec3) -> Self {
        TriAccel { v0: a, e1: b - a, e2: c - a }
    }

    /// Unnormalised geometric normal (counter-clockwise a, b, c faces towards it); length is twice the area.
    #[inline]
    pub fn normal(&self) -> Vec3 {
        self.e1.cross(self.e2)
    }

    /// The hit distance and barycentrics (u at b, v at c) if the ray `o + t*d` meets the triangle
    /// with `tol.t_min < t < tmax`. Both faces count unless `tol.cull_backfaces`.
    #[inline(always)]
    pub fn intersect(&self, o: Vec3, d: Vec3, tmax: f32, tol: Tolerance) -> Option<(f32, f32, f32)> {
        let p = d.cross(self.e2);
        let det = self.e1.dot(p);
        // det = -d.n: negative when the ray meets the back face.
        if det == 0.0 || !det.is_finite() || (tol.cull_backfaces && det < 0.0) {
            return None;
        }
        let inv = 1.0 / det;
        let s = o - self.v0;
        let u = s.dot(p) * inv;
        if u < -tol.edge || u > 1.0 + tol.edge {
            return None;
        }
        let q = s.cross(self.e1);
        let v = d.dot(q) * inv;
        if v < -tol.edge || u + v > 1.0 + tol.edge {
            return None;
        }
        let t = self.e2.dot(q) * inv;
        (t > tol.t_min && t < tmax).then_some((t, u, v))
    }
}

/// A ray broadcast to four lanes, for [`Tri4::intersect`].
#[derive(Debug, Clone, Copy)]
pub struct Ray4 {
    o: [Vec4; 3],
    d: [Vec4; 3],
}

impl Ray4 {
    #[inline]
    pub fn new(o: Vec3, d: Vec3) -> Self {
        Ray4 {
            o: [Vec4::splat(o.x), Vec4::splat(o.y), Vec4::splat(o.z)],
            d: [Vec4::splat(d.x), Vec4::splat(d.y), Vec4::splat(d.z)],
        }
    }

    /// The ray of `r` in four lanes (its lower four: no new broadcasts).
    #[inline(always)]
    pub fn from_lanes<L: Lanes>(r: &Ray8<L>) -> Self {
        Ray4 { o: r.o.map(L::low), d: r.d.map(L::low) }
    }
}

/// The hit lane of `mask` (not empty) with the smallest `t` (the first of equals: what testing
/// the lanes one after another with a shrinking `tmax` picks), with its t, u, v.
#[inline(always)]
fn nearest_lane(mut mask: u32, t: &[f32], u: &[f32], v: &[f32]) -> (usize, f32, f32, f32) {
    let mut best = mask.trailing_zeros() as usize;
    mask &= mask - 1;
    while mask != 0 {
        let i = mask.trailing_zeros() as usize;
        mask &= mask - 1;
        if t[i] < t[best] {
            best = i;
        }
    }
    (best, t[best], u[best], v[best])
}

#[inline(always)]
fn cross8<L: Lanes>(a: &[L; 3], b: &[L; 3]) -> [L; 3] {
    // The operations of `cross4`, in its order.
    [a[1].mul(b[2]).sub(b[1].mul(a[2])), a[2].mul(b[0]).sub(b[2].mul(a[0])), a[0].mul(b[1]).sub(b[0].mul(a[1]))]
}

#[inline(always)]
fn dot8<L: Lanes>(a: &[L; 3], b: &[L; 3]) -> L {
    a[0].mul(b[0]).add(a[1].mul(b[1])).add(a[2].mul(b[2]))
}

/// Four triangles, structure of arrays (vertex and two edges per lane), tested at once with
/// SIMD; unused lanes are degenerate (zero edges) and never hit. `slot[lane]` is the triangle's
/// slot in the mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(16))]
pub struct Tri4 {
    v0: [Vec4; 3],
    e1: [Vec4; 3],
    e2: [Vec4; 3],
    pub slot: [u32; 4],
}

#[inline(always)]
fn cross4(a: &[Vec4; 3], b: &[Vec4; 3]) -> [Vec4; 3] {
    // The same operations, in the same order, as glam's scalar `Vec3::cross`.
    [a[1] * b[2] - b[1] * a[2], a[2] * b[0] - b[2] * a[0], a[0] * b[1] - b[0] * a[1]]
}

#[inline(always)]
fn dot4(a: &[Vec4; 3], b: &[Vec4; 3]) -> Vec4 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl Tri4 {
    /// Packs up to four triangles `(slot, tri)`.
    pub fn new(tris: &[(u32, TriAccel)]) -> Self {
        assert!(!tris.is_empty() && tris.len() <= 4);
        let mut t = Tri4 { v0: [Vec4::ZERO; 3], e1: [Vec4::ZERO; 3], e2: [Vec4::ZERO; 3], slot: [u32::MAX; 4] };
        for (lane, (slot, tri)) in tris.iter().enumerate() {
            for axis in 0..3 {
                t.v0[axis][lane] = tri.v0[axis];
                t.e1[axis][lane] = tri.e1[axis];
                t.e2[axis][lane] = tri.e2[axis];
            }
            t.slot[lane] = *slot;
        }
        t
    }

    /// The mask of lanes hit with `tol.t_min < t < tmax`, and t, u, v per lane; exactly the
    /// arithmetic of [`TriAccel::intersect`] lane by lane.
    #[inline(always)]
    pub fn hits(&self, r: &Ray4, tmax: f32, tol: Tolerance) -> (u32, Vec4, Vec4, Vec4) {
        let p = cross4(&r.d, &self.e2);
        let det = dot4(&self.e1, &p);
        let inv = Vec4::ONE / det;
        let s = [r.o[0] - self.v0[0], r.o[1] - self.v0[1], r.o[2] - self.v0[2]];
        let u = dot4(&s, &p) * inv;
        let lo = Vec4::splat(-tol.edge);
        let hi = Vec4::splat(1.0 + tol.edge);
        let mut ok = det.cmpne(Vec4::ZERO) & det.abs().cmplt(Vec4::INFINITY) & u.cmpge(lo) & u.cmple(hi);
        if tol.cull_backfaces {
            ok &= det.cmpge(Vec4::ZERO);
        }
        // No early exit where every lane misses on the first barycentric: on bench-rays' shadow
        // rays some lane of a packet passes it three times in four (and of a pair, below, five
        // in six), and without the branch every set traced 2-7% faster.
        let q = cross4(&s, &self.e1);
        let v = dot4(&r.d, &q) * inv;
        let t = dot4(&self.e2, &q) * inv;
        ok &= v.cmpge(lo) & (u + v).cmple(hi) & t.cmpgt(Vec4::splat(tol.t_min)) & t.cmplt(Vec4::splat(tmax));
        (ok.bitmask(), t, u, v)
    }

    /// [`Tri4::hits`] for two packets at once, `self` in lanes 0-3 and `other` in 4-7: one
    /// test of eight triangles where `L` is one AVX register, each lane's arithmetic exactly
    /// that of [`Tri4::hits`] (and of [`TriAccel::intersect`]).
    #[inline(always)]
    pub fn hits_pair<L: Lanes>(&self, other: &Tri4, r: &Ray8<L>, tmax: f32, tol: Tolerance) -> (u32, L, L, L) {
        let both = |a: &[Vec4; 3], b: &[Vec4; 3]| [L::join(a[0], b[0]), L::join(a[1], b[1]), L::join(a[2], b[2])];
        let (e1, e2) = (both(&self.e1, &other.e1), both(&self.e2, &other.e2));
        let p = cross8(&r.d, &e2);
        let det = dot8(&e1, &p);
        let inv = L::splat(1.0).div(det);
        let v0 = both(&self.v0, &other.v0);
        let s = [r.o[0].sub(v0[0]), r.o[1].sub(v0[1]), r.o[2].sub(v0[2])];
        let u = dot8(&s, &p).mul(inv);
        let lo = L::splat(-tol.edge);
        let hi = L::splat(1.0 + tol.edge);
        let zero = L::splat(0.0);
        let mut ok = det.ne(zero) & det.abs().lt(L::splat(f32::INFINITY)) & u.ge(lo) & u.le(hi);
        if tol.cull_backfaces {
            ok = ok & det.ge(zero);
        }
        let q = cross8(&s, &e1);
        let v = dot8(&r.d, &q).mul(inv);
        let t = dot8(&e2, &q).mul(inv);
        ok = ok & v.ge(lo) & u.add(v).le(hi) & t.gt(L::splat(tol.t_min)) & t.lt(L::splat(tmax));
        (L::bits(ok), t, u, v)
    }

    /// The nearest hit among the four: (lane, t, u, v).
    #[inline(always)]
    pub fn intersect(&self, r: &Ray4, tmax: f32, tol: Tolerance) -> Option<(usize, f32, f32, f32)> {
        let (mask, t, u, v) = self.hits(r, tmax, tol);
        if mask == 0 {
            return None;
        }
        Some(nearest_lane(mask, &t.to_array(), &u.to_array(), &v.to_array()))
    }

    /// [`Tri4::intersect`] over [`Tri4::hits_pair`]: the lane (0-3 `self`'s, 4-7 `other`'s).
    #[inline(always)]
    pub fn intersect_pair<L: Lanes>(
        &self,
        other: &Tri4,
        r: &Ray8<L>,
        tmax: f32,
        tol: Tolerance,
    ) -> Option<(usize, f32, f32, f32)> {
        let (mask, t, u, v) = self.hits_pair(other, r, tmax, tol);
        if mask == 0 {
            return None;
        }
        Some(nearest_lane(mask, &t.to_array(), &u.to_array(), &v.to_array()))
    }

    /// Triangle `k` of the four (a used lane: `slot[k] != u32::MAX`).
    #[inline(always)]
    pub fn triangle(&self, k: usize) -> TriAccel {
        let v = |a: &[Vec4; 3]| Vec3::new(a[0][k], a[1][k], a[2][k]);
        TriAccel { v0: v(&self.v0), e1: v(&self.e1), e2: v(&self.e2) }
    }

    /// How many lanes are used (they come first).
    #[inline(always)]
    pub fn used(&self) -> usize {
        self.slot.iter().take_while(|&&s| s != u32::MAX).count()
    }

    /// Whether any of the four is hit.
    #[inline(always)]
    pub fn occludes(&self, r: &Ray4, tmax: f32, tol: Tolerance) -> bool {
        self.hits(r, tmax, tol).0 != 0
    }
}

impl TriAccel {
    /// [`TriAccel::intersect`] for every lane of a packet at once (`r`: its rays, lane by lane):
    /// the mask of `lanes` that hit with `tol.t_min < t < tmax`, and t, u, v per lane, each
    /// lane's arithmetic exactly the single-ray test's (in either build of the lanes).
    #[inline(always)]
    pub fn hits_packet<L: Lanes>(&self, r: &Ray8<L>, lanes: u32, tmax: L, tol: Tolerance) -> (u32, L, L, L) {
        let (e1, e2) = (splat3(self.e1), splat3(self.e2));
        let p = cross3(&r.d, &e2);
        let det = dot3(&e1, &p);
        let inv = L::splat(1.0).div(det);
        let s = sub3(&r.o, &splat3(self.v0));
        let u = dot3(&s, &p).mul(inv);
        let lo = L::splat(-tol.edge);
        let hi = L::splat(1.0 + tol.edge);
        let mut ok = det.ne(L::splat(0.0)) & det.abs().lt(L::splat(f32::INFINITY)) & u.ge(lo) & u.le(hi);
        if tol.cull_backfaces {
            ok = ok & det.ge(L::splat(0.0));
        }
        if L::bits(ok) & lanes == 0 {
            let zero = L::splat(0.0);
            return (0, zero, zero, zero);
        }
        let q = cross3(&s, &e1);
        let v = dot3(&r.d, &q).mul(inv);
        let t = dot3(&e2, &q).mul(inv);
        ok = ok & v.ge(lo) & u.add(v).le(hi) & t.gt(L::splat(tol.t_min)) & t.lt(tmax);
        (L::bits(ok) & lanes, t, u, v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::packet::F8;

    const TOL: Tolerance = Tolerance { t_min: 1e-6, edge: 1e-6, cull_backfaces: false };

    /// A deterministic generator of numbers in [-1, 1).
    fn uniform(mut seed: u64) -> impl FnMut() -> f32 {
        move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 40) as f32) / (1u64 << 24) as f32 * 2.0 - 1.0
        }
    }

    fn tri() -> TriAccel {
        TriAccel::new(Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0))
    }

    #[test]
    fn hits_inside_with_barycentrics_and_both_faces() {
        let (t, u, v) = tri().intersect(Vec3::new(0.25, 0.5, 2.0), Vec3::new(0.0, 0.0, -1.0), 10.0, TOL).unwrap();
        assert!((t - 2.0).abs() < 1e-6 && (u - 0.25).abs() < 1e-6 && (v - 0.5).abs() < 1e-6);
        // From behind.
        assert!(tri().intersect(Vec3::new(0.25, 0.25, -2.0), Vec3::new(0.0, 0.0, 1.0), 10.0, TOL).is_some());
        assert!(tri().normal().z > 0.0);
    }

    #[test]
    fn misses_outside_behind_beyond_and_parallel() {
        let t = tri();
        let down = Vec3::new(0.0, 0.0, -1.0);
        assert!(t.intersect(Vec3::new(0.6, 0.6, 1.0), down, 10.0, TOL).is_none()); // past the hypotenuse
        assert!(t.intersect(Vec3::new(-0.1, 0.5, 1.0), down, 10.0, TOL).is_none());
        assert!(t.intersect(Vec3::new(0.2, 0.2, -1.0), down, 10.0, TOL).is_none()); // behind origin
        assert!(t.intersect(Vec3::new(0.2, 0.2, 1.0), down, 0.5, TOL).is_none()); // beyond tmax
        assert!(t.intersect(Vec3::new(-1.0, 0.2, 0.0), Vec3::X, 10.0, TOL).is_none()); // in-plane
    }

    #[test]
    fn edges_and_vertices_are_hit_within_tolerance() {
        let t = tri();
        let down = Vec3::new(0.0, 0.0, -1.0);
        assert!(t.intersect(Vec3::new(0.5, 0.5, 1.0), down, 10.0, TOL).is_some()); // on the hypotenuse
        assert!(t.intersect(Vec3::new(0.0, 0.0, 1.0), down, 10.0, TOL).is_some()); // on a vertex
        assert!(t.intersect(Vec3::new(0.5, -1e-7, 1.0), down, 10.0, TOL).is_some()); // just outside
    }

    #[test]
    fn culling_drops_back_faces_only() {
        let cull = TOL.culling(true);
        assert!(tri().intersect(Vec3::new(0.25, 0.25, 2.0), Vec3::new(0.0, 0.0, -1.0), 10.0, cull).is_some());
        assert!(tri().intersect(Vec3::new(0.25, 0.25, -2.0), Vec3::new(0.0, 0.0, 1.0), 10.0, cull).is_none());
    }

    #[test]
    fn degenerate_triangle_is_never_hit() {
        let flat = TriAccel::new(Vec3::ZERO, Vec3::X, Vec3::X * 2.0);
        assert!(flat.intersect(Vec3::new(0.5, 0.0, 1.0), Vec3::new(0.0, 0.0, -1.0), 10.0, TOL).is_none());
    }

    #[test]
    fn packets_of_four_agree_with_the_scalar_test_bit_for_bit() {
        let mut f = uniform(7);
        for round in 0..2000 {
            let n = round % 4 + 1;
            let tris: Vec<(u32, TriAccel)> = (0..n)
                .map(|k| {
                    let v = [(); 3].map(|_| Vec3::new(f(), f(), f()));
                    (k as u32 * 3, TriAccel::new(v[0], v[1], v[2]))
                })
                .collect();
            let packet = Tri4::new(&tris);
            let (o, d) = (Vec3::new(f(), f(), 3.0), Vec3::new(f() * 0.3, f() * 0.3, -1.0));
            let tmax = if round % 3 == 0 { 3.0 } else { f32::INFINITY };
            for tol in [TOL, TOL.culling(true)] {
                let scalar = tris
                    .iter()
                    .enumerate()
                    .filter_map(|(lane, (_, t))| t.intersect(o, d, tmax, tol).map(|h| (lane, h)))
                    .fold(None, |best: Option<(usize, (f32, f32, f32))>, h| match best {
                        Some(b) if b.1.0 <= h.1.0 => Some(b),
                        _ => Some(h),
                    });
                let simd = packet.intersect(&Ray4::new(o, d), tmax, tol);
                assert_eq!(simd, scalar.map(|(lane, (t, u, v))| (lane, t, u, v)));
                assert_eq!(packet.occludes(&Ray4::new(o, d), tmax, tol), scalar.is_some());
            }
        }
    }

    #[test]
    fn pairs_of_packets_agree_with_two_packet_tests_bit_for_bit() {
        let mut f = uniform(11);
        let mut hits = 0;
        for round in 0..2000 {
            let mut packet = |n: usize| {
                let tris: Vec<(u32, TriAccel)> = (0..n)
                    .map(|k| {
                        let v = [(); 3].map(|_| Vec3::new(f(), f(), f()));
                        (k as u32, TriAccel::new(v[0], v[1], v[2]))
                    })
                    .collect();
                Tri4::new(&tris)
            };
            let (a, b) = (packet(4), packet(round % 4 + 1));
            let (o, d) = (Vec3::new(f(), f(), 3.0), Vec3::new(f() * 0.3, f() * 0.3, -1.0));
            let tmax = if round % 3 == 0 { 3.0 } else { f32::INFINITY };
            for tol in [TOL, TOL.culling(true)] {
                let r4 = Ray4::new(o, d);
                let (ma, ta, ua, va) = a.hits(&r4, tmax, tol);
                let (mb, tb, ub, vb) = b.hits(&r4, tmax, tol);
                let mask = ma | (mb << 4);
                hits += mask.count_ones();
                let join = |x: Vec4, y: Vec4| [x.to_array(), y.to_array()].concat();
                let want = [join(ta, tb), join(ua, ub), join(va, vb)];
                let check = |(m, t, u, v): (u32, [f32; 8], [f32; 8], [f32; 8])| {
                    assert_eq!(m, mask, "round {round}");
                    for (lane, got) in [t, u, v].iter().enumerate() {
                        for i in (0..8).filter(|i| mask & (1 << i) != 0) {
                            assert_eq!(got[i].to_bits(), want[lane][i].to_bits(), "round {round}");
                        }
                    }
                };
                let (m, t, u, v) = a.hits_pair::<F8>(&b, &Ray8::new(o, d), tmax, tol);
                check((m, t.to_array(), u.to_array(), v.to_array()));
                #[cfg(target_arch = "x86_64")]
                if std::arch::is_x86_feature_detected!("avx2") {
                    use crate::accel::lanes::{Avx8, Lanes};
                    let (m, t, u, v) = a.hits_pair::<Avx8>(&b, &Ray8::new(o, d), tmax, tol);
                    check((m, t.to_array(), u.to_array(), v.to_array()));
                }
            }
        }
        assert!(hits > 200, "{hits} lanes hit");
    }
}
