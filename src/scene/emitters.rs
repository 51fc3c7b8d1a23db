//! The lights of emissive objects (`LightMesh`, `LightSphere`): made by `build` from each
//! emitter's geometry as placed in the world, after the scene file's own lights (the `k`-th
//! emitter is light `lights.len() + k`, which its material's [`crate::material::Emitter`] names).

use super::build::similarity_scale;
use super::desc::{EmitterShape, SceneDesc};
use crate::error::{Diagnostic, Error, Result};
use crate::geometry::mesh::Mesh;
use crate::geometry::transform::Transform;
use crate::light::{Light, MeshLight, SphereLight};
use glam::{DMat3, DVec3};
use std::sync::Arc;

/// One light per emitter of `desc`, in order; `meshes` are the built geometries of
/// `desc.geometries`.
pub(super) fn emitter_lights(desc: &SceneDesc, meshes: &[Arc<Mesh>]) -> Result<Vec<Light>> {
    let fail = |origin: &str, message: &str| {
        Error::Scene(vec![Diagnostic {
            file: desc.file.clone(),
            loc: None,
            path: origin.to_string(),
            message: message.to_string(),
            help: None,
        }])
    };
    let mut lights = Vec::with_capacity(desc.emitters.len());
    for e in &desc.emitters {
        let light = match e.shape {
            EmitterShape::Mesh(i) => {
                let m = &desc.meshes[i];
                let mesh = &meshes[m.geometry];
                let x = m.world_from_object;
                // Normals go to the world by the inverse transpose (a mirroring transform keeps
                // the front that hits see, as the geometry does).
                let normal_x = DMat3::from_mat4(x).inverse().transpose();
                let triangles = mesh.tris.iter().map(|t| {
                    let [a, b, c] = t.map(|k| mesh.positions[k as usize].as_dvec3());
                    let n = normal_x * (b - a).cross(c - a);
                    let w = |p: DVec3| x.transform_point3(p).as_vec3();
                    ([w(a), w(b), w(c)], n.normalize_or_zero().as_vec3())
                });
                let light = MeshLight::new(triangles, e.radiance)
                    .ok_or_else(|| fail(&e.origin, "the light mesh has no area to emit from"))?;
                Light::Mesh(Arc::new(light))
            }
            EmitterShape::Sphere(i) => {
                let s = &desc.spheres[i];
                let light = match similarity_scale(&s.world_from_object) {
                    Some(k) => SphereLight {
                        center: s.world_from_object.transform_point3(s.center.as_dvec3()).as_vec3(),
                        radius: (s.radius as f64 * k) as f32,
                        transform: None,
                        radiance: e.radiance,
                    },
                    None => SphereLight {
                        center: s.center,
                        radius: s.radius,
                        transform: Some(
                            Transform::from_dmat4(s.world_from_object)
                                .ok_or_else(|| fail(&e.origin, "the composed transformation is singular"))?,
                        ),
                        radiance: e.radiance,
                    },
                };
                Light::Sphere(light)
            }
        };
        lights.push(light);
    }
    Ok(lights)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::GeometryCache;
    use crate::scene::load::load_bytes;
    use glam::Vec3;

    #[test]
    fn emitters_become_lights_after_the_files_own() {
        let scene = r#"{"Scene": {
            "Cameras": {"Camera": {"_id": "1", "Position": "0 0 5", "Gaze": "0 0 -1", "Up": "0 1 0",
                "NearPlane": "-1 1 -1 1", "NearDistance": "1", "ImageResolution": "8 8", "ImageName": "x.png"}},
            "Lights": {"PointLight": {"_id": "1", "Position": "0 3 0", "Intensity": "1 1 1"}},
            "Materials": {"Material": {"_id": "1", "DiffuseReflectance": "1 1 1"}},
            "VertexData": {"_data": "0 0 0  1 0 0  1 1 0  0 1 0  0 0 2"},
            "Transformations": {"Scaling": {"_id": "1", "_data": "1 2 1"}},
            "Objects": {
                "Mesh": {"_id": "1", "Material": "1", "Faces": {"_data": "1 2 3"}},
                "LightMesh": {"_id": "1", "Material": "1", "Radiance": "5 5 5", "Faces": {"_data": "1 2 3  1 3 4"}},
                "LightSphere": [{"_id": "1", "Material": "1", "Center": "5", "Radius": "0.5", "Radiance": "2 2 2"},
                                {"_id": "2", "Material": "1", "Center": "5", "Radius": "0.5", "Radiance": "3 3 3",
                                 "Transformations": "s1"}]}}}"#;
        let desc = load_bytes(scene.as_bytes(), std::path::Path::new("emit.json")).expect("loads");
        assert_eq!(desc.emitters.len(), 3);
        let (scene, _) = crate::scene::build(&desc, &GeometryCache::new()).expect("builds");
        assert_eq!(scene.lights.len(), 4);
        let Light::Mesh(m) = &scene.lights[1] else { panic!("{:?}", scene.lights[1]) };
        assert_eq!((m.area, m.radiance, m.triangle_count()), (1.0, Vec3::splat(5.0), 2));
        let Light::Sphere(s) = &scene.lights[2] else { panic!() };
        assert_eq!((s.center, s.radius, s.transform), (Vec3::new(0.0, 0.0, 2.0), 0.5, None));
        let Light::Sphere(s) = &scene.lights[3] else { panic!() };
        assert!(s.transform.is_some(), "a non-uniform scaling keeps the sphere in its own space");
        // Each emitter's material names its light; the plain mesh's does not.
        let emitters: Vec<_> = scene.materials.iter().filter_map(|m| m.emitter).collect();
        assert_eq!(emitters.iter().map(|e| e.light).collect::<Vec<_>>(), [1, 2, 3]);
        assert_eq!(emitters[0].radiance, Vec3::splat(5.0));
        assert!(scene.materials[0].emitter.is_none());
    }
}
