//! HW5 through the binary: an EXR image name with Tonemap entries writes the linear EXR and one
//! tone-mapped PNG per entry; `glint tonemap` re-develops the EXR into the same PNG; environment
//! lights (an EXR map) light surfaces and are what escaping rays see.

use std::path::PathBuf;
use std::process::Command;

fn glint() -> Command {
    Command::new(env!("CARGO_BIN_EXE_glint"))
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("glint-hdr-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn exr_with_tonemaps_writes_a_png_per_entry_and_tonemap_redevelops_it() {
    let dir = temp_dir("render");
    let scene = dir.join("lit.json");
    std::fs::write(
        &scene,
        r#"{"Scene": {
  "Cameras": {"Camera": {"_id": "1", "Position": "0 0 0", "Gaze": "0 0 -1", "Up": "0 1 0",
     "NearPlane": "-1 1 -1 1", "NearDistance": "1", "ImageResolution": "16 16", "ImageName": "lit.exr",
     "Tonemap": [{"TMO": "Photographic", "TMOOptions": "0.18 1", "Saturation": "1.0", "Gamma": "2.2"},
                 {"TMO": "Photographic", "TMOOptions": "0.5 0", "Gamma": "2.2", "Extension": "_bright.png"}]}},
  "Lights": {"AmbientLight": "1 1 1",
             "DirectionalLight": {"_id": "1", "Direction": "0 0 -1", "Radiance": "2 2 2"},
             "SpotLight": {"_id": "1", "Position": "0 0 0", "Direction": "0 0 -1", "Intensity": "50 40 30",
                           "CoverageAngle": "60", "FalloffAngle": "30"}},
  "Materials": {"Material": {"_id": "1", "AmbientReflectance": "0.1 0.1 0.1", "DiffuseReflectance": "0.8 0.5 0.3"}},
  "Objects": {"Sphere": {"_id": "1", "Material": "1", "Center": "1", "Radius": "2.5"}},
  "VertexData": {"_data": "0 0 -3"}
}}"#,
    )
    .unwrap();
    let out = dir.join("out");
    let r = glint().args(["render", "--quiet"]).arg(&scene).arg("-o").arg(&out).output().unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let mut names: Vec<String> =
        std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    assert_eq!(names, ["lit.exr", "lit.png", "lit_bright.png"]);
    // The first entry's PNG is what glint tonemap makes of the EXR with the same settings.
    let again = dir.join("again.png");
    let r = glint()
        .arg("tonemap")
        .arg(out.join("lit.exr"))
        .arg("-o")
        .arg(&again)
        .args(["--key", "0.18", "--burn", "1", "--gamma", "2.2"])
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(std::fs::read(&again).unwrap(), std::fs::read(out.join("lit.png")).unwrap());
    // The brighter key gives a different image; the lit sphere (filling the view) is not black.
    assert_ne!(std::fs::read(out.join("lit_bright.png")).unwrap(), std::fs::read(out.join("lit.png")).unwrap());
    let img = glint::image::read_png(&out.join("lit.png")).unwrap();
    assert!(img.get(8, 8).iter().any(|&v| v > 50), "{:?}", img.get(8, 8));
    // A non-PNG output is refused as a usage error.
    let r = glint().arg("tonemap").arg(out.join("lit.exr")).args(["-o", "x.exr"]).output().unwrap();
    assert_eq!(r.status.code(), Some(2));
}

/// A scene under a uniform sky of radiance 1 (`sky.exr`): a sphere of `material` filling the
/// middle of a 24 x 24 view, the corners seeing the sky.
fn sky_scene(dir: &std::path::Path, name: &str, material: &str, sampler: &str) -> PathBuf {
    let film = glint::render::Film { width: 16, height: 8, pixels: vec![glam::Vec3::ONE; 128] };
    glint::image::write_exr(&dir.join("sky.exr"), &film).unwrap();
    let scene = dir.join(format!("{name}.json"));
    let text = format!(
        r#"{{"Scene": {{
  "Cameras": {{"Camera": {{"_id": "1", "Position": "0 0 0", "Gaze": "0 0 -1", "Up": "0 1 0",
     "NearPlane": "-0.5 0.5 -0.5 0.5", "NearDistance": "1", "ImageResolution": "24 24", "ImageName": "{name}.exr",
     "NumSamples": "64"}}}},
  "Textures": {{"Images": {{"Image": {{"_id": "1", "_data": "sky.exr"}}}}}},
  "Lights": {{"SphericalDirectionalLight": {{"_id": "1", "ImageId": "1"{sampler}}}}},
  "Materials": {{"Material": {material}}},
  "Objects": {{"Sphere": {{"_id": "1", "Material": "1", "Center": "1", "Radius": "1"}}}},
  "VertexData": {{"_data": "0 0 -4"}}
}}}}"#
    );
    std::fs::write(&scene, text).unwrap();
    scene
}

/// Under a uniform sky of radiance 1 a white diffuse surface reflects `kd * E = pi` (the course's
/// Blinn-Phong has no 1/pi) whichever way the environment is sampled; a mirror shows the sky.
#[test]
fn environment_lights_light_surfaces_and_are_seen_by_rays_that_escape() {
    let dir = temp_dir("env");
    let diffuse =
        r#"{"_id": "1", "AmbientReflectance": "0 0 0", "DiffuseReflectance": "1 1 1", "SpecularReflectance": "0 0 0"}"#;
    let mirror = r#"{"_id": "1", "_type": "mirror", "DiffuseReflectance": "0 0 0", "SpecularReflectance": "0 0 0", "MirrorReflectance": "1 1 1"}"#;
    let cases = [
        ("uniform", diffuse, r#", "Sampler": "uniform""#, std::f32::consts::PI),
        ("cosine", diffuse, r#", "Sampler": "cosine""#, std::f32::consts::PI),
        ("importance", diffuse, "", std::f32::consts::PI),
        ("mirror", mirror, "", 1.0),
    ];
    for (name, material, sampler, expected) in cases {
        let scene = sky_scene(&dir, name, material, sampler);
        let out = dir.join("out");
        let r = glint().args(["render", "--quiet", "--strict"]).arg(&scene).arg("-o").arg(&out).output().unwrap();
        assert!(r.status.success(), "{name}: {}", String::from_utf8_lossy(&r.stderr));
        let film = glint::image::read_exr(&out.join(format!("{name}.exr"))).unwrap();
        // The sphere covers the middle 8 x 8 pixels (its silhouette spans about 10 of 24).
        let mut mean = 0.0;
        for y in 8..16 {
            for x in 8..16 {
                mean += film.get(x, y).x / 64.0;
            }
        }
        assert!((mean - expected).abs() < 0.02 * expected, "{name}: mean {mean}, expected {expected}");
        assert_eq!(film.get(0, 0), glam::Vec3::ONE, "{name}: a camera ray that escapes sees the sky");
    }
}
