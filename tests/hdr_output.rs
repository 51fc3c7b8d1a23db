//! HW5 output through the binary: an EXR image name with Tonemap entries writes the linear EXR
//! and one tone-mapped PNG per entry; `glint tonemap` re-develops the EXR into the same PNG.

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
