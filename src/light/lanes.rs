//! Light samples for the eight lanes of a packet at once: what [`Light::sample_li_surface`] gives
//! each lane alone, bit for bit, with the light's case chosen once per packet rather than once
//! per lane, keeping only the lanes that see the light above their surface (`n . wi > 0`).
//!
//! Point and directional lights are computed for all lanes together (the scalar arithmetic in
//! the same order, lane-wise: the course's HW1-HW2 scenes are lit by point lights only); every
//! other light runs its scalar [`Light::sample_li_surface`] arm lane by lane, so a new case
//! of [`Light`] needs one arm here and costs one dispatch per packet.
//!
//! The path tracer's light samples ([`Light::sample_li_surface_with_lanes`]) keep every sample,
//! as its lone paths do: point lights and a small light mesh sampled over its facing triangles
//! (the course's light boxes) take all lanes at once, every other light lane by lane.

#[cfg(doc)]
use super::MeshLight;
use super::{Light, LightSample, LightSampling, PointLight, towards8};
use crate::geometry::packet::{F8, LANES, V8, lanes};
use glam::{Vec2, Vec3};

/// Where a lane of a packet shades: the surface point, the point its shadow rays leave from
/// (`ShadowRayEpsilon` off the surface) and the normal whose side a light must be on.
#[derive(Debug, Clone, Copy)]
pub struct LanePoint {
    pub p: Vec3,
    pub origin: Vec3,
    pub n: Vec3,
}

/// The samples of one light for the lanes of a packet.
#[derive(Debug, Clone, Copy)]
pub struct LaneSamples {
    /// The lanes that have a sample (see [`LightSample`]); the other lanes hold no meaning.
    pub mask: u32,
    /// Where the lanes' shadow rays leave from, towards `wi`.
    pub origin: V8,
    pub wi: V8,
    pub dist: [f32; LANES],
    pub weight: [Vec3; LANES],
}

impl Light {
    /// [`Light::sample_li_surface`] for each lane `i` in `mask` at `at(i)`, drawn with `u[i]`
    /// (read only by lights with extent), keeping the lanes whose sample is above their normal
    /// (`n . wi > 0`).
    #[inline(always)]
    pub fn sample_li_lanes(&self, mask: u32, at: impl Fn(usize) -> LanePoint, u: &[Vec2; LANES]) -> LaneSamples {
        match self {
            Light::Point(l) => l.sample_li_lanes(mask, at),
            Light::Directional(l) => {
                let s = l.sample_li();
                lane_by_lane(mask, at, |_, _| s)
            }
            Light::Area(l) => lane_by_lane(mask, at, |i, a| l.sample_li(a.origin, u[i])),
            Light::Spot(l) => lane_by_lane(mask, at, |_, a| l.sample_li(a.p)),
            Light::Environment(l) => lane_by_lane(mask, at, |i, a| l.sample_surface(a.n, u[i])),
            Light::Mesh(l) => lane_by_lane(mask, at, |i, a| l.sample_li(a.origin, u[i])),
            Light::Sphere(l) => lane_by_lane(mask, at, |i, a| l.sample_li(a.origin, u[i])),
        }
    }
}

/// One light's samples for the lanes of a packet ([`Light::sample_li_surface_with_lanes`]),
/// lane-wise: lane `i`'s where bit `i` of `mask` is set (the other lanes hold no meaning).
#[derive(Debug, Clone, Copy)]
pub struct LightSamples {
    pub mask: u32,
    pub wi: [Vec3; LANES],
    pub dist: [f32; LANES],
    pub weight: [Vec3; LANES],
    pub pdf: [f32; LANES],
    pub delta: [bool; LANES],
}

impl LightSamples {
    /// No lane has a sample.
    pub const NONE: LightSamples = LightSamples {
        mask: 0,
        wi: [Vec3::ZERO; LANES],
        dist: [0.0; LANES],
        weight: [Vec3::ZERO; LANES],
        pdf: [0.0; LANES],
        delta: [false; LANES],
    };

    #[inline(always)]
    pub fn set(&mut self, i: usize, s: LightSample) {
        (self.wi[i], self.dist[i], self.weight[i], self.pdf[i], self.delta[i]) =
            (s.wi, s.dist, s.weight, s.pdf, s.delta);
        self.mask |= 1 << i;
    }

