//! `Cameras`: one image per camera, checked so that it can be rendered and written.
//!
//! ```json
//! "Cameras": {"Camera": [{"_id": "1", "Position": "x y z", "Gaze": "x y z", "Up": "x y z",
//!   "NearPlane": "left right bottom top", "NearDistance": "1", "ImageResolution": "800 800",
//!   "ImageName": "a.png", "NumSamples": "1", "_handedness": "right", "Transformations": "r1",
//!   "ApertureSize": "0", "FocusDistance": "1"},                  // a square lens of that edge; 0: pinhole
//!  {"_id": "2", "_type": "lookAt", "Position": "...", "GazePoint": "x y z", "FovY": "45", "Up": "...",
//!   "NearDistance": "1", "ImageResolution": "...", "ImageName": "b.png"}]}
//! ```
//! A `lookAt` camera may give `Gaze` (a direction) instead of `GazePoint`, and `NearPlane` may
//! carry a fifth number (both seen in course XML files; warned). `Renderer`,
//! `RendererParams`, `SplittingFactor` and `MinRecursionDepth` choose the camera's renderer (see
//! `renderer`).
//!
//! `Tonemap` (one, or a list in 2025 scenes) is read into [`Camera::tonemaps`]:
//! `{"TMO": "Photographic", "TMOOptions": "key burn%", "Saturation": "1.0", "Gamma": "2.2",
//! "Extension": "_phot.png"}`; a missing `TMOOptions` is key 0.18 and burn 1, a missing burn 0,
//! `Saturation` 1 and `Gamma` 2.2. `TMO` is `Photographic`, `Filmic` or `ACES` (any case; the
//! 2025 curves take the same options, see [`crate::develop::Curve`]); another is warned and skipped. Refused:
//! a key or gamma that is not positive, a burn outside [0, 100].
//! Refused: no camera; a resolution that is not two whole numbers from 1 to [`MAX_RESOLUTION`],
//! or whose buffers would need more than [`MAX_FILM_BYTES`]; a zero gaze, an up vector that is zero
//! or parallel to the gaze; a near plane of zero width or height; a non-positive near distance; a
//! sample count outside 1 to [`MAX_SAMPLES`]; a negative aperture or a focus distance that is not
//! positive; an image name with no file name. Warned: an image
//! name with directory parts (only its file name is used, inside the output directory) or without
//! `.png`, and two cameras writing the same file.

use super::values::{abbreviate, elements};
use super::{Ctx, R, Transforms};
use crate::camera::Camera;
use crate::develop::{CameraTonemap, Photographic, Tonemap};
use crate::image::output_file_name;
use crate::scene::tree::{Node, Value};
use glam::{DMat4, Vec3};
use std::collections::HashMap;

/// Largest width or height accepted.
pub const MAX_RESOLUTION: u32 = 65536;

/// Bytes a render holds per pixel at its peak (see `render::render_with`): the tiles' filtered
/// sums (16, f32 RGB + weight), the film's sums (16), the f32 RGB film (12), and the 8-bit image
/// written (3), rounded up for tile margins. Keep it in step with the renderer.
pub const FILM_BYTES_PER_PIXEL: u64 = 48;

/// Largest image buffers glint allocates for one camera (16 GiB); larger renders are refused.
pub const MAX_FILM_BYTES: u64 = 16 << 30;

/// Largest `NumSamples` accepted (256 x 256; the course scenes use up to 900).
pub const MAX_SAMPLES: u32 = 1 << 16;

/// Memory the buffers of a `width` x `height` render need.
pub fn film_bytes(width: u32, height: u32) -> u64 {
    u64::from(width) * u64::from(height) * FILM_BYTES_PER_PIXEL
}

/// A number for messages: plain when moderate, in exponent notation when tiny or huge.
fn short(v: f32) -> String {
    if v == 0.0 || (1e-4..1e6).contains(&v.abs()) { format!("{v}") } else { format!("{v:e}") }
}

/// A byte count for people: `512 B`, `3.2 MiB`, `22.6 GiB`.
pub fn format_bytes(n: u64) -> String {
    const UNITS: [&str; 5] = ["B", "KiB", "MiB", "GiB", "TiB"];
    let mut v = n as f64;
    let mut unit = 0;
    while v >= 1024.0 && unit + 1 < UNITS.len() {
        v /= 1024.0;
        unit += 1;
    }
    if unit == 0 { format!("{n} B") } else { format!("{v:.1} {}", UNITS[unit]) }
}

