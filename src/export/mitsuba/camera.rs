//! Cameras and renderers for Mitsuba 3: a course camera becomes a `perspective` sensor (a
//! `thinlens` one with an aperture), its renderer the scene's integrator.
//!
//! - Orientation: `to_world` `lookat` from the camera's position along its gaze (`-w`) with its
//!   `v` as up (a `matrix` for a left-handed camera, whose `u` is mirrored). Mitsuba's camera `+x`
//!   is the image's left, so the matrix's first column is `-u`.
//! - Field of view: the horizontal one of the near plane (`fov_axis` `x`,
//!   `2 atan((r - l) / (2 d))`); an off-centre near plane shifts the principal point by
//!   `((r + l) / (2 (r - l)), -(t + b) / (2 (t - b)))` of the film. Mitsuba's pixels are square:
//!   a near plane of another aspect than the image is named in a warning.
//! - Film: `hdrfilm` of the image's size, RGB, box filter (glint's default); sampler
//!   `independent` with `sample_count` the camera's samples, given as the parameter `spp` (so
//!   `mitsuba -D spp=N` changes it).
//! - Renderer: the path tracer (`Integrator::Path`) becomes `path` with `max_depth` =
//!   `MaxRecursionDepth + 1` (Mitsuba counts the camera segment), one more with next-event
//!   estimation (glint's last vertex still samples the lights, so the longest path is
//!   `MaxRecursionDepth + 2` segments; the Cornell box's converged renders differ by 7% in mean
//!   luminance with one segment less, 1.7% with it), or -1 (unbounded) with Russian
//!   roulette, which starts at `rr_depth` = `MinRecursionDepth + 1`; without it `rr_depth` is
//!   `max_depth` (no roulette). Mitsuba's `path` always samples lights and weighs by MIS, so the
//!   course's estimators without next-event estimation differ in noise (and in which lights count:
//!   see [`integrator`]). A ray-traced (Whitted) camera becomes `direct`, warned: Whitted's mirror
//!   and refraction recursion is not followed.

use super::xml::{Element, num};
use crate::camera::{Aperture, Camera};
use crate::integrator::{Integrator, PathParams};
use glam::{Mat4, Vec4};

/// The sensor of `cam`; `near` and `far` are the clipping distances, `warn` takes what does not
/// map exactly.
pub fn sensor(cam: &Camera, (near, far): (f32, f32), warn: &mut dyn FnMut(String)) -> Element {
    let [l, r, b, t] = cam.near_plane;
    let d = cam.near_distance;
    let (w, h) = (cam.width.max(1) as f32, cam.height.max(1) as f32);
    let fov = (2.0 * ((r - l) / (2.0 * d)).atan()).to_degrees();
    let plane_aspect = (r - l) / (t - b);
    if ((plane_aspect - w / h) / (w / h)).abs() > 1e-3 {
        warn(format!(
            "the near plane's aspect {plane_aspect} is not the image's {}: Mitsuba's pixels are square, \
             the vertical field of view follows the horizontal one",
            w / h
        ));
    }
    let offset = ((r + l) / (2.0 * (r - l)), -(t + b) / (2.0 * (t - b)));
    let thin = cam.aperture_size > 0.0;
    let mut s = Element::plugin("sensor", if thin { "thinlens" } else { "perspective" })
        .string("fov_axis", "x")
        .float("fov", fov)
        .float("near_clip", near)
        .float("far_clip", far);
    if offset.0.abs() > 1e-6 || offset.1.abs() > 1e-6 {
        if thin {
            warn("an off-centre near plane on a thin-lens camera: Mitsuba's thinlens has no principal point offset; the near plane is centred".into());
        } else {
            s = s.float("principal_point_offset_x", offset.0).float("principal_point_offset_y", offset.1);
        }
    }
    if thin {
        s = s.float("aperture_radius", 0.5 * cam.aperture_size).float("focus_distance", cam.focus_distance);
        if cam.aperture == Aperture::Square {
            warn(format!(
                "the course's square lens (edge {}) is exported as Mitsuba's disk of that diameter",
                cam.aperture_size
            ));
        }
    }
    s = s.child(to_world(cam));
    let film = Element::plugin("film", "hdrfilm")
        .integer("width", cam.width as i64)
        .integer("height", cam.height as i64)
        .string("pixel_format", "rgb")
        .child(Element::plugin("rfilter", "box"));
    let sampler = Element::plugin("sampler", "independent").integer_param("sample_count", "spp");
    s.child(sampler).child(film)
}

