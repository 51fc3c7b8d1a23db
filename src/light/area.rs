//! Square area lights: `Lights.AreaLight` with `Position`, `Normal`, `Size` (edge of the square)
//! and `Radiance`. One point of the square is sampled per shading point and camera sample
//! (uniformly by area, stratified by the sampler); it contributes as a point light of intensity
//! `L * A * |n_l . w_i|` (two-sided, as the course's references show), which is the radiance
//! over the density of the direction: `pdf = d^2 / (A |n_l . w_i|)`.

use super::{LightSample, towards};
use glam::{Vec2, Vec3};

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
            Some(t) => t * t / (self.area() * self.normal.dot(wi).abs()),
            None => 0.0,
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn irradiance_under_a_square_light_matches_the_closed_form() {
        // Irradiance at distance h below the centre of a square of edge a and radiance L, facing
        // it (four corner rectangles of the classic form factor): E = 4 L s atan(s), with
        // s = x / sqrt(1 + x^2) and x = a / (2 h). Estimate it with stratified light samples.
        let (a, h, l) = (2.0f32, 1.5f32, 10.0f32);
        let light = AreaLight::new(Vec3::new(0.0, h, 0.0), -Vec3::Y, a, Vec3::splat(l)).unwrap();
        let n = 400;
        let mut e = 0.0f64;
        for i in 0..n {
            for j in 0..n {
                let s = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                let to = light.point(s);
                let d2 = to.length_squared();
                let wi = to / d2.sqrt();
                // Receiver normal +y: cosine at the receiver times the light's contribution.
                e += (wi.y * light.contribution(wi, d2).x) as f64;
            }
        }
        e /= (n * n) as f64;
        let x = (a / (2.0 * h)) as f64;
        let s = x / (1.0 + x * x).sqrt();
        let closed = 4.0 * l as f64 * s * s.atan();
        assert!((e - closed).abs() / closed < 1e-3, "{e} vs {closed}");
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
}
