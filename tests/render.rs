//! End-to-end renders of small scenes of our own with answers we can work out by hand.

use glint::image::RgbImage;
use glint::render::{Quantize, render};
use glint::scene::{GeometryCache, build, load};
use std::path::Path;

fn render_scene(path: &str) -> RgbImage {
    let desc = load::load_file(&Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).unwrap();
    let (scene, _) = build(&desc, &GeometryCache::new()).unwrap();
    render(&scene, 0, &Default::default(), &|_| {}).0.to_rgb8(Quantize::Truncate)
}

#[test]
fn background_ambient_and_direct_light_where_expected() {
    let img = render_scene("tests/scenes/two_spheres_small.json");
    assert_eq!((img.width, img.height), (64, 64));
    // Top corner: nothing there but the background.
    assert_eq!(img.get(0, 0), [10, 20, 30]);
    // Centre: the red sphere's top-facing front, lit from above: ambient 10 plus diffuse.
    let c = img.get(32, 30);
    assert!(c[0] > 10 && c[1] == 0 && c[2] == 0, "{c:?}");
    // Below it: the big green sphere (ground). The red sphere's shadow falls just behind it as
    // seen from the camera (rows 39-41 of column 32: the light at (0,4,0) through the centre
    // (0,0,-5) meets the ground at z = -6.9), where only the ambient term (10) remains.
    let shadow = img.get(32, 40);
    let lit = img.get(32, 63);
    assert_eq!(shadow, [0, 10, 0], "shadowed ground");
    assert!(lit[1] > 10, "lit ground {lit:?}");
}

#[test]
fn same_image_whatever_the_thread_count() {
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let a = one.install(|| render_scene("examples/showcase.json"));
    let three = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap();
    let b = three.install(|| render_scene("examples/showcase.json"));
    assert_eq!(a, b);
}

#[test]
fn the_bundled_example_renders_every_material() {
    let img = render_scene("examples/showcase.json");
    // Something of every kind is visible: count distinct colours as a cheap sanity check.
    let mut colours: Vec<[u8; 3]> = img.data.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    colours.sort_unstable();
    colours.dedup();
    assert!(colours.len() > 1000, "{} colours", colours.len());
}

/// The debug integrators, chosen like `--integrator`: each shows what the first hit is made of.
#[test]
fn debug_integrators_show_normals_albedo_and_occlusion() {
    use glint::integrator::Integrator;
    use glint::render::{RenderOptions, render_with};
    let desc =
        load::load_file(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes/two_spheres_small.json")).unwrap();
    let (scene, _) = build(&desc, &GeometryCache::new()).unwrap();
    let view = |integrator| {
        let opts = RenderOptions { integrator: Some(integrator), spp: Some(16), ..Default::default() };
        render_with(&scene, 0, &opts, &|_| {}).0.to_rgb8(Quantize::Truncate)
    };
    let normal = view(Integrator::Normal);
    // Nothing hit: black (not the background colour).
    assert_eq!(normal.get(0, 0), [0, 0, 0]);
    // The red sphere's centre faces the camera (+z): (0.5, 0.5, 1) * 255.
    let n = normal.get(32, 32);
    assert!(n[0].abs_diff(127) <= 8 && n[1].abs_diff(127) <= 12 && n[2] >= 250, "{n:?}");
    // The red sphere's diffuse reflectance is (1, 0, 0); the ground's (0, 1, 0).
    let albedo = view(Integrator::Albedo);
    assert_eq!((albedo.get(32, 32), albedo.get(32, 63), albedo.get(0, 0)), ([255, 0, 0], [0, 255, 0], [0, 0, 0]));
    let ao = view(Integrator::AmbientOcclusion);
    // Open sky above the top of the red sphere; below it, where it nearly touches the ground,
    // both hide much of each other's sky.
    // (16 directions per pixel: rows 26-27 measured 239 and 223 of 255, rows 36-38 79, 63, 127.)
    let (top, bottom, ground) = (ao.get(32, 27)[0], ao.get(32, 37)[0], ao.get(32, 38)[0]);
    assert!(top > 190, "top of the sphere: {top}");
    assert!(bottom < 110 && ground < 170, "bottom {bottom}, ground {ground}");
}

/// Pixels that differ from the median of their 3x3 neighbourhood by more than 30 levels in some
/// channel: the isolated dark or bright dots of shadow acne (edges and smooth gradients have
/// their own side's value as median).
fn isolated_outliers(img: &RgbImage) -> usize {
    let (w, h) = (img.width as usize, img.height as usize);
    let mut n = 0;
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let odd = (0..3).any(|c| {
                let mut v: Vec<i32> =
                    (0..9).map(|k| img.get((x + k % 3 - 1) as u32, (y + k / 3 - 1) as u32)[c] as i32).collect();
                v.sort_unstable();
                (img.get(x as u32, y as u32)[c] as i32 - v[4]).abs() > 30
            });
            n += odd as usize;
        }
    }
    n
}