impl Ctx {
    pub(super) fn cameras(&mut self, scene: &Node, transforms: &Transforms) -> Vec<Camera> {
        let mut out = Vec::new();
        if scene.get("Cameras").is_some_and(|c| c.value != Value::Null) {
            let Some(_) = self.section(scene, "Cameras", "\"Camera\": {...} or a list of them") else { return out };
        }
        let Some(cs) = scene.get("Cameras").filter(|c| c.value != Value::Null) else {
            let d = self.diag(Some(scene), "Scene", "the scene has no cameras").with_help(
                "add Cameras.Camera with Position, Gaze, Up, NearPlane, NearDistance, ImageResolution, ImageName",
            );
            self.errors.push(d);
            return out;
        };
        self.check_keys(cs, "Cameras", &["Camera"]);
        let list = elements(cs, "Cameras", "Camera");
        if list.is_empty() {
            let d = self.diag(Some(cs), "Cameras", "no Camera element");
            self.errors.push(d);
        }
        // File name written -> the camera that writes it first.
        let mut written: HashMap<String, String> = HashMap::new();
        for (node, path) in list {
            let c = self.camera(scene, node, &path, transforms);
            let Some(c) = self.keep(c) else { continue };
            if let Ok(name) = output_file_name(&c.image_name) {
                if let Some(first) = written.get(&name.file_name) {
                    let d = self.diag(
                        node.get("ImageName"),
                        &format!("{path}.ImageName"),
                        format!("{} is also written by {first}; this image replaces it", name.file_name),
                    );
                    self.warn(d);
                } else {
                    written.insert(name.file_name, path);
                }
            }
            out.push(c);
        }
        out
    }