    /// Lane `i`'s sample, if it has one.
    #[inline(always)]
    pub fn get(&self, i: usize) -> Option<LightSample> {
        (self.mask >> i & 1 == 1).then(|| LightSample {
            wi: self.wi[i],
            dist: self.dist[i],
            weight: self.weight[i],
            pdf: self.pdf[i],
            delta: self.delta[i],
        })
    }
}

impl Light {
    /// [`Light::sample_li_surface_with`] for each lane `i` of `mask` (at `p[i]`, its shadow
    /// rays leaving from `origin[i]`, normal `n[i]`, drawn with `u[i]`): each lane's own sample,
    /// bit for bit. The path tracer's packets: a point light and a small light mesh sampled over
    /// its facing triangles take all lanes at once ([`MeshLight::sample_li_facing_lanes`]),
    /// every other case runs lane by lane.
    #[inline(always)]
    pub fn sample_li_surface_with_lanes(
        &self,
        mask: u32,
        p: &[Vec3; LANES],
        origin: &[Vec3; LANES],
        n: &[Vec3; LANES],
        u: &[Vec2; LANES],
        how: LightSampling,
    ) -> LightSamples {
        match (self, how) {
            (Light::Mesh(l), LightSampling::Seen) => return l.sample_li_facing_lanes(mask, origin, u),
            (Light::Area(l), LightSampling::Seen) => return l.sample_li_seen_lanes(mask, origin, u),
            (Light::Point(l), _) => return l.sample_li_each(mask, origin),
            _ => {}
        }
        let mut out = LightSamples::NONE;
        for i in lanes(mask) {
            if let Some(s) = self.sample_li_surface_with(p[i], origin[i], n[i], u[i], how) {
                out.set(i, s);
            }
        }
        out
    }
}

impl PointLight {
    /// [`PointLight::sample_li`] from each lane `i` of `mask` at `from[i]`, all lanes at once
    /// (every sample kept, as the path tracer's lone paths keep it).
    #[inline(always)]
    fn sample_li_each(&self, mask: u32, from: &[Vec3; LANES]) -> LightSamples {
        let (wi, dist, d2, finite) = towards8(&V8::from_lanes(from), &V8::splat(self.position));
        let got = mask & finite.bits();
        let d2 = d2.to_array();
        let mut out = LightSamples {
            mask: got,
            wi: wi.to_lanes(),
            dist: dist.to_array(),
            pdf: [1.0; LANES],
            delta: [true; LANES],
            ..LightSamples::NONE
        };
        for i in lanes(got) {
            out.weight[i] = self.intensity / d2[i];
        }
        out
    }

    /// [`PointLight::sample_li`] from each lane's origin, all lanes at once.
    #[inline(always)]
    fn sample_li_lanes(&self, mask: u32, at: impl Fn(usize) -> LanePoint) -> LaneSamples {
        let (mut origin, mut n) = ([Vec3::ZERO; LANES], [Vec3::ZERO; LANES]);
        for i in lanes(mask) {
            let a = at(i);
            (origin[i], n[i]) = (a.origin, a.n);
        }
        let origin = V8::from_lanes(&origin);
        // As `sample_li` does for one lane.
        let (wi, dist, d2, finite) = towards8(&origin, &V8::splat(self.position));
        let above = V8::from_lanes(&n).dot(&wi).gt(F8::ZERO);
        let weight = V8::splat(self.intensity).div(d2);
        let mask = mask & (finite & above).bits();
        LaneSamples { mask, origin, wi, dist: dist.to_array(), weight: weight.to_lanes() }
    }
}

