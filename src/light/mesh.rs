//! Emissive meshes: `Objects.LightMesh`, an ordinary mesh (`Material`, `Faces`, `Transformations`,
//! instancing by nothing else) plus `Radiance` (r g b), emitted equally in all directions from the
//! front of each face (the side its counter-clockwise vertex order faces; FORMAT-HW4-6 Q13: the
//! course's renders are one-sided).
//!
//! Rays that hit the mesh see `Radiance` (through its material's [`crate::material::Emitter`]);
//! integrators sample it as a light: a triangle chosen with probability proportional to its area,
//! a point uniform in it, so the density of a point is `1 / A` over the whole mesh and that of its
//! direction `d^2 / (A |n_l . w_i|)`. One sample contributes `L cos_l A / d^2`, which on the
//! course's cornellbox_jaroslav_diffuse_area agrees with the reference to 0.1% (FORMAT 3.3).
//!
//! The course's estimators sample so, as FORMAT-HW4-6 3.3 describes. glint's own, the path
//! tracer with multiple importance sampling, sample a small mesh (at most [`FACING_LIMIT`]
//! triangles, such as the course's light boxes) over the triangles that face the shading point
//! ([`MeshLight::sample_li_facing`], [`MeshLight::pdf_hit_facing`]): `A` is then the area of those,
//! which a plane test per triangle finds (every point of a flat triangle faces a point or none
//! does). The course Cornell box's light is an open box of five faces (the bottom, 0.25, and four
//! sides of 0.06): a point below it sees the bottom and at most two sides, a point of the ceiling
//! beside it one side, so by area over the whole mesh a quarter to nine tenths of its samples
//! came from faces turned away and brought nothing. Larger meshes keep the whole-mesh
//! distribution, whose triangle is found by binary search instead of a pass over every triangle.

use super::lanes::LightSamples;
use super::{LightSample, SHADOW_REACH, towards, towards8};
use crate::accel::aabb::Aabb;
use crate::geometry::packet::{F8, LANES, V8, lanes};
use glam::{Vec2, Vec3, Vec4};

/// Meshes of up to this many triangles are sampled over the triangles facing the shading point
/// (a pass over every triangle per sample); larger ones over all of their area.
pub const FACING_LIMIT: usize = 32;

/// A mesh that emits, in world space.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshLight {
    /// The triangles' corners `a`, edges `b - a` and `c - a`, and unit front normals.
    corners: Vec<Vec3>,
    edges: Vec<[Vec3; 2]>,
    normals: Vec<Vec3>,
    /// Cumulative areas: `cdf[i]` is the area of triangles `0..=i`.
    cdf: Vec<f32>,
    /// Each triangle's area and `n . a` (a point `x` is in front of the triangle's plane when
    /// `n . x > n . a`), for sampling the triangles that face a point.
    areas: Vec<f32>,
    planes: Vec<f32>,
    /// The plane tests of a small mesh, four triangles at a time (`None` for a large one).
    facing: Option<Box<FacingPlanes>>,
    pub area: f32,
    pub radiance: Vec3,
}

/// The normals and plane offsets of up to [`FACING_LIMIT`] triangles as four-wide columns, for
/// finding the triangles that face a point four plane tests at a time; the columns past the
/// last triangle test against an infinite offset, which nothing is in front of.
#[derive(Debug, Clone, PartialEq)]
struct FacingPlanes {
    x: [Vec4; FACING_LIMIT / 4],
    y: [Vec4; FACING_LIMIT / 4],
    z: [Vec4; FACING_LIMIT / 4],
    offset: [Vec4; FACING_LIMIT / 4],
    /// The columns that hold triangles.
    columns: usize,
}

impl FacingPlanes {
    fn new(normals: &[Vec3], planes: &[f32]) -> Option<Box<FacingPlanes>> {
        if normals.len() > FACING_LIMIT {
            return None;
        }
        let mut f = Box::new(FacingPlanes {
            x: [Vec4::ZERO; FACING_LIMIT / 4],
            y: [Vec4::ZERO; FACING_LIMIT / 4],
            z: [Vec4::ZERO; FACING_LIMIT / 4],
            offset: [Vec4::INFINITY; FACING_LIMIT / 4],
            columns: normals.len().div_ceil(4),
        });
        for (i, (n, &d)) in normals.iter().zip(planes).enumerate() {
            let (c, k) = (i / 4, i % 4);
            (f.x[c][k], f.y[c][k], f.z[c][k], f.offset[c][k]) = (n.x, n.y, n.z, d);
        }
        Some(f)
    }

