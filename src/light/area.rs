//! Square area lights: `Lights.AreaLight` with `Position`, `Normal`, `Size` (edge of the square)
//! and `Radiance`. One point of the square is sampled per shading point and camera sample
//! (uniformly by area, stratified by the sampler); it contributes as a point light of intensity
//! `L * A * |n_l . w_i|` (two-sided, as the course's references show), which is the radiance
//! over the density of the direction: `pdf = d^2 / (A |n_l . w_i|)`.
//!
//! That is how the course samples them, and its references were made so. glint's own estimators
//! (the path tracer with multiple importance sampling) draw the direction uniformly over the
//! solid angle the square subtends instead ([`AreaLight::sample_li_seen`]), by the
//! area-preserving map of the spherical rectangle of Ureña, Fajardo and King ("An
//! Area-Preserving Parametrization for Spherical Rectangles", EGSR 2013): the density is then
//! `1 / S` for the square's solid angle `S`, and a sample's weight `L S`, which no longer grows
//! as `1 / d^2` where a surface comes close to the light (veach-ajar's wall beside its light).
//! Where the square subtends less than [`MIN_SOLID_ANGLE`] (or the point is in its plane), its
//! distance varies little over it, and area sampling does nearly as well for less (the
//! parametrization costs two dozen square roots, divisions and trigonometric functions, and
//! its angles' sum loses precision in `f32` as the solid angle shrinks): there it samples by
//! area, and [`AreaLight::pdf_li_seen`] says the same.

use super::lanes::LightSamples;
use super::{LightSample, LightSampling, towards, towards8};
use crate::geometry::packet::{F8, LANES, V8, lanes};
use crate::sampling::acos::{acos4, acos8};
use glam::{Vec2, Vec3, Vec4};
use std::f32::consts::TAU;

/// Squares that subtend less than this (steradians) are sampled by area, even by
/// [`AreaLight::sample_li_seen`] (see the module doc). On veach-ajar's path-traced camera at 2
/// spp (four seeds, against its 32-spp render) the MSE was 563 by area, 393 with a threshold of
/// 0.01 sr, 402 with 0.3 and 451 with 1, where each sample's time fell as more of them were
/// drawn by area: 0.3 keeps nearly all of the gain for less of the cost.
pub const MIN_SOLID_ANGLE: f32 = 0.3;

/// The square as seen from a point: its spherical rectangle in the frame of the square's edges
/// (`x`, `y`) and the normal turned away from the point (`z`), the point at the origin.
struct Seen {
    x: Vec3,
    y: Vec3,
    z: Vec3,
    /// The square's corner coordinates (`x0 < x1`, `y0 < y1`) and its plane's `z0 < 0`.
    x0: f32,
    x1: f32,
    y0: f32,
    y1: f32,
    z0: f32,
    /// The z components of the normals of the first and third edges' planes, and the constant
    /// of the parametrization.
    b0: f32,
    b1: f32,
    k: f32,
    /// The solid angle.
    solid_angle: f32,
}

/// A square emitter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AreaLight {
    pub position: Vec3,
    /// Unit normal.
    pub normal: Vec3,
    /// Unit edge directions spanning the square.
    pub u: Vec3,
    pub v: Vec3,
    pub size: f32,
    pub radiance: Vec3,
}

impl AreaLight {
    /// `None` when the normal is zero.
    pub fn new(position: Vec3, normal: Vec3, size: f32, radiance: Vec3) -> Option<AreaLight> {
        let normal = normal.try_normalize()?;
        let (u, v) = normal.any_orthonormal_pair();
        Some(AreaLight { position, normal, u, v, size, radiance })
    }

    /// The point of the square at `s` in `[0, 1)^2`.
    #[inline]
    pub fn point(&self, s: Vec2) -> Vec3 {
        self.position + self.u * ((s.x - 0.5) * self.size) + self.v * ((s.y - 0.5) * self.size)
    }

    pub fn area(&self) -> f32 {
        self.size * self.size
    }

    /// The square coordinates of a point of the square (the inverse of [`AreaLight::point`]).
    #[cfg(test)]
    fn point_coords(&self, p: Vec3) -> Vec2 {
        let q = p - self.position;
        Vec2::new(q.dot(self.u), q.dot(self.v)) / self.size + 0.5
    }