/// The camera's placement: `lookat` for a right-handed camera, else its matrix.
fn to_world(cam: &Camera) -> Element {
    let x = Element::new("transform").attr("name", "to_world");
    // Right-handed: u = v x w, which is what lookat rebuilds from the gaze and up.
    if cam.v.cross(cam.w).dot(cam.u) > 0.0 {
        let look = Element::new("lookat")
            .attr("origin", super::xml::triple(cam.position))
            .attr("target", super::xml::triple(cam.position - cam.w))
            .attr("up", super::xml::triple(cam.v));
        return x.child(look);
    }
    let m = Mat4::from_cols((-cam.u).extend(0.0), cam.v.extend(0.0), (-cam.w).extend(0.0), cam.position.extend(1.0));
    x.child(Element::new("matrix").attr("value", matrix_text(&m)))
}

/// A matrix as Mitsuba reads it: 16 numbers, row by row.
pub fn matrix_text(m: &Mat4) -> String {
    let rows: [Vec4; 4] = [m.row(0), m.row(1), m.row(2), m.row(3)];
    rows.iter().flat_map(|r| r.to_array()).map(num).collect::<Vec<_>>().join(" ")
}

/// What the scene holds that decides how a renderer maps (lights only next-event estimation
/// finds).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LightKinds {
    /// Point, spot, directional or square area lights: not geometry.
    pub non_geometric: bool,
}

/// The integrator of `cam` with the scene's `max_recursion_depth`.
pub fn integrator(
    integrator: Integrator,
    max_recursion_depth: u32,
    lights: LightKinds,
    warn: &mut dyn FnMut(String),
) -> Element {
    match integrator {
        Integrator::Path(p) => path(&p, max_recursion_depth, lights, warn),
        Integrator::Whitted => {
            warn("a ray-traced (Whitted) camera is exported as Mitsuba's direct integrator: Whitted recursion is approximated (no mirror, conductor or refraction bounces; emission and direct light only)".into());
            Element::plugin("integrator", "direct")
        }
        other => {
            warn(format!("glint's {} view has no Mitsuba twin: exported as the direct integrator", other.name()));
            Element::plugin("integrator", "direct")
        }
    }
}

fn path(p: &PathParams, max_recursion_depth: u32, lights: LightKinds, warn: &mut dyn FnMut(String)) -> Element {
    let max_depth = if p.russian_roulette { -1 } else { max_recursion_depth as i64 + 1 + p.next_event as i64 };
    let rr_depth = if p.russian_roulette { p.min_depth as i64 + 1 } else { max_depth };
    if !p.next_event && lights.non_geometric {
        warn("without NextEventEstimation glint's path tracer ignores point, spot, directional and square area lights (the course's rule); Mitsuba's path integrator always samples them".into());
    }
    if p.splitting > 1 {
        warn(format!(
            "SplittingFactor {} has no Mitsuba twin (the expected image is the same; raise spp instead)",
            p.splitting
        ));
    }
    Element::plugin("integrator", "path")
        .comment(format!("glint: PathTracing, RendererParams \"{}\"", p.flags()))
        .integer("max_depth", max_depth)
        .integer("rr_depth", rr_depth.max(1))
}

