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

#[test]
fn packets_of_camera_samples_bring_back_what_single_rays_do() {
    use glint::geometry::Ray;
    use glint::geometry::packet::{LANES, RayPacket};
    use glint::integrator::RayStats;
    use glint::integrator::whitted::{camera_packet, camera_ray};
    use glint::integrator::{LaneCtx, Options};
    use glint::sampling::{Dim, Sampler};
    let mut scene = scene(64, 48);
    // Glossy reflection and refraction too.
    for m in &mut scene.materials {
        m.roughness = 0.2;
    }
    assert_eq!(scene.objects.len(), 1, "the showcase merges into one mesh: the packet traversal");
    let cam = scene.cameras[0].clone();
    let sampler = Sampler::new(SamplerKind::Sobol, 16, 3);
    let mut stats = RayStats::default();
    let (mut camera_rays, mut lit) = (0u64, 0);
    for cull_backfaces in [false, true] {
        let opts = Options { cull_backfaces, ..Default::default() };
        for pixel in (0..64 * 48).step_by(7) {
            // Two packets of one pixel's samples, and one whose lanes alternate between two pixels.
            let next = (pixel + 1) % (64 * 48);
            let mut mixed = LaneCtx::pixel(&sampler, 0, 3);
            mixed.pixel_key = std::array::from_fn(|i| sampler.pixel_key(if i % 2 == 0 { pixel } else { next }));
            mixed.one_pixel = false;
            let one = |first| LaneCtx::pixel(&sampler, sampler.pixel_key(pixel), first);
            for ctx in [one(0), one(8), mixed] {
                let rays: [Ray; LANES] = std::array::from_fn(|i| {
                    let px = if ctx.pixel_key[i] == sampler.pixel_key(pixel) { pixel } else { next };
                    let (x, y) = ((px % 64) as f32, (px / 64) as f32);
                    let p = sampler.get_2d_keyed(ctx.pixel_key[i], ctx.index[i], Dim::PIXEL);
                    let lens = sampler.get_2d_keyed(ctx.pixel_key[i], ctx.index[i], Dim::LENS);
                    cam.ray_sample(glam::Vec2::new(x, y) + p, lens, 0.0)
                });
                let got = camera_packet(&scene, &RayPacket::new(&rays, 0xff), &opts, &ctx, &mut stats);
                for i in 0..LANES {
                    let want = camera_ray(&scene, &rays[i], &opts, &ctx.lane(i), &mut stats);
                    assert_eq!(got[i].to_array().map(f32::to_bits), want.to_array().map(f32::to_bits), "pixel {pixel}");
                    lit += usize::from(want != scene.settings.background);
                }
                camera_rays += 2 * LANES as u64;
            }
        }
    }
    // Most samples see something, and reflections, refractions and shadow rays were traced.
    assert!(lit > 5000 && stats.rays > camera_rays + 1000 && stats.shadow_rays > 5000, "{lit} {stats:?}");
}
