//! The path tracer against answers known in closed form: a furnace (a closed diffuse box of
//! albedo `a` that emits `Le` everywhere on its inside, the camera in it) sees
//! `Le * (1 + a + ... + a^D)` with `MaxRecursionDepth` D, one term more with next-event
//! estimation (the last surface still samples the lights), and `Le / (1 - a)` with Russian
//! roulette. Every
//! estimator (uniform or importance sampling, with and without next-event estimation, either MIS
//! heuristic, splitting, Russian roulette) must converge to it within three standard errors.

use glam::Vec3;
use glint::film::Film;
use glint::integrator::Integrator;
use glint::integrator::path::{Mis, PathParams};
use glint::render::{RenderOptions, render_with};
use glint::scene::{GeometryCache, build, load};
use std::path::Path;

/// The six faces of the box from `lo` to `hi`, two triangles each (three vertices apiece),
/// counter-clockwise seen from inside when `inward` (their normals point into the box), else
/// from outside.
fn box_faces(lo: Vec3, hi: Vec3, inward: bool) -> Vec<Vec3> {
    let mut vertices = Vec::new();
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let corner = |a: f32, b: f32| {
                let mut p = lo;
                p[axis] = if sign > 0.0 { hi[axis] } else { lo[axis] };
                p[u] = lo[u] + a * (hi[u] - lo[u]);
                p[v] = lo[v] + b * (hi[v] - lo[v]);
                p
            };
            let [p00, p10, p11, p01] = [corner(0., 0.), corner(1., 0.), corner(1., 1.), corner(0., 1.)];
            for mut t in [[p00, p10, p11], [p00, p11, p01]] {
                // Positive when the normal points out of the box.
                let outward = (t[1] - t[0]).cross(t[2] - t[0])[axis] * sign;
                if (inward && outward > 0.0) || (!inward && outward < 0.0) {
                    t.swap(1, 2);
                }
                vertices.extend(t);
            }
        }
    }
    vertices
}

/// The box [-1, 1]^3 as a LightMesh whose faces all face inwards, diffuse albedo `albedo` (the
/// course's default model has no 1/pi: kd = albedo / pi), radiance 1.
fn furnace(albedo: f32, depth: u32) -> String {
    let vertices = box_faces(Vec3::splat(-1.0), Vec3::ONE, true);
    let data: Vec<String> = vertices.iter().map(|p| format!("{} {} {}", p.x, p.y, p.z)).collect();
    let faces: Vec<String> = (1..=vertices.len()).map(|i| i.to_string()).collect();
    format!(
        r#"{{"Scene": {{"MaxRecursionDepth": "{depth}",
        "Cameras": {{"Camera": {{"_id": "1", "Position": "0 0 0", "Gaze": "0 0 -1", "Up": "0 1 0",
            "NearPlane": "-1 1 -1 1", "NearDistance": "1", "ImageResolution": "16 16", "ImageName": "furnace.exr"}}}},
        "Materials": {{"Material": {{"_id": "1", "DiffuseReflectance": "{kd} {kd} {kd}"}}}},
        "VertexData": {{"_data": "{data}"}},
        "Objects": {{"LightMesh": {{"_id": "1", "Material": "1", "Radiance": "1 1 1", "Faces": {{"_data": "{faces}"}}}}}}}}}}"#,
        kd = albedo / std::f32::consts::PI,
        data = data.join("  "),
        faces = faces.join(" "),
    )
}

