//! AOVs as files: one OpenEXR file per AOV (the values as they are: normals in [-1, 1], depth in
//! scene units, ids as numbers with -1 for none) and a PNG beside it to look at, both named after
//! the camera's image: `NAME.normal.exr`, `NAME.normal.png`, ...; visibility one pair per light,
//! `NAME.visibility-1.exr` for the scene's first light.
//!
//! PNG views: normal `(n + 1) / 2`; depth from white (near) to black (far, and no hit); albedo
//! `kd`; uv `(u, v, 0)` of the fractional parts; object and material ids a colour per id (black
//! for none); path black (background), grey (direct), white (specular first); visibility white
//! (lit), black (shadowed), dark blue (light behind the surface), dark grey (no direct light).

use super::{Aov, AovFrame, PathClass, Visibility, palette};
use crate::film::Film;
use crate::image::{ImageError, RgbImage, write_exr, write_png};
use glam::Vec3;
use std::path::{Path, PathBuf};

/// One AOV image: the suffix of its files (`normal`, `visibility-1`), its values and its view.
pub struct AovImage {
    pub suffix: String,
    pub values: Film,
    pub view: RgbImage,
}

/// The images of `aov` (one, or one per light for visibility).
pub fn aov_images(frame: &AovFrame, aov: Aov) -> Vec<AovImage> {
    let (w, h) = (frame.width, frame.height);
    let image = |suffix: String, values: Vec<Vec3>, view: Vec<[u8; 3]>| AovImage {
        suffix,
        values: Film { width: w, height: h, pixels: values },
        view: RgbImage { width: w, height: h, data: view.concat() },
    };
    let id = |v: &Option<u32>| Vec3::splat(v.map_or(-1.0, |k| k as f32));
    let id_view = |v: &Option<u32>| v.map_or([0; 3], palette);
    let to8 = |v: Vec3| v.to_array().map(|c| (c * 255.0).round().clamp(0.0, 255.0) as u8);
    match aov {
        Aov::Normal => vec![image(
            "normal".into(),
            frame.normal.clone(),
            frame.normal.iter().map(|&n| if n == Vec3::ZERO { [0; 3] } else { to8((n + Vec3::ONE) * 0.5) }).collect(),
        )],
        Aov::Depth => {
            let far = frame.depth.iter().copied().filter(|d| d.is_finite()).fold(0.0f32, f32::max).max(1e-6);
            let values = frame.depth.iter().map(|&d| Vec3::splat(if d.is_finite() { d } else { -1.0 })).collect();
            let view = frame
                .depth
                .iter()
                .map(|&d| if d.is_finite() { to8(Vec3::splat(1.0 - 0.9 * d / far)) } else { [0; 3] })
                .collect();
            vec![image("depth".into(), values, view)]
        }
        Aov::Albedo => {
            vec![image("albedo".into(), frame.albedo.clone(), frame.albedo.iter().map(|&a| to8(a)).collect())]
        }
        Aov::Uv => {
            let values: Vec<Vec3> = frame.uv.iter().map(|uv| uv.extend(0.0)).collect();
            let view = values.iter().map(|v| to8(v.fract().with_z(0.0))).collect();
            vec![image("uv".into(), values, view)]
        }
        Aov::Object => vec![image(
            "object".into(),
            frame.object.iter().map(id).collect(),
            frame.object.iter().map(id_view).collect(),
        )],
        Aov::Material => vec![image(
            "material".into(),
            frame.material.iter().map(id).collect(),
            frame.material.iter().map(id_view).collect(),
        )],
        Aov::Path => {
            let level = |p: &PathClass| match p {
                PathClass::Background => 0.0,
                PathClass::Direct => 0.5,
                PathClass::Specular => 1.0,
            };
            let values = frame.path.iter().map(|p| Vec3::splat(level(p))).collect();
            vec![image("path".into(), values, frame.path.iter().map(|p| to8(Vec3::splat(level(p)))).collect())]
        }
        Aov::Visibility => frame
            .visibility
            .iter()
            .enumerate()
            .map(|(l, mask)| {
                let (values, view) = mask
                    .iter()
                    .map(|v| match v {
                        Visibility::None => (Vec3::splat(-1.0), [40, 40, 40]),
                        Visibility::Lit => (Vec3::ONE, [255; 3]),
                        Visibility::Shadowed => (Vec3::ZERO, [0; 3]),
                        Visibility::Away => (Vec3::splat(0.5), [20, 30, 110]),
                    })
                    .unzip();
                image(format!("visibility-{}", l + 1), values, view)
            })
            .collect(),
    }
}

/// Writes the EXR and PNG files of `aovs` beside `image` (a camera's output file): returns the
/// files written.
pub fn write_aovs(image: &Path, frame: &AovFrame, aovs: &[Aov]) -> Result<Vec<PathBuf>, ImageError> {
    let stem = image.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let mut written = Vec::new();
    for &aov in aovs {
        for img in aov_images(frame, aov) {
            let exr = image.with_file_name(format!("{stem}.{}.exr", img.suffix));
            write_exr(&exr, &img.values)?;
            let png = image.with_file_name(format!("{stem}.{}.png", img.suffix));
            write_png(&png, &img.view)?;
            written.extend([exr, png]);
        }
    }
    Ok(written)
}