    /// The spherical rectangle of the square seen from `from`; `None` where it subtends less
    /// than [`MIN_SOLID_ANGLE`].
    #[inline]
    fn seen(&self, from: Vec3) -> Option<Seen> {
        let half = 0.5 * self.size;
        let d = self.position - (self.u + self.v) * half - from;
        let (x, y) = (self.u, self.v);
        let mut z = x.cross(y);
        let (x0, y0) = (d.dot(x), d.dot(y));
        let mut z0 = d.dot(z);
        if z0 > 0.0 {
            (z0, z) = (-z0, -z);
        }
        let (x1, y1) = (x0 + self.size, y0 + self.size);
        // The planes through the point and each edge have the unit normals n0 = (0, z0, -y0),
        // n1 = (-z0, 0, x1), n2 = (0, -z0, y1) and n3 = (z0, 0, -x0), each over its length;
        // with c = (y0, x1, y1, x0) over those lengths, the cosines of the interior angles at
        // the corners, -n0.n1, -n1.n2, -n2.n3 and -n3.n0, are c0 c1, -c1 c2, c2 c3, -c3 c0.
        let e = Vec4::new(y0, x1, y1, x0);
        let c = e / (e * e + z0 * z0).sqrt();
        let cos = c * Vec4::new(c.y, c.z, c.w, c.x) * Vec4::new(1.0, -1.0, 1.0, -1.0);
        let [g0, g1, g2, g3] = acos4(cos).to_array();
        // The solid angle is their sum less 2 pi.
        let k = TAU - g2 - g3;
        let solid_angle = g0 + g1 - k;
        (solid_angle >= MIN_SOLID_ANGLE && solid_angle.is_finite()).then_some(Seen {
            x,
            y,
            z,
            x0,
            x1,
            y0,
            y1,
            z0,
            b0: -c.x,
            b1: c.z,
            k,
            solid_angle,
        })
    }

    /// A direction towards the square drawn uniformly over the solid angle it subtends at
    /// `from` (see the module doc; by area where it subtends little).
    #[inline]
    pub fn sample_li_seen(&self, from: Vec3, u: Vec2) -> Option<LightSample> {
        let Some(r) = self.seen(from) else { return self.sample_li(from, u) };
        // The x of the point, by the share u.x of the solid angle left of it.
        let au = u.x * r.solid_angle + r.k;
        let (sin, cos) = au.sin_cos();
        let fu = (cos * r.b0 - r.b1) / sin;
        // The paper's cu = sign(fu) / sqrt(fu^2 + b0^2) and xu = -cu z0 / sqrt(1 - cu^2), in one
        // square root: xu = -sign(fu) z0 / sqrt(fu^2 + b0^2 - 1) (its infinities, where cu is
        // +-1, clamped to the square's edges as the paper's are).
        let xu = ((-r.z0).copysign(fu) / (fu * fu + r.b0 * r.b0 - 1.0).max(0.0).sqrt()).clamp(r.x0, r.x1);
        // Then y, uniform in the cosine of its angle along that column.
        let d = (xu * xu + r.z0 * r.z0).sqrt();
        let h0 = r.y0 / (d * d + r.y0 * r.y0).sqrt();
        let h1 = r.y1 / (d * d + r.y1 * r.y1).sqrt();
        let hv = h0 + u.y * (h1 - h0);
        let hv2 = hv * hv;
        let yv = if hv2 < 1.0 - 1e-6 { (hv * d) / (1.0 - hv2).sqrt() } else { r.y1 };
        // The point relative to `from`, in the world.
        let (wi, dist, _) = towards(Vec3::ZERO, r.x * xu + r.y * yv.clamp(r.y0, r.y1) + r.z * r.z0)?;
        let pdf = 1.0 / r.solid_angle;
        Some(LightSample { wi, dist, weight: self.radiance * r.solid_angle, pdf, delta: false })
    }