    /// Bit `i` set where triangle `i` faces `from` (`from` strictly in front of its plane): the
    /// test [`MeshLight::faces`] makes, with the same operations in the same order.
    #[inline(always)]
    fn mask(&self, from: Vec3) -> u32 {
        let (fx, fy, fz) = (Vec4::splat(from.x), Vec4::splat(from.y), Vec4::splat(from.z));
        let mut mask = 0;
        for c in 0..self.columns {
            let dot = self.x[c] * fx + self.y[c] * fy + self.z[c] * fz;
            mask |= dot.cmpgt(self.offset[c]).bitmask() << (4 * c);
        }
        mask
    }
}

impl MeshLight {
    /// From world-space triangles `[a, b, c]` with the unit normals of their emitting side;
    /// triangles of zero or non-finite area are left out. `None` when nothing is left.
    pub fn new(triangles: impl IntoIterator<Item = ([Vec3; 3], Vec3)>, radiance: Vec3) -> Option<MeshLight> {
        let mut light = MeshLight {
            corners: Vec::new(),
            edges: Vec::new(),
            normals: Vec::new(),
            cdf: Vec::new(),
            areas: Vec::new(),
            planes: Vec::new(),
            facing: None,
            area: 0.0,
            radiance,
        };
        let mut total = 0.0f64;
        for ([a, b, c], n) in triangles {
            let area = 0.5 * (b - a).cross(c - a).length();
            if !(area > 0.0 && area.is_finite() && n.is_finite()) {
                continue;
            }
            total += area as f64;
            light.corners.push(a);
            light.edges.push([b - a, c - a]);
            light.normals.push(n);
            light.cdf.push(total as f32);
            light.areas.push(area);
            light.planes.push(n.dot(a));
        }
        light.area = total as f32;
        light.facing = FacingPlanes::new(&light.normals, &light.planes);
        (light.area > 0.0).then_some(light)
    }

    pub fn triangle_count(&self) -> usize {
        self.corners.len()
    }

    /// The box around the mesh's triangles.
    pub fn bounds(&self) -> Aabb {
        self.corners.iter().zip(&self.edges).fold(Aabb::EMPTY, |b, (&a, &[e1, e2])| b.grow(a).grow(a + e1).grow(a + e2))
    }

    /// A point of the mesh drawn with `u`: the triangle by `u.x` (reused, rescaled, inside it),
    /// the point uniform in it. Returns the point and its unit normal.
    #[inline]
    pub fn point(&self, u: Vec2) -> (Vec3, Vec3) {
        let target = u.x * self.area;
        let i = self.cdf.partition_point(|&c| c <= target).min(self.cdf.len() - 1);
        let lo = if i == 0 { 0.0 } else { self.cdf[i - 1] };
        self.point_in(i, target - lo, self.cdf[i] - lo, u.y)
    }

    /// The point of triangle `i` at `x` of its area `width` (the first coordinate, rescaled by
    /// the caller's choice of the triangle) and `uy`.
    #[inline(always)]
    fn point_in(&self, i: usize, x: f32, width: f32, uy: f32) -> (Vec3, Vec3) {
        let ux = if width > 0.0 { (x / width).clamp(0.0, 1.0 - f32::EPSILON) } else { 0.5 };
        // Uniform in the triangle (the square-root warp).
        let r = ux.sqrt();
        let (b1, b2) = (1.0 - r, uy * r);
        let [e1, e2] = self.edges[i];
        (self.corners[i] + e1 * b1 + e2 * b2, self.normals[i])
    }

    /// Whether triangle `i` faces `from` (`from` strictly in front of its plane).
    #[cfg(test)]
    fn faces(&self, i: usize, from: Vec3) -> bool {
        self.normals[i].dot(from) > self.planes[i]
    }

    /// The area that [`MeshLight::sample_li_facing`] draws points from, seen from `from`: that of
    /// the triangles facing it for a small mesh, else the whole mesh's.
    #[inline]
    fn sampled_area(&self, from: Vec3) -> f32 {
        match &self.facing {
            Some(f) => self.area_of(f.mask(from)),
            None => self.area,
        }
    }

    /// The area of the triangles whose bits `mask` sets, summed in the order of the triangles.
    #[inline(always)]
    fn area_of(&self, mut mask: u32) -> f32 {
        let mut total = 0.0f32;
        while mask != 0 {
            total += self.areas[mask.trailing_zeros() as usize];
            mask &= mask - 1;
        }
        total
    }

