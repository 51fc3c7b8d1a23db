//! The scene file's lights for Mitsuba 3 (emissive objects are shapes with an `area` emitter:
//! [`super`]).
//!
//! - `PointLight` -> `point` with its `intensity`;
//! - `DirectionalLight` -> `directional` with `irradiance` = the course's `Radiance` (what every
//!   point receives, with no falloff) and the direction the light travels;
//! - `SpotLight` -> `spot` with `cutoff_angle` = half the `CoverageAngle` and `beam_width` =
//!   half the `FalloffAngle`; Mitsuba's falloff between them is a smooth step, the course's a
//!   fourth power (warned);
//! - the course's square `AreaLight` (two-sided, not geometry) -> two one-sided `rectangle`s
//!   with an `area` emitter of its `Radiance`, back to back (a hair apart, each facing out) and
//!   black: in Mitsuba they are seen and cast shadows (warned);
//! - a background colour -> a `constant` emitter, when not black.

use super::camera::matrix_text;
use super::xml::Element;
use crate::light::Light;
use glam::{Mat4, Vec3};

/// The Mitsuba elements of one light.
pub fn light(l: &Light, warn: &mut dyn FnMut(String)) -> Vec<Element> {
    match l {
        Light::Point(p) => {
            vec![Element::plugin("emitter", "point").point("position", p.position).rgb("intensity", p.intensity)]
        }
        Light::Directional(d) => vec![
            Element::plugin("emitter", "directional").vector("direction", -d.to_light).rgb("irradiance", d.radiance),
        ],
        Light::Spot(s) => {
            warn("the spot light's falloff between FalloffAngle and CoverageAngle is the course's fourth power; Mitsuba's spot falls off smoothly: the band differs".into());
            let up = s.axis.any_orthonormal_vector();
            let look = Element::new("lookat")
                .attr("origin", super::xml::triple(s.position))
                .attr("target", super::xml::triple(s.position + s.axis))
                .attr("up", super::xml::triple(up));
            vec![
                Element::plugin("emitter", "spot")
                    .rgb("intensity", s.intensity)
                    .float("cutoff_angle", s.cos_coverage.clamp(-1.0, 1.0).acos().to_degrees())
                    .float("beam_width", s.cos_falloff.clamp(-1.0, 1.0).acos().to_degrees())
                    .child(Element::new("transform").attr("name", "to_world").child(look)),
            ]
        }
        Light::Area(a) => {
            warn(format!(
                "the square area light (size {}) is not geometry in glint; in Mitsuba its two rectangles are seen by rays and cast shadows",
                a.size
            ));
            let half = 0.5 * a.size;
            let gap = a.size * 1e-5;
            [1.0f32, -1.0]
                .iter()
                .map(|&side| {
                    let n = a.normal * side;
                    // Columns: the rectangle's [-1, 1]^2 edges and its normal (+z), then its centre.
                    let m = Mat4::from_cols(
                        (a.u * half).extend(0.0),
                        (a.v * half * side).extend(0.0),
                        n.extend(0.0),
                        (a.position + n * gap).extend(1.0),
                    );
                    Element::plugin("shape", "rectangle")
                        .comment(format!("AreaLight, the side facing {}", super::xml::triple(n)))
                        .child(
                            Element::new("transform")
                                .attr("name", "to_world")
                                .child(Element::new("matrix").attr("value", matrix_text(&m))),
                        )
                        .child(Element::plugin("bsdf", "diffuse").rgb("reflectance", Vec3::ZERO))
                        .child(Element::plugin("emitter", "area").rgb("radiance", a.radiance))
                })
                .collect()
        }
        // Emissive objects are exported with their shapes.
        Light::Mesh(_) | Light::Sphere(_) => Vec::new(),
        Light::Environment(_) => {
            warn(
                "the environment light is not exported (Mitsuba's envmap would need the image file and its mapping)"
                    .into(),
            );
            Vec::new()
        }
    }
}

/// The background colour as light from every direction (`None` when black).
pub fn background(colour: Vec3) -> Option<Element> {
    (colour != Vec3::ZERO)
        .then(|| Element::plugin("emitter", "constant").comment("BackgroundColor").rgb("radiance", colour))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::light::{AreaLight, SpotLight};

    #[test]
    fn area_lights_are_two_rectangles_facing_out() {
        let a = AreaLight::new(Vec3::new(0.0, 2.0, 0.0), -Vec3::Y, 2.0, Vec3::splat(5.0)).expect("light");
        let mut warnings = Vec::new();
        let es = light(&Light::Area(a), &mut |w| warnings.push(w));
        assert_eq!((es.len(), warnings.len()), (2, 1));
        for (e, side) in es.iter().zip([1.0f32, -1.0]) {
            let m: Vec<f32> = e.children[0].children[0].attrs[0].1.split(' ').map(|t| t.parse().unwrap()).collect();
            let (c0, c1, c2) = (Vec3::new(m[0], m[4], m[8]), Vec3::new(m[1], m[5], m[9]), Vec3::new(m[2], m[6], m[10]));
            // Right-handed frame, so the rectangle's +z normal is the column given, facing out.
            assert!(c0.cross(c1).dot(c2) > 0.0);
            assert!((c2 - a.normal * side).length() < 1e-6);
            assert!((c0.length() - 1.0).abs() < 1e-6, "half the edge");
        }
    }

    #[test]
    fn spot_angles_are_half_angles() {
        let s = SpotLight::new(Vec3::ZERO, -Vec3::Y, Vec3::ONE, 60.0, 20.0).expect("spot");
        let e = &light(&Light::Spot(s), &mut |_| {})[0];
        let get = |k: &str| -> f32 {
            e.children.iter().find(|c| c.attrs[0].1 == k).map(|c| c.attrs[1].1.parse().unwrap()).unwrap()
        };
        assert!((get("cutoff_angle") - 30.0).abs() < 1e-3);
        assert!((get("beam_width") - 10.0).abs() < 1e-3);
    }
}