    /// [`AreaLight::sample_li_seen`] from each lane `i` of `mask` at `from[i]`, drawn with
    /// `u[i]`: the spherical rectangle of all lanes at once, each lane bit for bit its own
    /// sample (the same operations in the same order; the C library's sine and cosine lane by
    /// lane). Lanes to which the square subtends too little are sampled by area, one by one.
    #[inline(always)]
    pub fn sample_li_seen_lanes(&self, mask: u32, from: &[Vec3; LANES], u: &[Vec2; LANES]) -> LightSamples {
        let k = F8::splat;
        let half = 0.5 * self.size;
        let corner = V8::splat(self.position - (self.u + self.v) * half);
        let d = corner.sub(&V8::from_lanes(from));
        let (x, y) = (V8::splat(self.u), V8::splat(self.v));
        let z = V8::splat(self.u.cross(self.v));
        let (x0, y0, z0) = (d.dot(&x), d.dot(&y), d.dot(&z));
        // The normal turned away from the point: z0 < 0.
        let flip = z0.gt(F8::ZERO);
        let z0 = F8::select(flip, -z0, z0);
        let z = V8(z.0.map(|c| F8::select(flip, -c, c)));
        let (x1, y1) = (x0 + k(self.size), y0 + k(self.size));
        let zz = z0 * z0;
        let c = |e: F8| e / (e * e + zz).sqrt();
        let (c0, c1, c2, c3) = (c(y0), c(x1), c(y1), c(x0));
        let (g0, g1) = (acos8(c0 * c1 * k(1.0)), acos8(c1 * c2 * k(-1.0)));
        let (g2, g3) = (acos8(c2 * c3 * k(1.0)), acos8(c3 * c0 * k(-1.0)));
        let kk = k(TAU) - g2 - g3;
        let solid_angle = g0 + g1 - kk;
        let inf = k(f32::INFINITY);
        let seen = mask & (solid_angle.ge(k(MIN_SOLID_ANGLE)) & solid_angle.abs().lt(inf)).bits();
        let (ux, uy) = (F8::from_array(u.map(|u| u.x)), F8::from_array(u.map(|u| u.y)));
        let au = (ux * solid_angle + kk).to_array();
        let (mut sin, mut cos) = ([1.0; LANES], [0.0; LANES]);
        for i in lanes(seen) {
            (sin[i], cos[i]) = au[i].sin_cos();
        }
        let (sin, cos) = (F8::from_array(sin), F8::from_array(cos));
        let (b0, b1) = (-c0, c2);
        let fu = (cos * b0 - b1) / sin;
        let xu = clamp8(copysign8(-z0, fu) / (fu * fu + b0 * b0 - k(1.0)).max(F8::ZERO).sqrt(), x0, x1);
        let dd = (xu * xu + zz).sqrt();
        let h0 = y0 / (dd * dd + y0 * y0).sqrt();
        let h1 = y1 / (dd * dd + y1 * y1).sqrt();
        let hv = h0 + uy * (h1 - h0);
        let hv2 = hv * hv;
        let yv = F8::select(hv2.lt(k(1.0 - 1e-6)), (hv * dd) / (k(1.0) - hv2).sqrt(), y1);
        let yv = clamp8(yv, y0, y1);
        let t = x.scale(xu).add(&y.scale(yv)).add(&z.scale(z0));
        let (wi, dist, _, finite) = towards8(&V8::splat(Vec3::ZERO), &t);
        let got = seen & finite.bits();
        let pdf = k(1.0) / solid_angle;
        let (wi, dist, pdf, sa) = (wi.to_lanes(), dist.to_array(), pdf.to_array(), solid_angle.to_array());
        let mut out = LightSamples::NONE;
        for i in lanes(got) {
            let s = LightSample { wi: wi[i], dist: dist[i], weight: self.radiance * sa[i], pdf: pdf[i], delta: false };
            out.set(i, s);
        }
        for i in lanes(mask & !seen) {
            if let Some(s) = self.sample_li(from[i], u[i]) {
                out.set(i, s);
            }
        }
        out
    }

    /// The density of a sample drawn as `how` says ([`AreaLight::sample_li`] or
    /// [`AreaLight::sample_li_seen`]) being the unit direction `wi` from `from`.
    #[inline]
    pub fn pdf_li_with(&self, from: Vec3, wi: Vec3, how: LightSampling) -> f32 {
        match how {
            LightSampling::Area => self.pdf_li(from, wi),
            LightSampling::Seen => self.pdf_li_seen(from, wi),
        }
    }