    /// A point of the triangles facing `from` drawn with `u` (a small mesh, whose plane tests
    /// are `f`), as [`MeshLight::point`] draws from all of them; with the area they have
    /// together. `None` when none faces `from`.
    #[inline]
    fn facing_point(&self, f: &FacingPlanes, from: Vec3, u: Vec2) -> Option<(Vec3, Vec3, f32)> {
        let mask = f.mask(from);
        let total = self.area_of(mask);
        // (Areas are finite and not negative: zero is the only way to have none.)
        if total <= 0.0 {
            return None;
        }
        let target = u.x * total;
        // The last facing triangle whose area starts at or below the target (the first one
        // starts at 0), the areas below each summed in the order `area_of` sums them.
        let (mut rest, mut below) = (mask, 0.0f32);
        let mut chosen = (mask.trailing_zeros() as usize, 0.0f32);
        while rest != 0 {
            let i = rest.trailing_zeros() as usize;
            if below <= target {
                chosen = (i, below);
            } else {
                break;
            }
            below += self.areas[i];
            rest &= rest - 1;
        }
        let (i, below) = chosen;
        let (p, n) = self.point_in(i, target - below, self.areas[i], u.y);
        Some((p, n, total))
    }

    /// A point of the mesh seen from `from`, by area over the whole mesh: `None` when it is the
    /// point itself or faces away.
    #[inline]
    pub fn sample_li(&self, from: Vec3, u: Vec2) -> Option<LightSample> {
        let (p, n) = self.point(u);
        self.sample_at(from, p, n, self.area)
    }

    /// A point of the mesh seen from `from`, by area over the triangles that face `from` for a
    /// small mesh (see the module doc), else as [`MeshLight::sample_li`].
    #[inline]
    pub fn sample_li_facing(&self, from: Vec3, u: Vec2) -> Option<LightSample> {
        let Some(f) = &self.facing else { return self.sample_li(from, u) };
        let (p, n, area) = self.facing_point(f, from, u)?;
        self.sample_at(from, p, n, area)
    }

    /// The sample of the point `p` (normal `n`) drawn uniformly from `area` of the mesh.
    #[inline(always)]
    fn sample_at(&self, from: Vec3, p: Vec3, n: Vec3, area: f32) -> Option<LightSample> {
        let (wi, dist, d2) = towards(from, p)?;
        let cos = -n.dot(wi);
        if cos <= 0.0 {
            return None;
        }
        let pdf = d2 / (area * cos);
        Some(LightSample { wi, dist: dist * SHADOW_REACH, weight: self.radiance / pdf, pdf, delta: false })
    }

    /// The density per unit solid angle of [`MeshLight::sample_li`] from `from` drawing the point
    /// `p` of the mesh whose normal is `n` (as the caller found it, by hitting it).
    #[inline]
    pub fn pdf_hit(&self, from: Vec3, p: Vec3, n: Vec3) -> f32 {
        Self::pdf_of_area(from, p, n, self.area)
    }

    /// [`MeshLight::pdf_hit`] for [`MeshLight::sample_li_facing`] (`p` found on the mesh's front,
    /// so on a triangle that faces `from`).
    #[inline]
    pub fn pdf_hit_facing(&self, from: Vec3, p: Vec3, n: Vec3) -> f32 {
        Self::pdf_of_area(from, p, n, self.sampled_area(from))
    }

    /// The density per unit solid angle at `from` of the point `p` (normal `n`) drawn uniformly
    /// from `area`.
    #[inline(always)]
    fn pdf_of_area(from: Vec3, p: Vec3, n: Vec3, area: f32) -> f32 {
        let to = p - from;
        let d2 = to.length_squared();
        let cos = n.dot(to).abs() / d2.sqrt();
        if cos > 0.0 && area > 0.0 { d2 / (area * cos) } else { 0.0 }
    }
}