/// Near and far clipping distances for a scene of extent `size` (the diagonal of everything,
/// cameras included): glint clips nothing.
pub fn clip_range(size: f32) -> (f32, f32) {
    let size = if size.is_finite() && size > 0.0 { size } else { 1.0 };
    (size * 1e-6, size * 10.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn camera(plane: [f32; 4], left: bool) -> Camera {
        Camera::new("x.exr".into(), (200, 100), Vec3::new(1.0, 2.0, 3.0), -Vec3::Z, Vec3::Y, plane, 1.0, left)
            .expect("camera")
    }

    fn floats(e: &Element) -> Vec<(String, String)> {
        e.children.iter().filter(|c| c.name == "float").map(|c| (c.attrs[0].1.clone(), c.attrs[1].1.clone())).collect()
    }

    #[test]
    fn the_horizontal_fov_and_the_principal_point() {
        let mut warnings = Vec::new();
        let s = sensor(&camera([-1.0, 1.0, -0.5, 0.5], false), (0.1, 10.0), &mut |w| warnings.push(w));
        let f = floats(&s);
        assert_eq!(f[0], ("fov".into(), num(90.0)));
        assert!(f.iter().all(|(k, _)| !k.starts_with("principal")));
        assert!(warnings.is_empty(), "{warnings:?}");
        // Shifted right by a quarter of the width and up by a quarter of the height.
        let s = sensor(&camera([-1.0, 3.0, -0.5, 1.5], false), (0.1, 10.0), &mut |w| warnings.push(w));
        let f = floats(&s);
        assert!(f.contains(&("principal_point_offset_x".into(), num(0.25))), "{f:?}");
        assert!(f.contains(&("principal_point_offset_y".into(), num(-0.25))), "{f:?}");
        // A near plane of another aspect is named.
        sensor(&camera([-1.0, 1.0, -1.0, 1.0], false), (0.1, 10.0), &mut |w| warnings.push(w));
        assert_eq!(warnings.len(), 1);
    }

    #[test]
    fn mirrored_bases_get_a_matrix() {
        let mut cam = camera([-2.0, 2.0, -1.0, 1.0], false);
        let s = sensor(&cam, (0.1, 10.0), &mut |_| {});
        let x = s.children.iter().find(|c| c.name == "transform").expect("to_world");
        assert_eq!(x.children[0].name, "lookat");
        assert_eq!(x.children[0].attrs[1].1, "1, 2, 2", "the target is one unit along the gaze");
        cam.u = -cam.u;
        let s = sensor(&cam, (0.1, 10.0), &mut |_| {});
        let x = s.children.iter().find(|c| c.name == "transform").expect("to_world");
        assert_eq!(x.children[0].name, "matrix");
        // Camera +x (image left) is -u = +x for a mirrored camera looking down -z.
        assert_eq!(x.children[0].attrs[0].1, "1 0 0 1 0 1 0 2 0 0 -1 3 0 0 0 1");
    }

    #[test]
    fn path_depths() {
        let mut warnings = Vec::new();
        let mut p = PathParams { next_event: true, ..PathParams::default() };
        let lights = LightKinds { non_geometric: true };
        let ints = |e: &Element| e.children.iter().map(|c| c.attrs[1].1.clone()).collect::<Vec<_>>();
        // With NEE the last of 3 bounces' vertices samples the lights: 5 segments; without, 4.
        let e = integrator(Integrator::Path(p), 3, lights, &mut |w| warnings.push(w));
        assert_eq!(ints(&e), ["5", "5"]);
        let e = integrator(Integrator::Path(PathParams::default()), 3, LightKinds { non_geometric: false }, &mut |w| {
            warnings.push(w)
        });
        assert_eq!(ints(&e), ["4", "4"]);
        p.russian_roulette = true;
        p.min_depth = 2;
        let e = integrator(Integrator::Path(p), 3, lights, &mut |w| warnings.push(w));
        assert_eq!(ints(&e), ["-1", "3"]);
        assert!(warnings.is_empty());
        p.next_event = false;
        integrator(Integrator::Path(p), 3, lights, &mut |w| warnings.push(w));
        integrator(Integrator::Whitted, 3, lights, &mut |w| warnings.push(w));
        assert_eq!(warnings.len(), 2);
    }
}