/// Mean and standard error of the pixels (each an independent estimate of the same radiance).
fn render_mean(scene_json: &str, params: PathParams, spp: u32) -> (f64, f64) {
    let film = render_film(scene_json, params, spp);
    let values: Vec<f64> = film.pixels.iter().map(|p| f64::from(p.x + p.y + p.z) / 3.0).collect();
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

fn estimators() -> Vec<(&'static str, PathParams)> {
    let p = PathParams::default();
    let nee = PathParams { next_event: true, ..p };
    let nee_is = PathParams { importance: true, ..nee };
    vec![
        ("uniform", p),
        ("importance", PathParams { importance: true, ..p }),
        ("nee", nee),
        ("nee + importance", nee_is),
        ("nee + importance + mis power", PathParams { mis: Mis::Power, ..nee_is }),
        ("nee + uniform + mis balance", PathParams { mis: Mis::Balance, ..nee }),
        ("nee + importance, splitting 4", PathParams { splitting: 4, ..nee_is }),
    ]
}

fn assert_converges(name: &str, (mean, se): (f64, f64), expected: f64) {
    let tolerance = 3.0 * se + 1e-4 * expected;
    assert!(
        (mean - expected).abs() <= tolerance,
        "{name}: {mean:.5} +- {se:.5}, expected {expected:.5} (off by {:.1} standard errors)",
        (mean - expected).abs() / se.max(1e-12)
    );
}

#[test]
fn every_estimator_converges_in_the_furnace() {
    let (a, depth) = (0.5f64, 3);
    let scene = furnace(a as f32, depth);
    for (name, params) in estimators() {
        let terms = if params.next_event { depth + 1 } else { depth };
        let expected: f64 = (0..=terms).map(|k| a.powi(k as i32)).sum();
        assert_converges(name, render_mean(&scene, params, 16), expected);
    }
}

/// The furnace with its walls as two emitters (the first 18 triangles and the last 18): the
/// same radiance everywhere, so the same answer, for next-event estimation that samples one of
/// the two lights per vertex (`SampleOneLight`).
fn furnace_of_two_lights(albedo: f32, depth: u32) -> String {
    let scene = furnace(albedo, depth);
    let start = scene.find(r#""LightMesh": {"#).expect("the emitter");
    let mesh = |faces: std::ops::RangeInclusive<u32>| {
        let faces: Vec<String> = faces.map(|i| i.to_string()).collect();
        let id = if faces[0] == "1" { 1 } else { 2 };
        format!(
            r#"{{"_id": "{id}", "Material": "1", "Radiance": "1 1 1", "Faces": {{"_data": "{}"}}}}"#,
            faces.join(" ")
        )
    };
    format!(r#"{}"LightMesh": [{}, {}]}}}}}}"#, &scene[..start], mesh(1..=18), mesh(19..=36))
}

#[test]
fn sampling_one_light_per_vertex_converges_in_the_furnace() {
    let (a, depth) = (0.5f64, 3);
    let scene = furnace_of_two_lights(a as f32, depth);
    let expected: f64 = (0..=depth + 1).map(|k| a.powi(k as i32)).sum();
    let mut tried = 0;
    for (name, params) in estimators().into_iter().filter(|(_, p)| p.next_event) {
        let one = PathParams { one_light: true, ..params };
        assert_converges(&format!("{name}, one light"), render_mean(&scene, one, 16), expected);
        // The two emitters' light summed as one: the same furnace.
        assert_converges(&format!("{name}, both lights"), render_mean(&scene, params, 16), expected);
        tried += 1;
    }
    assert_eq!(tried, 5);
    // Under Russian roulette, with MIS.
    let rr = PathParams { russian_roulette: true, one_light: true, ..PathParams::RECOMMENDED };
    assert_converges("recommended, one light", render_mean(&furnace_of_two_lights(0.6, 2), rr, 16), 1.0 / (1.0 - 0.6));
}

/// A diffuse floor (y = 0) under a small box of light (x, z in [-0.25, 0.25], y in [1, 1.5]) that
/// emits from its six outer faces, seen from the side: most points see only some of its faces.
fn floor_under_a_light_box() -> String {
    let tris = box_faces(Vec3::new(-0.25, 1.0, -0.25), Vec3::new(0.25, 1.5, 0.25), false);
    let floor = [Vec3::new(-4., 0., -4.), Vec3::new(-4., 0., 4.), Vec3::new(4., 0., 4.), Vec3::new(4., 0., -4.)];
    let data: Vec<String> = tris.iter().chain(&floor).map(|p| format!("{} {} {}", p.x, p.y, p.z)).collect();
    let faces: Vec<String> = (1..=tris.len()).map(|i| i.to_string()).collect();
    format!(
        r#"{{"Scene": {{"MaxRecursionDepth": "2",
        "Cameras": {{"Camera": {{"_id": "1", "Position": "0 1.2 3", "Gaze": "0 -0.45 -1", "Up": "0 1 0",
            "NearPlane": "-1 1 -1 1", "NearDistance": "1", "ImageResolution": "24 24", "ImageName": "box.exr"}}}},
        "Materials": {{"Material": [{{"_id": "1", "DiffuseReflectance": "0 0 0"}}, {{"_id": "2", "DiffuseReflectance": "0.2 0.2 0.2"}}]}},
        "VertexData": {{"_data": "{data}"}},
        "Objects": {{"Mesh": {{"_id": "1", "Material": "2", "Faces": {{"_data": "37 38 39 37 39 40"}}}},
            "LightMesh": {{"_id": "1", "Material": "1", "Radiance": "5 5 5", "Faces": {{"_data": "{faces}"}}}}}}}}}}"#,
        data = data.join("  "),
        faces = faces.join(" "),
    )
}