impl MeshLight {
    /// [`MeshLight::sample_li_facing`] for each lane `i` of `mask`, from `from[i]` with `u[i]`:
    /// for a small mesh the eight lanes at once (the path tracer's packets), each lane's
    /// sample bit for bit its own, by the same operations in the same order, lane-wise.
    /// A lane's triangle is the last facing one whose area starts at or below its target, as
    /// `facing_point` finds it: the areas below only grow, so testing every triangle picks
    /// the one its early exit stops at.
    #[inline(always)]
    pub fn sample_li_facing_lanes(&self, mask: u32, from: &[Vec3; LANES], u: &[Vec2; LANES]) -> LightSamples {
        let mut out = LightSamples::NONE;
        if self.facing.is_none() {
            for i in lanes(mask) {
                if let Some(s) = self.sample_li(from[i], u[i]) {
                    out.set(i, s);
                }
            }
            return out;
        }
        let count = self.triangle_count();
        let f = V8::from_lanes(from);
        let [fx, fy, fz] = f.0;
        // Each triangle's area where it faces the lane, else 0, and their sum (`area_of`: adding
        // 0 for a triangle turned away changes no bit of the sum).
        let mut own = [F8::ZERO; FACING_LIMIT];
        let mut total = F8::ZERO;
        // (Zipped slices of `count`: no bounds checks in the loops, nor in the lanes' lookups of
        // their triangle below, whose index is at most `count - 1`.)
        let (normals, planes, areas) = (&self.normals[..count], &self.planes[..count], &self.areas[..count]);
        let (corners, edges) = (&self.corners[..count], &self.edges[..count]);
        for (own, ((n, &plane), &area)) in own.iter_mut().zip(normals.iter().zip(planes).zip(areas)) {
            let dot = F8::splat(n.x) * fx + F8::splat(n.y) * fy + F8::splat(n.z) * fz;
            *own = F8::select(dot.gt(F8::splat(plane)), F8::splat(area), F8::ZERO);
            total = total + *own;
        }
        let (ux, uy) = (F8::from_array(u.map(|u| u.x)), F8::from_array(u.map(|u| u.y)));
        let target = ux * total;
        let (mut below, mut chosen, mut start) = (F8::ZERO, F8::ZERO, F8::ZERO);
        for (t, own) in own[..count].iter().enumerate() {
            let take = own.gt(F8::ZERO) & below.le(target);
            chosen = F8::select(take, F8::splat(t as f32), chosen);
            start = F8::select(take, below, start);
            below = below + *own;
        }
        let last = count - 1;
        let chosen = chosen.to_array().map(|t| (t as usize).min(last));
        // point_in, lane-wise.
        let width = F8::from_array(chosen.map(|t| areas[t]));
        let x = (target - start) / width;
        let max = F8::splat(1.0 - f32::EPSILON);
        let clamped = F8::select(x.lt(F8::ZERO), F8::ZERO, F8::select(x.gt(max), max, x));
        let ux = F8::select(width.gt(F8::ZERO), clamped, F8::splat(0.5));
        let r = ux.sqrt();
        let (b1, b2) = (F8::splat(1.0) - r, uy * r);
        let corner = V8::from_lanes(&chosen.map(|t| corners[t]));
        let e1 = V8::from_lanes(&chosen.map(|t| edges[t][0]));
        let e2 = V8::from_lanes(&chosen.map(|t| edges[t][1]));
        let p = corner.add(&e1.scale(b1)).add(&e2.scale(b2));
        // sample_at, lane-wise.
        let (wi, dist, d2, finite) = towards8(&f, &p);
        let cos = F8::ZERO - V8::from_lanes(&chosen.map(|t| normals[t])).dot(&wi);
        let pdf = d2 / (total * cos);
        let got = mask & (total.gt(F8::ZERO) & finite & cos.gt(F8::ZERO)).bits();
        out.mask = got;
        (out.wi, out.dist, out.pdf) = (wi.to_lanes(), (dist * F8::splat(SHADOW_REACH)).to_array(), pdf.to_array());
        for i in lanes(got) {
            out.weight[i] = self.radiance / out.pdf[i];
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::warp::tests::Lcg;

    /// A unit square facing down at height 1 (two triangles), radiance 2.
    fn square() -> MeshLight {
        let (a, b, c, d) = (Vec3::new(0., 1., 0.), Vec3::new(1., 1., 0.), Vec3::new(1., 1., 1.), Vec3::new(0., 1., 1.));
        MeshLight::new([([a, b, c], -Vec3::Y), ([a, c, d], -Vec3::Y)], Vec3::splat(2.0)).unwrap()
    }

    #[test]
    fn points_are_uniform_by_area_and_on_the_mesh() {
        // Two triangles of areas 1 and 3: a quarter of the points land in the first.
        let small = ([Vec3::ZERO, Vec3::X * 2.0, Vec3::Y], Vec3::Z);
        let big = ([Vec3::new(10., 0., 0.), Vec3::new(16., 0., 0.), Vec3::new(10., 1., 0.)], Vec3::Z);
        let light = MeshLight::new([small, big], Vec3::ONE).unwrap();
        assert_eq!((light.area, light.triangle_count()), (4.0, 2));
        let mut rng = Lcg(3);
        let n = 40_000;
        let mut first = 0;
        let mut mean_x_small = 0.0;
        for _ in 0..n {
            let (p, normal) = light.point(rng.next_2d());
            assert_eq!((p.z, normal), (0.0, Vec3::Z));
            if p.x < 5.0 {
                first += 1;
                mean_x_small += p.x;
                assert!(p.x >= 0.0 && p.y >= 0.0 && p.x / 2.0 + p.y <= 1.0 + 1e-5);
            }
        }
        let share = first as f32 / n as f32;
        assert!((share - 0.25).abs() < 0.01, "{share}");
        // The centroid of the small triangle is at x = 2/3.
        assert!((mean_x_small / first as f32 - 2.0 / 3.0).abs() < 0.02);
        // Degenerate triangles are left out; nothing left is none.
        assert!(MeshLight::new([([Vec3::ZERO, Vec3::X, Vec3::X * 2.0], Vec3::Z)], Vec3::ONE).is_none());
    }

    #[test]
    fn samples_agree_with_pdf_hit_and_estimate_the_irradiance() {
        // Irradiance at the origin, facing up, under the unit square at height 1 spanning
        // x, z in [0, 1]: the integral of L cos cos / d^2 over the square, by quadrature.
        let light = square();
        let n = 500;
        let mut quad = 0.0f64;
        for i in 0..n {
            for j in 0..n {
                let p = Vec3::new((i as f32 + 0.5) / n as f32, 1.0, (j as f32 + 0.5) / n as f32);
                let d2 = p.length_squared();
                quad += (2.0 / (d2 * d2)) as f64 / (n * n) as f64; // L cos_i cos_l / d^2, cos = 1/d
            }
        }
        let mut rng = Lcg(11);
        let m = 200_000;
        let mut est = 0.0f64;
        for _ in 0..m {
            let s = light.sample_li(Vec3::ZERO, rng.next_2d()).unwrap();
            let p = s.wi * s.dist / SHADOW_REACH;
            assert!((light.pdf_hit(Vec3::ZERO, p, -Vec3::Y) - s.pdf).abs() < 1e-3 * s.pdf);
            est += (s.weight.x * s.wi.y) as f64 / m as f64;
        }
        assert!((est - quad).abs() / quad < 5e-3, "{est} vs {quad}");
        // From above, the light faces away: nothing.
        assert!(light.sample_li(Vec3::new(0.5, 2.0, 0.5), Vec2::splat(0.5)).is_none());
    }

    /// The unit cube [0, 1]^3 emitting outwards from its six faces (12 triangles), radiance 1.
    fn cube() -> MeshLight {
        let mut triangles = Vec::new();
        for axis in 0..3 {
            for side in [0.0f32, 1.0] {
                let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                let corner = |a: f32, b: f32| {
                    let mut p = [0.0f32; 3];
                    (p[axis], p[u], p[v]) = (side, a, b);
                    Vec3::from(p)
                };
                let mut n = Vec3::ZERO;
                n[axis] = if side == 1.0 { 1.0 } else { -1.0 };
                let [p00, p10, p11, p01] = [corner(0., 0.), corner(1., 0.), corner(1., 1.), corner(0., 1.)];
                triangles.push(([p00, p10, p11], n));
                triangles.push(([p00, p11, p01], n));
            }
        }
        MeshLight::new(triangles, Vec3::ONE).unwrap()
    }

    #[test]
    fn small_meshes_are_sampled_over_the_faces_turned_to_the_point() {
        let light = cube();
        assert!(light.facing.is_some() && light.triangle_count() == 12);
        let mut rng = Lcg(5);
        // Seen from beside one face, from over an edge and from off a corner: one, two and three
        // faces of 1 each.
        for (from, faces) in
            [(Vec3::new(0.5, 0.5, 3.0), 1.0), (Vec3::new(0.5, 2.0, 2.5), 2.0), (Vec3::splat(-2.0), 3.0)]
        {
            assert!((light.sampled_area(from) - faces).abs() < 1e-6, "{from}");
            let m = 200_000;
            let (mut facing, mut whole) = (0.0f64, 0.0f64);
            for _ in 0..m {
                // Every sample lands on a face that faces the point, with the density pdf_hit gives.
                let s = light.sample_li_facing(from, rng.next_2d()).expect("a face turned to the point");
                let p = from + s.wi * (s.dist / SHADOW_REACH);
                // The face the point lies on: the plane nearest to it.
                let off_plane = |n: &Vec3| (n.dot(p) - n.max_element().max(0.0)).abs();
                let n = light.normals.iter().copied().min_by(|a, b| off_plane(a).total_cmp(&off_plane(b))).unwrap();
                assert!((light.pdf_hit_facing(from, p, n) - s.pdf).abs() <= 1e-3 * s.pdf);
                facing += (s.weight.x * s.wi.length()) as f64 / m as f64;
                // The same estimate from the whole mesh, by area (the large meshes' way).
                let (q, nq) = light.point(rng.next_2d());
                let (wi, _, d2) = towards(from, q).unwrap();
                let cos = -nq.dot(wi);
                if cos > 0.0 {
                    whole += (cos * light.area / d2) as f64 / m as f64;
                }
            }
            // The radiance-weighted solid angle the cube covers, both ways.
            assert!((facing - whole).abs() < 0.01 * whole, "from {from}: {facing} against {whole}");
        }
        // The plane tests four at a time are the one-at-a-time test, bit for bit, near the planes too.
        let f = light.facing.as_deref().unwrap();
        for k in 0..20_000 {
            let u = rng.next_2d();
            let scale = if k % 2 == 0 { 3.0 } else { 1e-6 };
            let from =
                Vec3::new(u.x * 1.5, u.y * 1.5, rng.next_2d().x * 1.5) * scale - scale * 0.25 + (k % 4 / 2) as f32;
            let mask = f.mask(from);
            for i in 0..light.triangle_count() {
                assert_eq!(mask >> i & 1 == 1, light.faces(i, from), "triangle {i} from {from}");
            }
        }
        // Inside the box no face is turned to the point.
        assert!(light.sample_li_facing(Vec3::splat(0.5), Vec2::splat(0.3)).is_none());
        assert_eq!(light.pdf_hit_facing(Vec3::splat(0.5), Vec3::new(0.5, 0.5, 1.0), Vec3::Z), 0.0);
    }

    /// Eight lanes at once are each lane alone, bit for bit: from all around the cube, near
    /// its planes, inside it (no sample), with numbers at the ends of [0, 1) and lanes left out;
    /// and for a large mesh, which each lane samples by area.
    #[test]
    fn lanes_sample_what_each_lane_samples_alone() {
        let small = cube();
        let big = MeshLight::new(
            (0..40).map(|i| {
                let x = i as f32;
                ([Vec3::new(x, 0.0, 0.0), Vec3::new(x + 1.0, 0.0, 0.0), Vec3::new(x, 1.0 + 0.1 * x, 0.0)], Vec3::Z)
            }),
            Vec3::new(1.0, 2.0, 3.0),
        )
        .unwrap();
        assert!(big.facing.is_none());
        let mut rng = Lcg(11);
        let mut seen = 0;
        for k in 0..4000 {
            let light = if k % 4 == 3 { &big } else { &small };
            let from: [Vec3; LANES] = std::array::from_fn(|i| {
                let (a, b) = (rng.next_2d(), rng.next_2d());
                match (k + i) % 4 {
                    0 => Vec3::new(a.x, a.y, b.x) * 6.0 - 2.5,
                    // On a face's plane and just off it.
                    1 => Vec3::new(a.x, a.y, if b.x < 0.5 { 1.0 } else { 1.0 + 1e-7 }),
                    2 => Vec3::new(a.x, a.y, b.x) * 0.8 + 0.1,
                    _ => Vec3::new(a.x * 40.0, a.y * 3.0, b.x * 4.0 - 1.0),
                }
            });
            let u: [Vec2; LANES] = std::array::from_fn(|i| match (k + i) % 5 {
                0 => Vec2::ZERO,
                1 => Vec2::splat(1.0 - f32::EPSILON),
                _ => rng.next_2d(),
            });
            let mask = if k % 3 == 0 { 0b1101_0110 } else { 0xff };
            let got = light.sample_li_facing_lanes(mask, &from, &u);
            for i in 0..LANES {
                let alone = (mask >> i & 1 == 1).then(|| light.sample_li_facing(from[i], u[i])).flatten();
                assert_eq!(
                    LightSample::bits(got.get(i)),
                    LightSample::bits(alone),
                    "case {k}, lane {i}, from {}",
                    from[i]
                );
                seen += alone.is_some() as u32;
            }
        }
        assert!(seen > 10_000, "{seen} samples");
    }
}