    /// The density of [`AreaLight::sample_li_seen`] drawing the unit direction `wi` from
    /// `from`: zero for directions that miss the square.
    pub fn pdf_li_seen(&self, from: Vec3, wi: Vec3) -> f32 {
        let Some(t) = self.crossing(from, wi) else { return 0.0 };
        match self.seen(from) {
            Some(r) => 1.0 / r.solid_angle,
            None => self.area_pdf(t, wi),
        }
    }

    /// A uniformly drawn point of the square seen from `from` (see the module doc).
    #[inline(always)]
    pub fn sample_li(&self, from: Vec3, u: Vec2) -> Option<LightSample> {
        let (wi, dist, d2) = towards(from, self.point(u))?;
        let weight = self.contribution(wi, d2);
        let pdf = d2 / (self.area() * self.normal.dot(wi).abs());
        Some(LightSample { wi, dist, weight, pdf, delta: false })
    }

    /// The density of [`AreaLight::sample_li`] drawing the unit direction `wi` from `from`: zero
    /// for directions that miss the square.
    pub fn pdf_li(&self, from: Vec3, wi: Vec3) -> f32 {
        match self.crossing(from, wi) {
            Some(t) => self.area_pdf(t, wi),
            None => 0.0,
        }
    }

    /// The density per unit solid angle of a point drawn uniformly from the square, seen along
    /// the unit direction `wi` at distance `t`.
    #[inline]
    fn area_pdf(&self, t: f32, wi: Vec3) -> f32 {
        t * t / (self.area() * self.normal.dot(wi).abs())
    }

    /// Where the ray from `o` along `d` (of any length: `t` is in its units) crosses the square,
    /// from either side; `None` where it misses it or runs in its plane.
    #[inline]
    pub fn crossing(&self, o: Vec3, d: Vec3) -> Option<f32> {
        let cos = self.normal.dot(d);
        if cos == 0.0 {
            return None;
        }
        let t = (self.position - o).dot(self.normal) / cos;
        if !(t > 0.0 && t.is_finite()) {
            return None;
        }
        let q = o + d * t - self.position;
        let half = 0.5 * self.size;
        if q.dot(self.u).abs() > half || q.dot(self.v).abs() > half {
            return None;
        }
        Some(t)
    }

    /// The irradiance-like factor the course uses for one sample at `light_point` seen from
    /// `p`: `L * A * |n_l . w_i| / d^2`, with `w_i` the unit direction from `p` to the light.
    #[inline]
    pub fn contribution(&self, wi: Vec3, d2: f32) -> Vec3 {
        self.radiance * (self.area() * self.normal.dot(wi).abs() / d2)
    }
}

/// `f32::clamp` of each lane (NaN stays NaN, as it does there).
#[inline(always)]
fn clamp8(v: F8, lo: F8, hi: F8) -> F8 {
    let v = F8::select(v.lt(lo), lo, v);
    F8::select(v.gt(hi), hi, v)
}

