//! `Lights`: the ambient light, point lights, square area lights, directional lights and spot
//! lights (`SphericalDirectionalLight`, environment lights: [`super::environment`]).
//!
//! ```json
//! "Lights": {"AmbientLight": "r g b",
//!            "PointLight": [{"_id": "1", "Position": "x y z", "Intensity": "r g b", "Transformations": "t1"}],
//!            "AreaLight": {"_id": "1", "Position": "x y z", "Normal": "x y z", "Size": "edge", "Radiance": "r g b"},
//!            "DirectionalLight": {"_id": "1", "Direction": "x y z", "Radiance": "r g b", "Transformations": "r1"},
//!            "SpotLight": {"_id": "1", "Position": "x y z", "Direction": "x y z", "Intensity": "r g b",
//!                          "CoverageAngle": "deg", "FalloffAngle": "deg", "Transformations": "t1"}}
//! ```
//! A directional or spot light's `Transformations` move its position as a point and turn its
//! direction as a vector. A spot light's `FalloffAngle` may be spelled `FallOffAngle`; angles
//! are full apex angles in degrees (coverage in (0, 360], falloff at least 0); a falloff wider
//! than the coverage is warned (the light has no falloff band). A zero direction is an error.
//! An area light's `Radiance` may be spelled `Intensity` (older XML scenes). A negative intensity or radiance is rendered as written (it darkens), with a warning; an area
//! light with a zero normal or a size that is not positive is an error.

use super::values::elements;
use super::{Ctx, R, Transforms};
use crate::error::Diagnostic;
use crate::light::{AreaLight, DirectionalLight, Light, PointLight, SpotLight};
use crate::scene::tree::Node;
use glam::{DMat4, Vec3};