/// The scene `json` rendered by the path tracer with `params` at `spp` samples per pixel.
fn render_film(json: &str, params: PathParams, spp: u32) -> Film {
    let desc = load::load_bytes(json.as_bytes(), Path::new("test.json")).expect("loads");
    let (scene, _) = build(&desc, &GeometryCache::new()).expect("builds");
    let opts = RenderOptions { integrator: Some(Integrator::Path(params)), spp: Some(spp), ..Default::default() };
    render_with(&scene, 0, &opts, &|_| {}).0
}

/// That two renders of one scene estimate the same image: their pixels' differences average to
/// zero within three standard errors (and the scene is lit).
fn assert_same_mean(what: &str, a: &Film, b: &Film) {
    let d: Vec<f64> =
        a.pixels.iter().zip(&b.pixels).map(|(a, b)| f64::from(a.x + a.y + a.z - b.x - b.y - b.z) / 3.0).collect();
    let n = d.len() as f64;
    let mean = d.iter().sum::<f64>() / n;
    let se = (d.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt();
    let level = b.pixels.iter().map(|p| f64::from(p.x)).sum::<f64>() / n;
    assert!(level > 0.01, "the floor is lit: {level}");
    assert!(mean.abs() <= 3.0 * se + 1e-4 * level, "{what}: the renders differ by {mean} +- {se} (level {level})");
}

/// With MIS, small emitting meshes are sampled over their faces turned to the point (without, by
/// area over the whole mesh): both estimate the same image. The pixels' differences between the
/// two renders must average to zero within three standard errors.
#[test]
fn light_boxes_sampled_by_their_facing_sides_keep_the_mean() {
    let scene = floor_under_a_light_box();
    let nee_is = PathParams { next_event: true, importance: true, ..Default::default() };
    let area = render_film(&scene, nee_is, 256);
    for mis in [Mis::Power, Mis::Balance] {
        assert_same_mean(&format!("{mis:?}"), &render_film(&scene, PathParams { mis, ..nee_is }, 256), &area);
    }
}

/// A diffuse ceiling (y = 1.5, facing down) with a box of light hanging from it (x, z in [-0.25,
/// 0.25], y in [1, 1.5]), seen from below at MaxRecursionDepth 0: every visible vertex is a
/// path's last, and the ceiling beside the box is lit by its side faces from close by.
fn ceiling_with_a_light_box() -> String {
    let scene = floor_under_a_light_box();
    let scene = scene.replace("-4 0 -4  -4 0 4  4 0 4  4 0 -4", "-4 1.5 -4  4 1.5 -4  4 1.5 4  -4 1.5 4");
    let scene = scene
        .replace(r#""Position": "0 1.2 3", "Gaze": "0 -0.45 -1""#, r#""Position": "0 0.2 1.2", "Gaze": "0 1 -0.9""#);
    scene.replace(r#""MaxRecursionDepth": "2""#, r#""MaxRecursionDepth": "0""#)
}

/// With MIS the last vertex of a path also draws its model's direction, so that its light
/// samples are weighed against it: a light box's samples grow as `1 / d^2` near it, and counted
/// in full there they are fireflies. The mean stays; the ceiling beside a light box has a
/// fraction of the squared error that the light samples alone leave.
#[test]
fn the_last_vertex_weighs_its_light_samples_with_mis() {
    let scene = ceiling_with_a_light_box();
    assert!(scene.contains("1.5 -4"), "the ceiling replaced the floor");
    let nee_is = PathParams { next_event: true, importance: true, ..Default::default() };
    let mis = PathParams { mis: Mis::Power, ..nee_is };
    assert_same_mean("MIS at the last vertex", &render_film(&scene, mis, 64), &render_film(&scene, nee_is, 64));
    // The noise of each at 4 spp: its squared error against a render of many samples.
    let reference = render_film(&scene, nee_is, 1024);
    let error = |film: &Film| {
        let d = film.pixels.iter().zip(&reference.pixels).map(|(a, b)| f64::from((a.x - b.x).powi(2)));
        d.sum::<f64>() / film.pixels.len() as f64
    };
    let (alone, weighed) = (error(&render_film(&scene, nee_is, 4)), error(&render_film(&scene, mis, 4)));
    assert!(weighed < 0.5 * alone, "squared error at 4 spp: {weighed} with MIS, {alone} with light samples alone");
}

/// A diffuse floor (y = 0) and a diffuse back wall (z = -1) under the course's square area light
/// (edge 1, 0.4 above the floor, tilted): with MIS its light samples take only their share, and
/// the directions drawn for the floor's and the wall's reflection model that cross the square
/// bring the rest. Both must estimate what next-event estimation alone does: the pixels'
/// differences between the renders must average to zero within three standard errors. (Without
/// the second share the power heuristic's render is 14% darker, four standard errors.)
#[test]
fn square_area_lights_keep_the_mean_with_mis() {
    let scene = r#"{"Scene": {"MaxRecursionDepth": "2",
        "Cameras": {"Camera": {"_id": "1", "Position": "0 1.2 3", "Gaze": "0 -0.45 -1", "Up": "0 1 0",
            "NearPlane": "-1 1 -1 1", "NearDistance": "1", "ImageResolution": "24 24", "ImageName": "square.exr"}},
        "Lights": {"AreaLight": {"_id": "1", "Position": "0 0.4 0", "Normal": "0.3 -1 0.2", "Size": "1", "Radiance": "5 5 5"}},
        "Materials": {"Material": {"_id": "1", "DiffuseReflectance": "0.2 0.2 0.2"}},
        "VertexData": {"_data": "-4 0 -4  -4 0 4  4 0 4  4 0 -4  -4 0 -1  4 0 -1  4 4 -1  -4 4 -1"},
        "Objects": {"Mesh": {"_id": "1", "Material": "1", "Faces": {"_data": "1 2 3 1 3 4 5 6 7 5 7 8"}}}}}"#;
    let nee_is = PathParams { next_event: true, importance: true, ..Default::default() };
    let alone = render_film(scene, nee_is, 256);
    for params in [
        PathParams { mis: Mis::Power, ..nee_is },
        PathParams { mis: Mis::Balance, ..nee_is },
        PathParams { mis: Mis::Power, importance: false, ..nee_is },
    ] {
        assert_same_mean(&format!("{params:?}"), &render_film(scene, params, 256), &alone);
    }
}

#[test]
fn russian_roulette_converges_to_the_infinite_sum() {
    let a = 0.6f64;
    // MaxRecursionDepth is not a limit under Russian roulette (the course's references).
    let scene = furnace(a as f32, 2);
    let expected = 1.0 / (1.0 - a);
    for (name, params) in estimators() {
        for min_depth in [0, 3] {
            let params = PathParams { russian_roulette: true, min_depth, ..params };
            assert_converges(&format!("{name} + rr from {min_depth}"), render_mean(&scene, params, 16), expected);
        }
    }
}

#[test]
fn a_wrong_estimator_would_fail() {
    // The test can fail: the same furnace with a different albedo than the scene's.
    let scene = furnace(0.5, 3);
    let (mean, se) = render_mean(&scene, PathParams { next_event: true, importance: true, ..Default::default() }, 16);
    let wrong: f64 = (0..=4).map(|k| 0.52f64.powi(k)).sum();
    assert!((mean - wrong).abs() > 3.0 * se, "{mean} +- {se} cannot tell albedo 0.5 from 0.52");
}

/// The firefly clamp (`--clamp`): no camera sample brighter than the bound, so no pixel is; a
/// bound above every sample changes nothing.
#[test]
fn the_firefly_clamp_bounds_every_sample_and_only_when_reached() {
    use glint::integrator::Options;
    let desc = load::load_bytes(furnace(0.5, 3).as_bytes(), Path::new("furnace.json")).expect("loads");
    let (scene, _) = build(&desc, &GeometryCache::new()).expect("builds");
    let film = |clamp| {
        let opts = RenderOptions {
            integrator: Some(Integrator::Path(PathParams { russian_roulette: true, ..PathParams::default() })),
            spp: Some(16),
            trace: Options { clamp, ..Default::default() },
            ..Default::default()
        };
        render_with(&scene, 0, &opts, &|_| {}).0
    };
    let free = film(None);
    assert_eq!(film(Some(1e30)).pixels, free.pixels);
    let clamped = film(Some(1.5));
    assert!(clamped.pixels.iter().all(|p| p.max_element() <= 1.5 + 1e-5));
    let mean = |f: &glint::render::Film| f.pixels.iter().map(|p| p.x).sum::<f32>() / f.pixels.len() as f32;
    // Unclamped, the furnace's 2 (Le / (1 - a)); clamped at 1.5, less.
    assert!(mean(&free) > 1.8 && mean(&clamped) < 1.5, "{} {}", mean(&free), mean(&clamped));
}

/// The furnace with a glass sphere in front of the camera: a dielectric that absorbs nothing is
/// invisible in a uniform radiance field, so every estimator still sees `Le / (1 - a)`; with a
/// Phong lobe on the glass (the course's Cornell boxes) the sphere reflects more than it
/// receives, but paths trapped inside it must not gain weight without bound (Russian roulette
/// never stops a path of weight above 1).
fn furnace_with_glass(albedo: f32, lobe: f32) -> String {
    let glass = format!(
        r#"{{"_id": "2", "_type": "dielectric", "RefractionIndex": "1.5", "AbsorptionCoefficient": "0 0 0",
            "DiffuseReflectance": "0 0 0", "SpecularReflectance": "{lobe} {lobe} {lobe}", "PhongExponent": "20"}}"#
    );
    let scene = furnace(albedo, 2);
    let plain = scene.find(r#"{"_id": "1", "DiffuseReflectance""#).expect("the box's material");
    let end = plain + scene[plain..].find('}').unwrap() + 1;
    let scene = format!("{}[{}, {glass}]{}", &scene[..plain], &scene[plain..end], &scene[end..]);
    // The sphere's centre is a 37th vertex, after the box's 36.
    let data = scene.find(r#""VertexData": {"_data": ""#).expect("the vertices") + r#""VertexData": {"_data": ""#.len();
    let end = data + scene[data..].find('"').unwrap();
    let scene = format!("{}  0 0 -0.6{}", &scene[..end], &scene[end..]);
    let scene = scene.replacen(
        r#""Objects": {"#,
        r#""Objects": {"Sphere": {"_id": "1", "Material": "2", "Center": "37", "Radius": "0.4"}, "#,
        1,
    );
    assert!(scene.contains("Sphere") && scene.contains("0 0 -0.6"), "{scene}");
    scene
}

#[test]
fn glass_keeps_the_furnace_and_trapped_paths_stay_bounded() {
    let a = 0.5f64;
    let nee_is = PathParams { next_event: true, importance: true, russian_roulette: true, ..Default::default() };
    for (name, params) in
        [("importance + rr", PathParams { next_event: false, ..nee_is }), ("nee + importance + rr", nee_is)]
    {
        let clear = furnace_with_glass(a as f32, 0.0);
        assert_converges(&format!("{name}, clear glass"), render_mean(&clear, params, 16), 1.0 / (1.0 - a));
        // With the lobe: brighter than the furnace, but by a bounded amount (before paths
        // inside the glass went on by its lobe, some pixels reached 1e20).
        let glossy = furnace_with_glass(a as f32, 0.3);
        let desc = load::load_bytes(glossy.as_bytes(), Path::new("furnace.json")).expect("loads");
        let (scene, _) = build(&desc, &GeometryCache::new()).expect("builds");
        let opts = RenderOptions { integrator: Some(Integrator::Path(params)), spp: Some(64), ..Default::default() };
        let (film, _) = render_with(&scene, 0, &opts, &|_| {});
        let brightest = film.pixels.iter().map(|p| p.max_element()).fold(0.0f32, f32::max);
        assert!(brightest < 20.0, "{name}: a pixel of {brightest} behind glass with a lobe");
    }
}