    fn camera(&mut self, scene: &Node, node: &Node, path: &str, transforms: &Transforms) -> R<Camera> {
        self.check_keys(
            node,
            path,
            &[
                "_id",
                "_type",
                "_handedness",
                "Position",
                "Gaze",
                "GazePoint",
                "FovY",
                "Up",
                "NearPlane",
                "NearDistance",
                "ImageResolution",
                "ImageName",
                "NumSamples",
                "Transformations",
                "ApertureSize",
                "FocusDistance",
                "Tonemap",
                "Renderer",
                "RendererParams",
                "SplittingFactor",
                "MinRecursionDepth",
            ],
        );
        let size = self.resolution(node, path)?;
        let image_name = self.image_name(node, path)?;
        let position = self.vec3(node, path, "Position")?;
        let up = self.vec3(node, path, "Up")?;
        let near_distance = match node.get("NearDistance") {
            Some(n) => {
                let d = self.f64_of(n, &format!("{path}.NearDistance"))? as f32;
                if d <= 0.0 {
                    return Err(self.diag(
                        Some(n),
                        &format!("{path}.NearDistance"),
                        format!("the near distance must be positive, found {d}"),
                    ));
                }
                d
            }
            None => 1.0,
        };
        let look_at = match node.get("_type") {
            Some(t) => {
                let ty = self.text(t, &format!("{path}._type"))?.trim();
                match ty.to_ascii_lowercase().as_str() {
                    "lookat" => true,
                    "" | "simple" => false,
                    _ => {
                        return Err(self
                            .diag(
                                Some(t),
                                &format!("{path}._type"),
                                format!("unknown camera type \"{}\"", abbreviate(ty)),
                            )
                            .with_help("accepted: lookAt (GazePoint and FovY), or no _type (Gaze and NearPlane)"));
                    }
                }
            }
            None => false,
        };
        let (gaze, near_plane) = if look_at {
            let gaze = match (node.get("GazePoint"), node.get("Gaze")) {
                (None, Some(g)) => {
                    // Some 2022 files (hw6 directLighting) write the direction as Gaze.
                    let d = self.diag(
                        Some(g),
                        &format!("{path}.Gaze"),
                        "a lookAt camera with Gaze and no GazePoint: Gaze is used as the direction",
                    );
                    self.warn(d.with_help("a lookAt camera looks at its GazePoint"));
                    self.vec3_of(g, &format!("{path}.Gaze"))?
                }
                _ => {
                    let point = self.vec3(node, path, "GazePoint")?;
                    self.check_gaze_point(node, path, position, point);
                    point - position
                }
            };
            let fovy = self.f64_of(self.require(node, path, "FovY")?, &format!("{path}.FovY"))? as f32;
            if !(fovy > 0.0 && fovy < 180.0) {
                return Err(self.diag(
                    node.get("FovY"),
                    &format!("{path}.FovY"),
                    format!("field of view must be between 0 and 180 degrees, found {fovy}"),
                ));
            }
            (gaze, Camera::look_at_near_plane(fovy, near_distance, size))
        } else {
            let np = self.require(node, path, "NearPlane")?;
            let npath = format!("{path}.NearPlane");
            let v = match self.numbers(np, &npath, Some(4)) {
                Ok(v) => v,
                // Some years' files carry a fifth number; the first four are the plane.
                Err(e) => match self.numbers(np, &npath, None) {
                    Ok(v) if v.len() == 5 => {
                        let d = self.diag(
                            Some(np),
                            &npath,
                            format!(
                                "NearPlane has a fifth number ({}); it is ignored and the first four are used",
                                v[4]
                            ),
                        );
                        self.warn(d.with_help("NearPlane is \"left right bottom top\""));
                        v
                    }
                    _ => return Err(e),
                },
            };
            let [l, r, b, t] = [v[0] as f32, v[1] as f32, v[2] as f32, v[3] as f32];
            if l == r || b == t {
                let which = if l == r { "width (left = right)" } else { "height (bottom = top)" };
                return Err(self.diag(Some(np), &npath, format!("the near plane has zero {which}")));
            }
            if !(r - l).is_finite() || !(t - b).is_finite() {
                return Err(self.diag(Some(np), &npath, "the near plane is too large for 32-bit floats"));
            }
            if l > r || b > t {
                let d = self.diag(
                    Some(np),
                    &npath,
                    format!(
                        "{} is greater than {}; the image is mirrored",
                        if l > r { "left" } else { "bottom" },
                        if l > r { "right" } else { "top" }
                    ),
                );
                self.warn(d.with_help("NearPlane is \"left right bottom top\""));
            }
            (self.vec3(node, path, "Gaze")?, [l, r, b, t])
        };
        let m = self.transform_of(node, path, transforms)?;
        let (position, gaze, up) = if m == DMat4::IDENTITY {
            (position, gaze, up)
        } else {
            let p = m.transform_point3(position.as_dvec3()).as_vec3();
            (p, m.transform_vector3(gaze.as_dvec3()).as_vec3(), m.transform_vector3(up.as_dvec3()).as_vec3())
        };
        if !(position.is_finite() && gaze.is_finite() && up.is_finite()) {
            return Err(self.diag(Some(node), path, "the camera's transformation moves it out of 32-bit float range"));
        }
        let left = match node.get("_handedness") {
            Some(h) => {
                let hpath = format!("{path}._handedness");
                match self.text(h, &hpath)?.trim().to_ascii_lowercase().as_str() {
                    "left" => true,
                    "right" | "" => false,
                    other => {
                        let d = self.diag(
                            Some(h),
                            &hpath,
                            format!("unknown handedness \"{}\"; the camera is right-handed", abbreviate(other)),
                        );
                        self.warn(d.with_help("accepted: left, right"));
                        false
                    }
                }
            }
            None => false,
        };
        let gaze_key = if look_at { "GazePoint" } else { "Gaze" };
        let (gaze_node, gaze_path) = (node.get(gaze_key), format!("{path}.{gaze_key}"));
        let mut cam =
            Camera::new(image_name, size, position, gaze, up, near_plane, near_distance, left).ok_or_else(|| {
                if gaze == glam::Vec3::ZERO {
                    let what = if look_at { "GazePoint equals Position" } else { "Gaze is 0 0 0" };
                    self.diag(gaze_node, &gaze_path, format!("the gaze direction is zero ({what})"))
                } else if gaze.try_normalize().is_none() {
                    self.diag(gaze_node, &gaze_path, "the gaze direction is too small or too large for 32-bit floats")
                } else {
                    self.diag(
                        node.get("Up"),
                        &format!("{path}.Up"),
                        "Up is zero or parallel to the gaze direction, so the image has no orientation",
                    )
                    .with_help("give an Up that is not along the gaze, e.g. 0 1 0 for a camera looking along -z")
                }
            })?;
        // Tiny or huge near planes make directions whose length underflows or overflows f32.
        let (w, h) = (size.0 as f32, size.1 as f32);
        let corners = [(0.0, 0.0), (w, 0.0), (0.0, h), (w, h), (w * 0.5, h * 0.5)];
        if corners.iter().any(|&(x, y)| !cam.ray(x, y).d.is_normalized()) {
            let key = if node.get("NearDistance").is_some() { "NearDistance" } else { "NearPlane" };
            let [l, r, b, t] = cam.near_plane.map(short);
            return Err(self
                .diag(
                    node.get(key).or(Some(node)),
                    &format!("{path}.{key}"),
                    format!(
                        "the camera's rays cannot be computed in 32-bit floats: NearDistance {} with a near plane \
                         of {l} {r} {b} {t} is too small or too large",
                        short(cam.near_distance)
                    ),
                )
                .with_help("both are in scene units; a NearDistance of 1 with NearPlane -1 1 -1 1 is typical"));
        }
        if let Some(n) = self.opt_int(node, path, "NumSamples", 1, i64::from(MAX_SAMPLES))? {
            cam.samples = n as u32;
        }
        if let Some(n) = node.get("ApertureSize") {
            let a = self.f64_of(n, &format!("{path}.ApertureSize"))? as f32;
            if a < 0.0 {
                return Err(self.diag(
                    Some(n),
                    &format!("{path}.ApertureSize"),
                    format!("the aperture size must be 0 (a pinhole) or more, found {a}"),
                ));
            }
            cam.aperture_size = a;
        }
        if let Some(n) = node.get("FocusDistance") {
            let f = self.f64_of(n, &format!("{path}.FocusDistance"))? as f32;
            if f <= 0.0 {
                return Err(self.diag(
                    Some(n),
                    &format!("{path}.FocusDistance"),
                    format!("the focus distance must be positive, found {f}"),
                ));
            }
            cam.focus_distance = f;
        }
        cam.tonemaps = self.tonemaps(node, path)?;
        cam.integrator = self.renderer(scene, node, path)?;
        Ok(cam)
    }

