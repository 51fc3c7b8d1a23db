//! Lights: the closed set of emitters integrators sample, and what rays that reach them see.
//!
//! Every light answers the same three questions:
//! - [`Light::sample_li`]: from a point, a direction towards the light (drawn with a 2D sample
//!   for lights with extent), its distance, and the sample's weight: the radiance arriving
//!   divided by the density it was drawn with (for a point light, `I / d^2`), so that a
//!   single-sample estimate of the light's contribution is `eval(wo, wi) * weight` (`None`
//!   when nothing arrives: the point is on the light, or outside a spot light's cone);
//! - [`Light::pdf_li`]: that density per unit solid angle for a direction the caller chose
//!   (zero for lights no ray can hit: points, spots, directions), for multiple importance sampling;
//! - [`Light::le`]: the radiance a ray sees when it reaches the light itself (zero for points and
//!   for the course's square area lights, which are not geometry; emissive objects are seen
//!   through their material, [`crate::material::Emitter`]; for an environment, what a ray
//!   that escapes the scene sees);
//! - [`Light::pdf_hit`]: for emissive objects, the density of [`Light::sample_li`] drawing a
//!   point that a ray found by hitting the object (for multiple importance sampling).
//!
//! Surface points ask through [`Light::sample_li_surface`] and [`Light::pdf_li_surface`], which
//! also take the surface's normal: only an environment light reads it, when the scene asks for
//! its directions to be drawn over the normal's hemisphere (`uniform`, `cosine`); without a
//! normal ([`Light::sample_li`], [`Light::pdf_li`]) an environment is importance sampled.
//!
//! An emissive mesh and a square are drawn from in one of two ways ([`LightSampling`]): by area,
//! as the course's estimators do, or over what the point sees of them (a mesh's faces turned
//! towards it, a square's solid angle), glint's own with multiple importance sampling.
//! [`Light::sample_li_surface_with`], [`Light::pdf_hit_with`] and [`AreaLight::pdf_li_with`]
//! take the way, so that an integrator's samples and densities agree by passing the same one
//! to each.
//!
//! Format: `Lights.AmbientLight` "r g b" (the scene's ambient term, not a [`Light`]);
//! `Lights.PointLight` ([`point`]); `Lights.AreaLight` ([`area`]); `Lights.DirectionalLight`
//! ([`directional`]); `Lights.SpotLight` ([`spot`]); `Lights.SphericalDirectionalLight`
//! ([`environment`]); emissive objects, `Objects.LightMesh` ([`mesh`]) and `Objects.LightSphere`
//! ([`sphere`]).

pub mod area;
pub mod directional;
pub mod environment;
pub mod lanes;
pub mod mesh;
pub mod point;
pub mod sphere;
pub mod spot;

pub use area::AreaLight;
pub use directional::DirectionalLight;
pub use environment::{EnvMap, EnvMapping, EnvSampling, EnvironmentLight};
pub use lanes::{LanePoint, LaneSamples, LightSamples};
pub use mesh::MeshLight;
pub use point::PointLight;
pub use sphere::SphereLight;
pub use spot::SpotLight;

use crate::geometry::Ray;
use crate::geometry::packet::{F8, M8, V8};
use glam::{Vec2, Vec3};
use std::sync::Arc;

/// How the samples of a light with extent (an emissive mesh, a square) are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LightSampling {
    /// By area: a mesh's triangle by its share of the whole mesh's area (FORMAT-HW4-6 3.3), a
    /// square's point uniformly. The course's estimators.
    Area,
    /// Over what the point sees of the light: a small mesh by area over the triangles that face
    /// the point (a large mesh as `Area`: [`mesh`]), a square uniformly over the solid angle it
    /// subtends ([`area`]). glint's estimators with multiple importance sampling.
    Seen,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Light {
    Point(PointLight),
    Area(AreaLight),
    Directional(DirectionalLight),
    Spot(SpotLight),
    /// An emissive mesh (its triangles, shared by the scene's copies).
    Mesh(Arc<MeshLight>),
    Sphere(SphereLight),
    /// An environment map (its image shared, not copied, by clones).
    Environment(EnvironmentLight),
}

/// A direction towards a light, from [`Light::sample_li`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LightSample {
    /// Unit direction from the shading point towards the light.
    pub wi: Vec3,
    /// Distance to the sampled point of the light (what a shadow ray must cross unblocked);
    /// infinite for directional lights.
    pub dist: f32,
    /// Radiance arriving along `wi` over the density of drawing it (for a point light,
    /// its intensity over the squared distance).
    pub weight: Vec3,
    /// Density per unit solid angle of drawing `wi`; 1 for lights that are one point.
    pub pdf: f32,
    /// Whether the light is one point (no ray can hit it; no density to weigh against).
    pub delta: bool,
}

