//! `Lights`: the ambient light and point lights; the lights of later homeworks are named as not
//! supported yet.
//!
//! ```json
//! "Lights": {"AmbientLight": "r g b",
//!            "PointLight": [{"_id": "1", "Position": "x y z", "Intensity": "r g b", "Transformations": "t1"}]}
//! ```
//! A negative intensity is rendered as written (it darkens), with a warning.

use super::values::elements;
use super::{Ctx, Transforms};
use crate::light::Light;
use crate::scene::tree::Node;
use glam::Vec3;

impl Ctx {
    pub(super) fn lights(&mut self, scene: &Node, transforms: &Transforms) -> (Vec3, Vec<Light>) {
        let mut lights = Vec::new();
        let Some(ls) = scene.get("Lights") else { return (Vec3::ZERO, lights) };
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
                let d = self.diag(
                    node.get("Intensity"),
                    &format!("{path}.Intensity"),
                    "negative intensity; the light is rendered as given and darkens what it reaches",
                );
                self.warn(d);
            }
            lights.push(Light::Point { position, intensity });
        }
        for key in ["AreaLight", "DirectionalLight", "SpotLight", "SphericalDirectionalLight"] {
            self.unsupported(ls, "Lights", key, key);
        }
        (ambient, lights)
    }
}