    /// Warns when a `GazePoint` reads as a direction: of unit length, from a camera away from
    /// the origin, so that looking at it and looking along it are different views. The course's
    /// hw6 Cornell boxes are such files: a student renamed their `Gaze` and kept the numbers,
    /// and their references look along them (glint's renders match those only with `Gaze`).
    fn check_gaze_point(&mut self, node: &Node, path: &str, position: Vec3, point: Vec3) {
        let towards = (point - position).normalize_or_zero();
        if (point.length() - 1.0).abs() > 1e-4 || towards == Vec3::ZERO {
            return;
        }
        // The angle between looking at the point and looking along it.
        let degrees = towards.dot(point).clamp(-1.0, 1.0).acos().to_degrees();
        if degrees < 0.01 {
            return;
        }
        let d = self.diag(
            node.get("GazePoint"),
            &format!("{path}.GazePoint"),
            format!(
                "GazePoint has unit length, as a direction has: the camera looks at it as a point, a view \
                 {degrees:.2} degrees away from looking along it"
            ),
        );
        self.warn(d.with_help("if it is the direction the camera looks along, name it Gaze"));
    }

    /// Width and height, which must fit in memory.
    fn resolution(&self, node: &Node, path: &str) -> R<(u32, u32)> {
        let n = self.require(node, path, "ImageResolution")?;
        let rpath = format!("{path}.ImageResolution");
        let res = self.numbers(n, &rpath, Some(2))?;
        let max = f64::from(MAX_RESOLUTION);
        if res.iter().any(|&v| !(1.0..=max).contains(&v) || v.fract() != 0.0) {
            return Err(self
                .diag(
                    Some(n),
                    &rpath,
                    format!(
                        "resolution must be two whole numbers from 1 to {MAX_RESOLUTION}, found {} x {}",
                        res[0], res[1]
                    ),
                )
                .with_help("ImageResolution is \"width height\" in pixels"));
        }
        let (w, h) = (res[0] as u32, res[1] as u32);
        let need = film_bytes(w, h);
        if need > MAX_FILM_BYTES {
            return Err(self
                .diag(
                    Some(n),
                    &rpath,
                    format!(
                        "a {w} x {h} image needs {} of memory for its buffers; glint refuses renders over {}",
                        format_bytes(need),
                        format_bytes(MAX_FILM_BYTES)
                    ),
                )
                .with_help(format!(
                    "{FILM_BYTES_PER_PIXEL} bytes per pixel: the f32 film, its filtered sums and the 8-bit image"
                )));
        }
        Ok((w, h))
    }