/// A sample's bits (direction, distance, density, weight), for tests that hold two ways of
/// drawing it to the same result.
#[cfg(test)]
pub(crate) type SampleBits = ([u32; 3], u32, u32, [u32; 3]);

#[cfg(test)]
impl LightSample {
    pub(crate) fn bits(s: Option<LightSample>) -> Option<SampleBits> {
        s.map(|s| {
            let bits = |v: Vec3| v.to_array().map(f32::to_bits);
            (bits(s.wi), s.dist.to_bits(), s.pdf.to_bits(), bits(s.weight))
        })
    }
}

impl Light {
    /// Whether [`Light::sample_li`] reads its 2D sample (lights with extent).
    #[inline]
    pub fn needs_sample(&self) -> bool {
        match self {
            Light::Point(_) | Light::Directional(_) | Light::Spot(_) => false,
            Light::Area(_) | Light::Environment(_) | Light::Mesh(_) | Light::Sphere(_) => true,
        }
    }

    /// The environment, for a light that is one.
    #[inline]
    pub fn environment(&self) -> Option<&EnvironmentLight> {
        match self {
            Light::Environment(e) => Some(e),
            _ => None,
        }
    }

    /// A sample of the light seen from `from`, drawn with `u` in `[0, 1)^2`; `None` when no
    /// direction can be formed (the point is on the light).
    #[inline(always)]
    pub fn sample_li(&self, from: Vec3, u: Vec2) -> Option<LightSample> {
        match self {
            Light::Point(l) => l.sample_li(from),
            Light::Area(l) => l.sample_li(from, u),
            Light::Directional(l) => l.sample_li(),
            Light::Spot(l) => l.sample_li(from),
            Light::Mesh(l) => l.sample_li(from, u),
            Light::Sphere(l) => l.sample_li(from, u),
            Light::Environment(l) => l.sample_importance(u),
        }
    }

    /// A sample for a surface point `p` whose shadow rays leave from `origin` (`p` moved
    /// `ShadowRayEpsilon` off the surface): [`Light::sample_li`] from `origin`, except for spot
    /// lights, whose cone, falloff and distance are evaluated at `p` itself. The course's
    /// reference does so: on `hw5/dragon_spot_light_msaa`'s plane the falloff band evaluated at the
    /// moved origin is 5-10% too bright (1e-3 is 6% of the band's 1 degree there), at `p` it
    /// matches. (Point and area lights keep the origin, as the HW1-HW3 images always had it.)
    /// `n` is the surface's unit normal on the side lights are seen from: an environment light
    /// whose scene asks for hemisphere sampling draws around it.
    #[inline(always)]
    pub fn sample_li_surface(&self, p: Vec3, origin: Vec3, n: Vec3, u: Vec2) -> Option<LightSample> {
        self.sample_li_surface_with(p, origin, n, u, LightSampling::Area)
    }

    /// [`Light::sample_li_surface`] with an emissive mesh or a square drawn from as `how` says
    /// (the density of a point found on the mesh is then [`Light::pdf_hit_with`], and of a
    /// direction crossing the square [`AreaLight::pdf_li_with`], with the same `how`).
    #[inline(always)]
    pub fn sample_li_surface_with(
        &self,
        p: Vec3,
        origin: Vec3,
        n: Vec3,
        u: Vec2,
        how: LightSampling,
    ) -> Option<LightSample> {
        // One flat match (a nested one through sample_li costs the Whitted light loop more).
        match self {
            Light::Point(l) => l.sample_li(origin),
            Light::Area(l) => match how {
                LightSampling::Area => l.sample_li(origin, u),
                LightSampling::Seen => l.sample_li_seen(origin, u),
            },
            Light::Directional(l) => l.sample_li(),
            Light::Spot(l) => l.sample_li(p),
            Light::Environment(l) => l.sample_surface(n, u),
            Light::Mesh(l) => match how {
                LightSampling::Area => l.sample_li(origin, u),
                LightSampling::Seen => l.sample_li_facing(origin, u),
            },
            Light::Sphere(l) => l.sample_li(origin, u),
        }
    }

    /// The density of [`Light::sample_li_surface`] from `from` with the normal `n` drawing `wi`.
    pub fn pdf_li_surface(&self, from: Vec3, n: Vec3, wi: Vec3) -> f32 {
        match self {
            Light::Environment(l) => l.pdf_surface(n, wi),
            _ => self.pdf_li(from, wi),
        }
    }

