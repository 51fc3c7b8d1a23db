//! Multi-sampled renders: determinism whatever the thread count, seeds, and the error of each
//! sampler against a high-sample render at equal sample counts.

use glam::Vec3;
use glint::light::{AreaLight, Light};
use glint::render::{Film, RenderOptions, render_with};
use glint::sampling::SamplerKind;
use glint::sampling::filter::Filter;
use glint::scene::{GeometryCache, Scene, build, load};
use std::path::Path;

/// The bundled showcase, small, with depth of field and a square area light added.
fn scene(width: u32, height: u32) -> Scene {
    let desc = load::load_file(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/showcase.json")).unwrap();
    let (mut scene, _) = build(&desc, &GeometryCache::new()).unwrap();
    let cam = &mut scene.cameras[0];
    (cam.width, cam.height) = (width, height);
    cam.aperture_size = 0.25;
    cam.focus_distance = 7.0;
    let light = AreaLight::new(Vec3::new(0.0, 5.0, 2.0), -Vec3::Y, 2.0, Vec3::splat(3000.0)).unwrap();
    scene.lights.push(Light::Area(light));
    scene
}

fn render(scene: &Scene, opts: &RenderOptions, threads: usize) -> Film {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| render_with(scene, 0, opts, &|_| {}).0)
}

#[test]
fn same_bytes_for_one_and_two_threads_with_every_sampler_and_filter() {
    let s = scene(48, 30);
    for sampler in SamplerKind::ALL {
        for filter in ["box", "gaussian", "mitchell"] {
            let opts = RenderOptions {
                sampler,
                spp: Some(9),
                seed: 3,
                filter: Filter::by_name(filter).unwrap(),
                ..Default::default()
            };
            let a = render(&s, &opts, 1);
            let b = render(&s, &opts, 2);
            assert_eq!(a, b, "{sampler:?} {filter}");
        }
    }
}

#[test]
fn the_seed_changes_the_noise_not_the_picture() {
    let s = scene(48, 30);
    let opts = |seed| RenderOptions { spp: Some(16), seed, ..Default::default() };
    let (a, b) = (render(&s, &opts(1), 2), render(&s, &opts(2), 2));
    assert_ne!(a, b);
    assert!(rmse(&a, &b) < 0.1 * mean(&a), "{} vs mean {}", rmse(&a, &b), mean(&a));
}

fn rmse(a: &Film, b: &Film) -> f32 {
    let se: f32 = a.pixels.iter().zip(&b.pixels).map(|(p, q)| (*p - *q).length_squared() / 3.0).sum();
    (se / a.pixels.len() as f32).sqrt()
}

fn mean(a: &Film) -> f32 {
    a.pixels.iter().map(|p| (p.x + p.y + p.z) / 3.0).sum::<f32>() / a.pixels.len() as f32
}

#[test]
fn stratified_samplers_beat_random_at_equal_sample_counts() {
    // Error against a 400-sample render, averaged over seeds, at 16 samples per pixel.
    let s = scene(40, 25);
    let reference = render(&s, &RenderOptions { spp: Some(400), seed: 99, ..Default::default() }, 2);
    let error = |sampler| {
        (0..3)
            .map(|seed| {
                rmse(&render(&s, &RenderOptions { sampler, spp: Some(16), seed, ..Default::default() }, 2), &reference)
            })
            .sum::<f32>()
            / 3.0
    };
    let random = error(SamplerKind::Random);
    let mut report = format!("RMSE at 16 spp against 400 spp: random {random:.3}");
    for kind in [SamplerKind::Jittered, SamplerKind::MultiJittered, SamplerKind::Sobol] {
        let e = error(kind);
        report += &format!(", {} {e:.3}", kind.name());
        assert!(e < random, "{report}");
    }
    println!("{report}");
}