/// Issue 22: a room of mirror planes placed by rotations, translations and a `1 -1 1` scaling,
/// spheres inside (one an ellipsoid under a mirroring transform) and three point lights, with
/// the course's ShadowRayEpsilon 1e-3, far from the origin (50 000 units, where an ulp of a
/// coordinate is 4e-3). Secondary rays left 1e-3 off the surface started inside it: 1,115
/// isolated dark or bright pixels of 40,000. The same room at the origin has 8 (reflections of
/// sphere rims one pixel wide), and so must this one.
#[test]
fn no_shadow_acne_far_from_the_origin() {
    let img = render_scene("tests/scenes/mirror_room_far.json");
    let n = isolated_outliers(&img);
    assert!(n <= 30, "{n} isolated outlier pixels");
}

/// A `replace_background` image the size of the film shows each texel in its pixel, at any
/// number of samples: the background is looked up once per pixel, not per sample (the course's
/// galactica_dynamic reference, at 100 samples, has the 1-sample background texel for texel).
#[test]
fn a_background_image_is_looked_up_once_per_pixel() {
    use glint::image::png::write_png;
    let dir = std::env::temp_dir().join(format!("glint-background-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (w, h) = (6u32, 4u32);
    let mut texture = RgbImage::new(w, h);
    for (i, v) in texture.data.iter_mut().enumerate() {
        *v = (i * 37 % 251) as u8;
    }
    write_png(&dir.join("sky.png"), &texture).unwrap();
    let scene = format!(
        r#"{{"Scene": {{
        "Cameras": {{"Camera": {{"_id": "1", "Position": "0 0 0", "Gaze": "0 0 -1", "Up": "0 1 0",
            "NearPlane": "-1.5 1.5 -1 1", "NearDistance": "1", "ImageResolution": "{w} {h}",
            "NumSamples": "16", "ImageName": "sky_out.png"}}}},
        "Textures": {{"Images": {{"Image": {{"_id": "1", "_data": "sky.png"}}}},
            "TextureMap": {{"_id": "1", "_type": "image", "ImageId": "1", "DecalMode": "replace_background",
                "Interpolation": "bilinear"}}}},
        "Materials": {{"Material": {{"_id": "1", "DiffuseReflectance": "1 1 1"}}}},
        "VertexData": {{"_data": "0 0 100"}},
        "Objects": {{"Sphere": {{"_id": "1", "Material": "1", "Center": "1", "Radius": "1"}}}}
    }}}}"#
    );
    let file = dir.join("sky.json");
    std::fs::write(&file, scene).unwrap();
    let desc = load::load_file(&file).unwrap();
    let (scene, _) = build(&desc, &GeometryCache::new()).unwrap();
    let img = render(&scene, 0, &Default::default(), &|_| {}).0.to_rgb8(Quantize::Truncate);
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(img, texture);
}