/// `f32::copysign` of each lane: the size of `v`, the sign of `sign`.
#[inline(always)]
fn copysign8(v: F8, sign: F8) -> F8 {
    F8(v.0.copysign(sign.0), v.1.copysign(sign.1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::warp::tests::Lcg;

    /// Irradiance at distance h below the centre of a square of edge a and radiance L, facing
    /// it (four corner rectangles of the classic form factor): E = 4 L s atan(s), with
    /// s = x / sqrt(1 + x^2) and x = a / (2 h), estimated with stratified samples `u` of the
    /// light by `sample(light, u)`: the direction towards it and its weight.
    fn estimates_the_closed_form_irradiance(sample: impl Fn(&AreaLight, Vec2) -> (Vec3, Vec3)) {
        let (a, h, l) = (2.0f32, 1.5f32, 10.0f32);
        let light = AreaLight::new(Vec3::new(0.0, h, 0.0), -Vec3::Y, a, Vec3::splat(l)).unwrap();
        let n = 400;
        let mut e = 0.0f64;
        for i in 0..n {
            for j in 0..n {
                let (wi, weight) = sample(&light, Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32));
                // Receiver normal +y: cosine at the receiver times the sample's weight.
                e += (wi.y * weight.x) as f64;
            }
        }
        e /= (n * n) as f64;
        let x = (a / (2.0 * h)) as f64;
        let s = x / (1.0 + x * x).sqrt();
        let closed = 4.0 * l as f64 * s * s.atan();
        assert!((e - closed).abs() / closed < 1e-3, "{e} vs {closed}");
    }

    #[test]
    fn irradiance_under_a_square_light_matches_the_closed_form() {
        estimates_the_closed_form_irradiance(|light, u| {
            let to = light.point(u);
            let d2 = to.length_squared();
            let wi = to / d2.sqrt();
            (wi, light.contribution(wi, d2))
        });
    }

    #[test]
    fn seen_samples_estimate_the_irradiance_of_the_closed_form() {
        estimates_the_closed_form_irradiance(|light, u| {
            let ls = light.sample_li_seen(Vec3::ZERO, u).unwrap();
            (ls.wi, ls.weight)
        });
    }

    /// The solid angle of the part of `light` with square coordinates in `[a, b]` (each in [0,
    /// 1]^2) seen from `from`: the integral of `|cos_l| / d^2` over it, by the midpoint rule.
    fn solid_angle(light: &AreaLight, from: Vec3, a: Vec2, b: Vec2) -> f64 {
        let n = 400;
        let cell = (b - a) / n as f32;
        let mut sum = 0.0f64;
        for i in 0..n {
            for j in 0..n {
                let s = a + cell * Vec2::new(i as f32 + 0.5, j as f32 + 0.5);
                let to = light.point(s) - from;
                let d2 = to.length_squared();
                sum += (light.normal.dot(to).abs() / (d2 * d2.sqrt())) as f64;
            }
        }
        sum * (cell.x * cell.y * light.area()) as f64
    }

    /// A 3 x 3 light like veach-ajar's, tilted, and points near it, beside it, behind it and far.
    fn seen_cases() -> (AreaLight, [Vec3; 5]) {
        let light = AreaLight::new(Vec3::new(-4.4, 1.5, -4.4), Vec3::new(0.0, -1.0, 1.0), 3.0, Vec3::splat(1000.0));
        let points = [
            Vec3::new(-4.0, 0.9, -3.8),
            Vec3::new(-2.0, 0.0, -3.0),
            Vec3::new(-6.5, 1.2, -4.6),
            Vec3::new(-4.4, 2.5, -5.4),
            Vec3::new(3.0, 0.5, 2.0),
        ];
        (light.unwrap(), points)
    }

    #[test]
    fn the_seen_density_is_one_over_the_solid_angle() {
        let (light, points) = seen_cases();
        let mut seen = 0;
        for from in points {
            let omega = solid_angle(&light, from, Vec2::ZERO, Vec2::ONE);
            let wi = (light.position - from).normalize();
            let pdf = light.pdf_li_seen(from, wi) as f64;
            if omega >= MIN_SOLID_ANGLE as f64 * 1.01 {
                assert!((pdf * omega - 1.0).abs() < 2e-3, "from {from}: pdf {pdf}, solid angle {omega}");
            } else {
                assert_eq!(pdf as f32, light.pdf_li(from, wi), "from {from}: far, by area");
            }
            seen += (omega >= MIN_SOLID_ANGLE as f64 * 1.01) as u32;
            // Directions that miss the square have no density.
            assert_eq!(light.pdf_li_seen(from, -wi), 0.0);
        }
        // Both ways are tested: by solid angle near the light, by area far from it.
        assert!((3..5).contains(&seen), "{seen} points sampled by solid angle");
    }

    #[test]
    fn seen_samples_are_uniform_over_the_solid_angle() {
        // The share of samples in each quadrant of the square is its share of the solid angle
        // (chi-square over the four quadrants, 3 degrees of freedom: 16.3 at p = 0.001), each
        // sample's direction lands on the square, and its density is the one pdf_li_seen gives.
        let (light, points) = seen_cases();
        let mut rng = Lcg(7);
        let mut tested = 0;
        for from in &points {
            let total = solid_angle(&light, *from, Vec2::ZERO, Vec2::ONE);
            if total < MIN_SOLID_ANGLE as f64 * 1.01 {
                continue;
            }
            tested += 1;
            let n = 40_000;
            let mut counts = [0u32; 4];
            for _ in 0..n {
                let ls = light.sample_li_seen(*from, rng.next_2d()).expect("a sample");
                let t = light.crossing(*from, ls.wi).expect("the direction crosses the square");
                assert!((t - ls.dist).abs() < 1e-3 * ls.dist, "from {from}: {t} vs {}", ls.dist);
                assert_eq!(ls.pdf, light.pdf_li_seen(*from, ls.wi));
                let q = light.point_coords(*from + ls.wi * ls.dist);
                counts[(q.x >= 0.5) as usize + 2 * (q.y >= 0.5) as usize] += 1;
            }
            let mut chi2 = 0.0;
            for (k, &c) in counts.iter().enumerate() {
                let a = Vec2::new(0.5 * (k % 2) as f32, 0.5 * (k / 2) as f32);
                let expected = n as f64 * solid_angle(&light, *from, a, a + 0.5) / total;
                chi2 += (c as f64 - expected).powi(2) / expected;
            }
            assert!(chi2 < 16.3, "from {from}: chi-square {chi2}, counts {counts:?}");
        }
        assert!(tested >= 3, "{tested} points near enough to sample by solid angle");
    }

    #[test]
    fn light_points_cover_the_square_in_its_plane() {
        let light = AreaLight::new(Vec3::new(1.0, 2.0, 3.0), Vec3::new(0.0, 0.0, 2.0), 3.0, Vec3::ONE).unwrap();
        for s in [Vec2::ZERO, Vec2::new(0.999, 0.999), Vec2::new(0.5, 0.1)] {
            let p = light.point(s) - light.position;
            assert!(p.dot(light.normal).abs() < 1e-6);
            assert!(p.x.abs() <= 1.5 + 1e-5 && p.y.abs() <= 1.5 + 1e-5);
        }
        assert!(AreaLight::new(Vec3::ZERO, Vec3::ZERO, 1.0, Vec3::ONE).is_none());
    }

    #[test]
    fn seen_samples_of_eight_lanes_are_each_lanes_own_bit_for_bit() {
        let (light, points) = seen_cases();
        let mut rng = Lcg(11);
        let (mut seen, mut by_area) = (0, 0);
        for k in 0..3000 {
            let from: [Vec3; LANES] = std::array::from_fn(|i| {
                let (a, b) = (rng.next_2d(), rng.next_2d());
                match (k + i) % 5 {
                    // The test points, points near the square and far, and one in its plane.
                    0 => points[(k + i) % points.len()],
                    1 => light.position + (Vec3::new(a.x, a.y, b.x) - 0.5) * 2.0,
                    2 => Vec3::new(a.x, a.y, b.x) * 20.0 - 10.0,
                    3 => light.point(a),
                    _ => light.position + light.normal * (0.01 + b.y) + light.u * (a.x - 0.5) * 4.0,
                }
            });
            let u: [Vec2; LANES] = std::array::from_fn(|i| match (k + i) % 6 {
                0 => Vec2::ZERO,
                1 => Vec2::splat(1.0 - f32::EPSILON),
                _ => rng.next_2d(),
            });
            let mask = if k % 3 == 0 { 0b0110_1011 } else { 0xff };
            let got = light.sample_li_seen_lanes(mask, &from, &u);
            for i in 0..LANES {
                let alone = (mask >> i & 1 == 1).then(|| light.sample_li_seen(from[i], u[i])).flatten();
                assert_eq!(
                    LightSample::bits(got.get(i)),
                    LightSample::bits(alone),
                    "case {k}, lane {i}, from {}",
                    from[i]
                );
                if mask >> i & 1 == 1 {
                    match light.seen(from[i]) {
                        Some(_) => seen += 1,
                        None => by_area += 1,
                    }
                }
            }
        }
        // Both ways of sampling are met.
        assert!(seen > 5000 && by_area > 2000, "{seen} by solid angle, {by_area} by area");
    }
}