    /// The image name as written; it must have a file name to write.
    fn tonemaps(&mut self, node: &Node, path: &str) -> R<Vec<CameraTonemap>> {
        let mut out = Vec::new();
        for (t, tpath) in elements(node, path, "Tonemap") {
            self.check_keys(t, &tpath, &["TMO", "TMOOptions", "Saturation", "Gamma", "Extension"]);
            let tmo = match t.get("TMO") {
                Some(n) => self.text(n, &format!("{tpath}.TMO"))?.trim().to_string(),
                None => "Photographic".to_string(),
            };
            let operator: fn(Photographic) -> Tonemap = match tmo.to_ascii_lowercase().as_str() {
                "photographic" => Tonemap::Photographic,
                "filmic" => Tonemap::Filmic,
                "aces" => Tonemap::Aces,
                _ => {
                    let d = self.diag(
                        t.get("TMO"),
                        &format!("{tpath}.TMO"),
                        format!("the tone map \"{}\" is not supported; ignored", abbreviate(&tmo)),
                    );
                    self.warn(d.with_help("glint tone maps with TMO Photographic, Filmic or ACES"));
                    continue;
                }
            };
            let mut p = Photographic::default();
            if let Some(n) = t.get("TMOOptions") {
                let opath = format!("{tpath}.TMOOptions");
                let text = self.text(n, &opath)?;
                let nums: Vec<Option<f32>> = text.split_ascii_whitespace().map(|w| w.parse().ok()).collect();
                match nums[..] {
                    [Some(key)] => (p.key, p.burn) = (key, 0.0),
                    [Some(key), Some(burn)] => (p.key, p.burn) = (key, burn),
                    _ => {
                        return Err(self
                            .diag(Some(n), &opath, format!("expected \"key burn%\", found \"{}\"", abbreviate(text)))
                            .with_help("for example \"0.18 1\": key 0.18, the brightest 1% of the pixels burn out"));
                    }
                }
                if !(p.key > 0.0 && p.key.is_finite()) {
                    return Err(self.diag(Some(n), &opath, format!("the key must be positive, found {}", p.key)));
                }
                if !(0.0..=100.0).contains(&p.burn) {
                    return Err(self.diag(
                        Some(n),
                        &opath,
                        format!("the burn percentage must be in [0, 100], found {}", p.burn),
                    ));
                }
            }
            if let Some(n) = t.get("Saturation") {
                p.saturation = self.f64_of(n, &format!("{tpath}.Saturation"))? as f32;
            }
            if let Some(n) = t.get("Gamma") {
                let gpath = format!("{tpath}.Gamma");
                p.gamma = self.f64_of(n, &gpath)? as f32;
                if !(p.gamma > 0.0 && p.gamma.is_finite()) {
                    return Err(self.diag(Some(n), &gpath, format!("the gamma must be positive, found {}", p.gamma)));
                }
            }
            let extension = match t.get("Extension") {
                Some(n) => {
                    let e = self.text(n, &format!("{tpath}.Extension"))?.trim();
                    if e.contains(['/', '\\']) || e.chars().any(char::is_control) {
                        return Err(self.diag(
                            Some(n),
                            &format!("{tpath}.Extension"),
                            format!("the extension \"{}\" is not part of a file name", abbreviate(e)),
                        ));
                    }
                    (!e.is_empty()).then(|| e.to_string())
                }
                None => None,
            };
            out.push(CameraTonemap { tonemap: operator(p), extension });
        }
        Ok(out)
    }

    fn image_name(&mut self, node: &Node, path: &str) -> R<String> {
        let n = self.require(node, path, "ImageName")?;
        let npath = format!("{path}.ImageName");
        let name = self.text(n, &npath)?.trim().to_string();
        let out = output_file_name(&name).map_err(|why| {
            self.diag(Some(n), &npath, format!("ImageName \"{}\" {why}", abbreviate(&name)))
                .with_help("give a file name such as image.png; it is written in the output directory")
        })?;
        let mut changes = Vec::new();
        if out.dropped_dirs {
            changes.push("has directory parts");
        }
        if out.changed_extension {
            changes.push("is not a .png, .exr, .hdr or .pfm");
        }
        if !changes.is_empty() {
            let d = self.diag(
                Some(n),
                &npath,
                format!(
                    "ImageName \"{}\" {}; the image is written as {} in the output directory",
                    abbreviate(&name),
                    changes.join(" and "),
                    out.file_name
                ),
            );
            self.warn(if out.changed_extension {
                d.with_help("glint writes .png (8-bit) and .exr, .hdr, .pfm (linear float) images")
            } else {
                d
            });
        }
        Ok(name)
    }
}