    /// The density of [`Light::sample_li`] from `from` drawing the unit direction `wi`.
    pub fn pdf_li(&self, from: Vec3, wi: Vec3) -> f32 {
        match self {
            Light::Point(_) | Light::Directional(_) | Light::Spot(_) => 0.0,
            Light::Area(l) => l.pdf_li(from, wi),
            Light::Environment(l) => l.pdf_importance(wi),
            // Emissive objects are found by hitting them: see `pdf_hit`.
            Light::Mesh(_) | Light::Sphere(_) => 0.0,
        }
    }

    /// For emissive objects: the density per unit solid angle of [`Light::sample_li`] from
    /// `from` drawing the point `p` (unit normal `n`) that a ray found on the object; zero for
    /// lights that are not geometry.
    pub fn pdf_hit(&self, from: Vec3, p: Vec3, n: Vec3) -> f32 {
        self.pdf_hit_with(from, p, n, LightSampling::Area)
    }

    /// [`Light::pdf_hit`] for the samples of [`Light::sample_li_surface_with`] with `how`.
    #[inline]
    pub fn pdf_hit_with(&self, from: Vec3, p: Vec3, n: Vec3, how: LightSampling) -> f32 {
        match self {
            Light::Mesh(l) => match how {
                LightSampling::Area => l.pdf_hit(from, p, n),
                LightSampling::Seen => l.pdf_hit_facing(from, p, n),
            },
            Light::Sphere(l) => l.pdf_hit(from, p, n),
            Light::Point(_) | Light::Area(_) | Light::Directional(_) | Light::Spot(_) | Light::Environment(_) => 0.0,
        }
    }

    /// Radiance a ray sees when it reaches the light (for an environment: when it escapes the
    /// scene along `ray.d`, a unit direction).
    pub fn le(&self, ray: &Ray) -> Vec3 {
        match self {
            Light::Point(_)
            | Light::Area(_)
            | Light::Directional(_)
            | Light::Spot(_)
            | Light::Mesh(_)
            | Light::Sphere(_) => Vec3::ZERO,
            Light::Environment(l) => l.le(ray.d),
        }
    }
}

/// The share of the distance to a sampled point of an emissive object that its shadow ray must
/// cross unblocked: the object itself, at the full distance, must not block its own light.
pub(crate) const SHADOW_REACH: f32 = 1.0 - 1e-4;

/// From `from` towards `target`: the unit direction, the distance and its square, or `None`
/// when they are not finite (`target` is `from`).
#[inline(always)]
pub(crate) fn towards(from: Vec3, target: Vec3) -> Option<(Vec3, f32, f32)> {
    let to = target - from;
    let d2 = to.length_squared();
    let dist = d2.sqrt();
    let wi = to / dist;
    wi.is_finite().then_some((wi, dist, d2))
}