impl Ctx {
    pub(super) fn lights(&mut self, scene: &Node, transforms: &Transforms) -> (Vec3, Vec<Light>) {
        let mut lights = Vec::new();
        let Some(ls) = self.section(scene, "Lights", "AmbientLight and PointLight") else {
            return (Vec3::ZERO, lights);
        };
        self.check_keys(
            ls,
            "Lights",
            &["AmbientLight", "PointLight", "AreaLight", "DirectionalLight", "SpotLight", "SphericalDirectionalLight"],
        );
        let ambient = self.opt_vec3(ls, "Lights", "AmbientLight", Vec3::ZERO);
        let ambient = self.keep(ambient).unwrap_or(Vec3::ZERO);
        for (node, path) in elements(ls, "Lights", "PointLight") {
            self.check_keys(node, &path, &["_id", "Position", "Intensity", "Transformations"]);
            let light = (|| {
                let p = self.vec3(node, &path, "Position")?;
                let intensity = self.vec3(node, &path, "Intensity")?;
                let m = self.transform_of(node, &path, transforms)?;
                let position = m.transform_point3(p.as_dvec3()).as_vec3();
                if !position.is_finite() {
                    return Err(self.diag(
                        Some(node),
                        &path,
                        "the light's transformation moves it out of 32-bit float range",
                    ));
                }
                Ok((position, intensity))
            })();
            let Some((position, intensity)) = self.keep(light) else { continue };
            if intensity.min_element() < 0.0 {
                let d = self.diag(node.get("Intensity"), &format!("{path}.Intensity"), "negative intensity");
                self.warn(darkens(d));
            }
            lights.push(Light::Point(PointLight { position, intensity }));
        }
        for (node, path) in elements(ls, "Lights", "AreaLight") {
            self.check_keys(node, &path, &["_id", "Position", "Normal", "Size", "Radiance", "Intensity"]);
            // Some years' files give an area light's Radiance as Intensity.
            let radiance_key = match (node.get("Radiance"), node.get("Intensity")) {
                (None, Some(_)) => "Intensity",
                (Some(_), Some(i)) => {
                    let d = self.diag(
                        Some(i),
                        &format!("{path}.Intensity"),
                        "an area light with both Radiance and Intensity: Intensity is ignored",
                    );
                    self.warn(d);
                    "Radiance"
                }
                _ => "Radiance",
            };
            let light = (|| {
                let position = self.vec3(node, &path, "Position")?;
                let normal = self.vec3(node, &path, "Normal")?;
                let radiance = self.vec3(node, &path, radiance_key)?;
                let sn = self.require(node, &path, "Size")?;
                let size = self.f64_of(sn, &format!("{path}.Size"))? as f32;
                if size <= 0.0 {
                    return Err(self.diag(
                        Some(sn),
                        &format!("{path}.Size"),
                        format!("the size (edge of the square) must be positive, found {size}"),
                    ));
                }
                AreaLight::new(position, normal, size, radiance).ok_or_else(|| {
                    self.diag(node.get("Normal"), &format!("{path}.Normal"), "the area light's normal is zero")
                })
            })();
            let Some(l) = self.keep(light) else { continue };
            if l.radiance.min_element() < 0.0 {
                let d = self.diag(node.get(radiance_key), &format!("{path}.{radiance_key}"), "negative radiance");
                self.warn(darkens(d));
            }
            lights.push(Light::Area(l));
        }
        for (node, path) in elements(ls, "Lights", "DirectionalLight") {
            self.check_keys(node, &path, &["_id", "Direction", "Radiance", "Transformations"]);
            let light = (|| {
                let d = self.vec3(node, &path, "Direction")?;
                let radiance = self.vec3(node, &path, "Radiance")?;
                let m = self.transform_of(node, &path, transforms)?;
                let dir = m.transform_vector3(d.as_dvec3()).as_vec3();
                DirectionalLight::new(dir, radiance).ok_or_else(|| self.no_direction(node, &path))
            })();
            let Some(l) = self.keep(light) else { continue };
            if l.radiance.min_element() < 0.0 {
                let d = self.diag(node.get("Radiance"), &format!("{path}.Radiance"), "negative radiance");
                self.warn(darkens(d));
            }
            lights.push(Light::Directional(l));
        }
        for (node, path) in elements(ls, "Lights", "SpotLight") {
            self.check_keys(
                node,
                &path,
                &[
                    "_id",
                    "Position",
                    "Direction",
                    "Intensity",
                    "CoverageAngle",
                    "FalloffAngle",
                    "FallOffAngle",
                    "Transformations",
                ],
            );
            let falloff_key = if node.get("FalloffAngle").is_none() && node.get("FallOffAngle").is_some() {
                "FallOffAngle"
            } else {
                "FalloffAngle"
            };
            let light = (|| {
                let p = self.vec3(node, &path, "Position")?;
                let d = self.vec3(node, &path, "Direction")?;
                let intensity = self.vec3(node, &path, "Intensity")?;
                let angle = |key: &str, lo_open: bool| -> R<f32> {
                    let n = self.require(node, &path, key)?;
                    let a = self.f64_of(n, &format!("{path}.{key}"))? as f32;
                    let ok = if lo_open { a > 0.0 && a <= 360.0 } else { (0.0..=360.0).contains(&a) };
                    if !ok {
                        let range = if lo_open { "in (0, 360]" } else { "in [0, 360]" };
                        return Err(self.diag(
                            Some(n),
                            &format!("{path}.{key}"),
                            format!("the angle (full apex angle in degrees) must be {range}, found {a}"),
                        ));
                    }
                    Ok(a)
                };
                let coverage = angle("CoverageAngle", true)?;
                let falloff = angle(falloff_key, false)?;
                let m: DMat4 = self.transform_of(node, &path, transforms)?;
                let position = m.transform_point3(p.as_dvec3()).as_vec3();
                let dir = m.transform_vector3(d.as_dvec3()).as_vec3();
                if !position.is_finite() {
                    return Err(self.diag(
                        Some(node),
                        &path,
                        "the light's transformation moves it out of 32-bit float range",
                    ));
                }
                let l = SpotLight::new(position, dir, intensity, coverage, falloff)
                    .ok_or_else(|| self.no_direction(node, &path))?;
                Ok((l, coverage, falloff))
            })();
            let Some((l, coverage, falloff)) = self.keep(light) else { continue };
            if l.intensity.min_element() < 0.0 {
                let d = self.diag(node.get("Intensity"), &format!("{path}.Intensity"), "negative intensity");
                self.warn(darkens(d));
            }
            if falloff > coverage {
                let d = self.diag(
                    node.get(falloff_key),
                    &format!("{path}.{falloff_key}"),
                    format!(
                        "the falloff angle {falloff} is wider than the coverage angle {coverage}; the light is at full \
                         intensity up to the coverage and has no falloff band"
                    ),
                );
                self.warn(d);
            }
            lights.push(Light::Spot(l));
        }
        (ambient, lights)
    }

    fn no_direction(&self, node: &Node, path: &str) -> Diagnostic {
        self.diag(
            node.get("Direction"),
            &format!("{path}.Direction"),
            "the light's direction is zero (or its transformation makes it so)",
        )
    }
}

fn darkens(mut d: Diagnostic) -> Diagnostic {
    d.message += "; the light is rendered as given and darkens what it reaches";
    d
}