/// The samples `sample(i, at(i))` of each lane `i` in `mask`, kept where they are above the
/// lane's normal.
#[inline(always)]
fn lane_by_lane(
    mask: u32,
    at: impl Fn(usize) -> LanePoint,
    mut sample: impl FnMut(usize, &LanePoint) -> Option<LightSample>,
) -> LaneSamples {
    let (mut origin, mut wi, mut dist, mut weight) =
        ([Vec3::ZERO; LANES], [Vec3::ZERO; LANES], [0.0; LANES], [Vec3::ZERO; LANES]);
    let mut got = 0;
    for i in lanes(mask) {
        let a = at(i);
        origin[i] = a.origin;
        if let Some(s) = sample(i, &a).filter(|s| a.n.dot(s.wi) > 0.0) {
            (wi[i], dist[i], weight[i]) = (s.wi, s.dist, s.weight);
            got |= 1 << i;
        }
    }
    LaneSamples { mask: got, origin: V8::from_lanes(&origin), wi: V8::from_lanes(&wi), dist, weight }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::light::{AreaLight, DirectionalLight, MeshLight, SphereLight, SpotLight};

    /// Every lane gets exactly what its point alone gets from [`Light::sample_li_surface`],
    /// and the lanes without a sample, or with one below their normal, are left out, for every
    /// case of [`Light`].
    #[test]
    fn lanes_match_single_samples_bit_for_bit() {
        let lights = [
            Light::Point(PointLight { position: Vec3::new(0.3, 4.0, -1.7), intensity: Vec3::new(90.0, 70.0, 33.0) }),
            Light::Area(AreaLight::new(Vec3::new(0.0, 3.0, 0.0), Vec3::new(0.1, -1.0, 0.2), 1.3, Vec3::ONE).unwrap()),
            Light::Directional(DirectionalLight::new(Vec3::new(0.2, -1.0, 0.4), Vec3::splat(3.0)).unwrap()),
            Light::Spot(SpotLight::new(Vec3::new(0.0, 3.0, 0.0), -Vec3::Y, Vec3::splat(50.0), 50.0, 20.0).unwrap()),
            Light::Mesh(std::sync::Arc::new(
                MeshLight::new(
                    [([Vec3::new(-1.0, 3.0, -1.0), Vec3::new(1.0, 3.0, -1.0), Vec3::new(0.0, 3.0, 1.0)], -Vec3::Y)],
                    Vec3::splat(4.0),
                )
                .unwrap(),
            )),
            Light::Sphere(SphereLight {
                center: Vec3::new(0.5, 3.0, 0.0),
                radius: 0.4,
                transform: None,
                radiance: Vec3::splat(2.0),
            }),
        ];
        let p: [Vec3; LANES] =
            std::array::from_fn(|i| Vec3::new(i as f32 * 0.37 - 1.1, 0.01 * i as f32, 0.7 - 0.2 * i as f32));
        let mut origin = p.map(|p| p + Vec3::Y * 1e-3);
        // A lane on the point light itself, which has no direction towards it.
        origin[5] = Vec3::new(0.3, 4.0, -1.7);
        // Normals up, but for one lane facing away from every light.
        let mut n = [Vec3::Y; LANES];
        n[3] = -Vec3::Y;
        let at = |i: usize| LanePoint { p: p[i], origin: origin[i], n: n[i] };
        let u: [Vec2; LANES] = std::array::from_fn(|i| Vec2::new(0.1 + 0.1 * i as f32, 0.9 - 0.1 * i as f32));
        let mask = 0b1011_1110;
        let mut seen = 0;
        for light in &lights {
            let got = light.sample_li_lanes(mask, at, &u);
            let (wi, from) = (got.wi.to_lanes(), got.origin.to_lanes());
            for i in 0..LANES {
                let alone = (mask & (1 << i) != 0)
                    .then(|| light.sample_li_surface(p[i], origin[i], n[i], u[i]))
                    .flatten()
                    .filter(|s| n[i].dot(s.wi) > 0.0);
                assert_eq!(got.mask & (1 << i) != 0, alone.is_some(), "{light:?} lane {i}");
                seen += alone.is_some() as u32;
                if let Some(s) = alone {
                    assert_eq!((wi[i], got.dist[i], got.weight[i]), (s.wi, s.dist, s.weight), "{light:?} lane {i}");
                    assert_eq!(from[i], origin[i]);
                }
            }
        }
        // Most lanes of most lights have a sample: the test compares values, not only absences.
        assert!(seen >= 16, "{seen} samples");
        // The path tracer's samples, every one kept, both ways of sampling lights with extent.
        let mut kept = 0;
        for how in [LightSampling::Area, LightSampling::Seen] {
            for light in &lights {
                let got = light.sample_li_surface_with_lanes(mask, &p, &origin, &n, &u, how);
                for i in 0..LANES {
                    let alone = (mask & (1 << i) != 0)
                        .then(|| light.sample_li_surface_with(p[i], origin[i], n[i], u[i], how))
                        .flatten();
                    let bits = |s: Option<LightSample>| {
                        s.map(|s| {
                            let v = |v: Vec3| v.to_array().map(f32::to_bits);
                            (v(s.wi), s.dist.to_bits(), v(s.weight), s.pdf.to_bits(), s.delta)
                        })
                    };
                    assert_eq!(bits(got.get(i)), bits(alone), "{light:?} {how:?} lane {i}");
                    kept += alone.is_some() as u32;
                }
            }
        }
        assert!(kept >= 40, "{kept} samples");
    }
}