/// [`towards`] for eight lanes at once, by the same operations in the same order: each lane's
/// unit direction, distance and its square, and the lanes whose direction is finite.
#[inline(always)]
pub(crate) fn towards8(from: &V8, target: &V8) -> (V8, F8, F8, M8) {
    let to = target.sub(from);
    let d2 = to.dot(&to);
    let dist = d2.sqrt();
    let wi = to.div(dist);
    let finite = wi.finite();
    (wi, dist, d2, finite)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::warp::tests::{Lcg, integrate_over_sphere};

    /// For lights with extent: every sample's pdf is what pdf_li says of its direction, and
    /// pdf_li integrates to 1 over the sphere of directions; the weights' mean estimates the
    /// irradiance that the same pdf_li gives by integration.
    #[test]
    fn area_light_samples_agree_with_pdf_li() {
        let light =
            Light::Area(AreaLight::new(Vec3::new(0.3, 2.0, -0.4), Vec3::new(0.2, -1.0, 0.1), 1.5, Vec3::ONE).unwrap());
        let mut rng = Lcg(1);
        for from in [Vec3::ZERO, Vec3::new(2.0, 0.5, 1.0), Vec3::new(0.3, 3.0, -0.4)] {
            for _ in 0..1000 {
                let s = light.sample_li(from, rng.next_2d()).unwrap();
                assert!(!s.delta);
                let pdf = light.pdf_li(from, s.wi);
                assert!((pdf - s.pdf).abs() <= 2e-3 * s.pdf, "from {from}: sample pdf {} vs pdf_li {pdf}", s.pdf);
                // The weight is L / pdf.
                assert!((s.weight.x * s.pdf - 1.0).abs() < 2e-3);
            }
            let total = integrate_over_sphere(1000, |d| light.pdf_li(from, d) as f64);
            assert!((total - 1.0).abs() < 1e-2, "from {from}: pdf_li integrates to {total}");
        }
    }

    #[test]
    fn point_lights_are_deltas() {
        let light = Light::Point(PointLight { position: Vec3::new(0.0, 2.0, 0.0), intensity: Vec3::splat(8.0) });
        let s = light.sample_li(Vec3::ZERO, Vec2::ZERO).unwrap();
        assert_eq!((s.wi, s.dist, s.weight, s.delta), (Vec3::Y, 2.0, Vec3::splat(2.0), true));
        assert_eq!(light.pdf_li(Vec3::ZERO, Vec3::Y), 0.0);
        assert!(light.sample_li(Vec3::new(0.0, 2.0, 0.0), Vec2::ZERO).is_none());
        assert!(!light.needs_sample());
        assert_eq!(light.le(&Ray::new(Vec3::ZERO, Vec3::Y)), Vec3::ZERO);
    }

    #[test]
    fn directional_lights_are_deltas_without_attenuation() {
        let light = Light::Directional(DirectionalLight::new(Vec3::new(0.0, -2.0, 0.0), Vec3::splat(3.0)).unwrap());
        for from in [Vec3::ZERO, Vec3::new(100.0, -50.0, 7.0)] {
            let s = light.sample_li(from, Vec2::ZERO).unwrap();
            assert_eq!((s.wi, s.dist, s.weight, s.pdf, s.delta), (Vec3::Y, f32::INFINITY, Vec3::splat(3.0), 1.0, true));
            assert_eq!(light.pdf_li(from, Vec3::Y), 0.0);
        }
        assert!(!light.needs_sample());
        assert_eq!(light.le(&Ray::new(Vec3::ZERO, Vec3::Y)), Vec3::ZERO);
        assert!(DirectionalLight::new(Vec3::ZERO, Vec3::ONE).is_none());
        assert!(DirectionalLight::new(Vec3::new(f32::NAN, 0.0, 1.0), Vec3::ONE).is_none());
    }

    #[test]
    fn spot_lights_fall_off_between_half_angles_with_exponent_four() {
        // At the origin, pointing down -y; coverage 60 degrees (half 30), falloff 20 (half 10).
        let spot = SpotLight::new(Vec3::ZERO, Vec3::new(0.0, -5.0, 0.0), Vec3::splat(8.0), 60.0, 20.0).unwrap();
        let light = Light::Spot(spot);
        assert!(!light.needs_sample());
        let at = |deg: f32, d: f32| {
            let a = deg.to_radians();
            Vec3::new(a.sin(), -a.cos(), 0.0) * d
        };
        // Inside the falloff cone: I / d^2, as a point light.
        for deg in [0.0, 5.0, 9.9] {
            let s = light.sample_li(at(deg, 2.0), Vec2::ZERO).unwrap();
            assert!((s.weight - Vec3::splat(2.0)).abs().max_element() < 1e-5, "{deg}: {}", s.weight);
            assert!((s.wi + at(deg, 1.0)).length() < 1e-5 && (s.dist - 2.0).abs() < 1e-5 && s.delta);
            assert_eq!(light.pdf_li(at(deg, 2.0), s.wi), 0.0);
        }
        // In the band: ((cos a - cos 30) / (cos 10 - cos 30))^4 of it.
        for deg in [12.0, 20.0, 29.0] {
            let s = light.sample_li(at(deg, 2.0), Vec2::ZERO).unwrap();
            let c = |d: f32| d.to_radians().cos();
            let share = ((c(deg) - c(30.0)) / (c(10.0) - c(30.0))).powi(4);
            assert!((s.weight.x - 2.0 * share).abs() < 1e-4 * 2.0, "{deg}: {} vs {}", s.weight.x, 2.0 * share);
            assert!(s.weight.x < 2.0);
        }
        // At and beyond the coverage half angle, and behind the light: nothing.
        for deg in [30.5, 45.0, 90.0, 180.0] {
            assert!(light.sample_li(at(deg, 2.0), Vec2::ZERO).is_none(), "{deg}");
        }
        assert!(light.sample_li(Vec3::ZERO, Vec2::ZERO).is_none());
        assert_eq!(spot.falloff(spot.cos_falloff), 1.0);
        assert_eq!(spot.falloff(spot.cos_coverage), 0.0);
        assert!(SpotLight::new(Vec3::ZERO, Vec3::ZERO, Vec3::ONE, 10.0, 8.0).is_none());
        // A falloff wider than the coverage: full intensity up to the coverage, nothing beyond.
        let wide = SpotLight::new(Vec3::ZERO, -Vec3::Y, Vec3::ONE, 20.0, 40.0).unwrap();
        assert_eq!((wide.falloff(1.0), wide.falloff(15f32.to_radians().cos())), (1.0, 0.0));
        assert_eq!(wide.falloff(9f32.to_radians().cos()), 1.0);
    }
}
