//! A scene's features in a few words, for the report (`mirror`, `dielectric`, `PLY mesh`,
//! `instances`, `smooth shading`, `area light`, `16 spp`, ...): what a reader needs to guess
//! which part of the renderer an image exercises.

use crate::light::Light;
use crate::material::MaterialKind;
use crate::scene::desc::{GeometrySource, SceneDesc};
use glam::DMat4;

/// The features of `desc`, in a fixed order, without repeats.
pub fn scene_features(desc: &SceneDesc) -> Vec<String> {
    let mut f: Vec<String> = Vec::new();
    let mut add = |on: bool, name: &str| {
        if on {
            f.push(name.to_string());
        }
    };
    // Only the materials that something uses (objects' material fields index `materials`).
    let used: Vec<&crate::material::Material> = (desc.meshes.iter().map(|m| m.material))
        .chain(desc.spheres.iter().map(|s| s.material))
        .chain(desc.planes.iter().map(|p| p.material))
        .filter_map(|i| desc.materials.get(i as usize))
        .collect();
    let kinds = || used.iter().map(|m| m.kind);
    add(kinds().any(|k| matches!(k, MaterialKind::Mirror)), "mirror");
    add(kinds().any(|k| matches!(k, MaterialKind::Conductor { .. })), "conductor");
    add(kinds().any(|k| matches!(k, MaterialKind::Dielectric { .. })), "dielectric");
    add(used.iter().any(|m| m.roughness > 0.0), "glossy");
    add(!desc.spheres.is_empty(), "spheres");
    add(!desc.planes.is_empty(), "planes");
    let ply = desc.geometries.iter().filter(|g| matches!(g.source, GeometrySource::Ply(_))).count();
    add(ply < desc.geometries.len(), "triangle meshes");
    add(ply > 0, "PLY meshes");
    add(desc.meshes.len() > desc.geometries.len(), "instances");
    let smooth = desc.geometries.iter().any(|g| g.shading == crate::geometry::mesh::Shading::Smooth);
    add(smooth, "smooth shading");
    let transformed =
        desc.meshes.iter().map(|m| m.world_from_object).chain(desc.spheres.iter().map(|s| s.world_from_object));
    add(transformed.clone().any(|m| m != DMat4::IDENTITY), "transforms");
    let moving = desc.meshes.iter().map(|m| m.motion).chain(desc.spheres.iter().map(|s| s.motion));
    add(moving.clone().any(|v| v != glam::Vec3::ZERO), "motion blur");
    add(desc.lights.iter().any(|l| matches!(l, Light::Point { .. })), "point lights");
    add(desc.lights.iter().any(|l| matches!(l, Light::Area(_))), "area lights");
    add(desc.cameras.iter().any(|c| c.aperture_size > 0.0), "depth of field");
    add(desc.cameras.len() > 1, "several cameras");
    if let Some(spp) = desc.cameras.iter().map(|c| c.samples).max().filter(|&s| s > 1) {
        f.push(format!("{spp} spp"));
    }
    if desc.settings.max_recursion_depth > 0 && kinds().any(|k| k != MaterialKind::Plain) {
        f.push(format!("depth {}", desc.settings.max_recursion_depth));
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn features_of_a_small_scene() {
        let dir = std::env::temp_dir().join(format!("glint-features-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("s.json");
        let scene = r#"{"Scene": {
            "MaxRecursionDepth": "4",
            "Cameras": {"Camera": {"_id": "1", "Position": "0 0 1", "Gaze": "0 0 -1", "Up": "0 1 0",
                "NearPlane": "-1 1 -1 1", "NearDistance": "1", "ImageResolution": "4 4", "ImageName": "s.png"}},
            "Lights": {"PointLight": {"_id": "1", "Position": "0 0 5", "Intensity": "100 100 100"}},
            "Materials": {"Material": [{"_id": "1", "_type": "dielectric", "RefractionIndex": "1.5"},
                {"_id": "2", "_type": "mirror", "MirrorReflectance": "1 1 1"}]},
            "VertexData": "0 0 0 1 0 0 0 1 0",
            "Objects": {"Sphere": {"_id": "1", "Material": "2", "Center": "1", "Radius": "0.5"}}
        }}"#;
        std::fs::write(&file, scene).unwrap();
        let desc = crate::scene::load::load_file(&file).unwrap();
        // The unused dielectric is not a feature.
        assert_eq!(scene_features(&desc), ["mirror", "spheres", "point lights", "depth 4"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
