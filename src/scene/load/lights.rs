//! `Lights`: the ambient light, point lights and square area lights; the lights of later homeworks
//! are named as not supported yet.
//!
//! ```json
//! "Lights": {"AmbientLight": "r g b",
//!            "PointLight": [{"_id": "1", "Position": "x y z", "Intensity": "r g b", "Transformations": "t1"}],
//!            "AreaLight": {"_id": "1", "Position": "x y z", "Normal": "x y z", "Size": "edge", "Radiance": "r g b"}}
//! ```
//! An area light's `Radiance` may be spelled `Intensity` (older XML scenes). A negative intensity or radiance is rendered as written (it darkens), with a warning; an area
//! light with a zero normal or a size that is not positive is an error.

use super::values::elements;
use super::{Ctx, Transforms};
use crate::error::Diagnostic;
use crate::light::{AreaLight, Light, PointLight};
use crate::scene::tree::Node;
use glam::Vec3;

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
        for key in ["DirectionalLight", "SpotLight", "SphericalDirectionalLight"] {
            self.unsupported(ls, "Lights", key, key);
        }
        (ambient, lights)
    }
}

fn darkens(mut d: Diagnostic) -> Diagnostic {
    d.message += "; the light is rendered as given and darkens what it reaches";
    d
}
