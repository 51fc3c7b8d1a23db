use super::*;
use crate::sampling::warp::tests::{Lcg, chi_square, chi_square_passes, integrate_over_sphere};
use crate::texture::Texels;

/// A `w` x `h` HDR image whose texel (x, y) is `f(x, y)`.
fn image(w: u32, h: u32, f: impl Fn(u32, u32) -> Vec3) -> Arc<Image> {
    let texels = (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).map(|(x, y)| f(x, y)).collect();
    Arc::new(Image { width: w, height: h, texels: Texels::Hdr(texels) })
}

/// A 4x2 map whose texel i has the value i.
fn map(mapping: EnvMapping) -> EnvMap {
    EnvMap { image: image(4, 2, |x, y| Vec3::splat((y * 4 + x) as f32)), mapping }
}

/// A map with a dim sky, a gradient and a small bright sun: what importance sampling is for.
fn sunny(mapping: EnvMapping, w: u32, h: u32) -> EnvironmentLight {
    let img = image(w, h, |x, y| {
        let sun = (x, y) == (w * 3 / 8, h / 4) || (x, y) == (w * 3 / 8 + 1, h / 4);
        if sun {
            Vec3::new(900.0, 800.0, 600.0)
        } else {
            Vec3::new(0.2, 0.3, 0.5) * (1.0 + (x + 2 * y) as f32 / w as f32)
        }
    });
    EnvironmentLight::new(EnvMap { image: img, mapping }, EnvSampling::Importance)
}

#[test]
fn latlong_puts_minus_z_in_the_middle_and_up_on_the_top_row() {
    let m = map(EnvMapping::LatLong);
    assert_eq!(m.uv(-Vec3::Z), Vec2::new(0.5, 0.5));
    assert!(m.uv(Vec3::Y).y.abs() < 1e-6, "up is the top row (u is arbitrary at the poles)");
    assert!((m.uv(-Vec3::Y).y - 1.0).abs() < 1e-6);
    // +x is a quarter turn right of -z: u = 0.75; -x: u = 0.25; +z at the seam.
    assert!((m.uv(Vec3::X) - Vec2::new(0.75, 0.5)).length() < 1e-6);
    assert!((m.uv(-Vec3::X) - Vec2::new(0.25, 0.5)).length() < 1e-6);
    assert!((m.uv(Vec3::Z).x - 1.0).abs() < 1e-6);
    // Texels: a little above the horizon towards +x is row 0, column 3.
    assert_eq!(m.radiance(Vec3::new(1.0, 0.1, 0.0).normalize()), Vec3::splat(3.0));
    assert_eq!(m.radiance(Vec3::new(-1.0, -0.1, 0.0).normalize()), Vec3::splat(5.0));
    assert_eq!(m.radiance(Vec3::Z), Vec3::splat(7.0), "u = 1 is clamped to the last column");
}

#[test]
fn probe_maps_the_sphere_into_the_disk() {
    let m = map(EnvMapping::Probe);
    assert_eq!(m.uv(-Vec3::Z), Vec2::splat(0.5));
    // Sideways (90 degrees from -z) is half way to the rim: r |d_xy| = 1/2.
    assert!((m.uv(Vec3::X) - Vec2::new(0.75, 0.5)).length() < 1e-6);
    assert!((m.uv(Vec3::Y) - Vec2::new(0.5, 0.25)).length() < 1e-6, "up is towards the top row");
    // Almost straight behind: near the rim.
    let uv = m.uv(Vec3::new(1e-3, 0.0, 1.0).normalize());
    assert!((uv - Vec2::new(1.0, 0.5)).length() < 1e-3, "{uv}");
    assert_eq!(m.uv(Vec3::Z), Vec2::new(1.0, 0.5));
    assert_eq!(m.direction(Vec2::new(0.95, 0.95)), None, "outside the disk");
    assert_eq!(m.jacobian(Vec2::new(0.95, 0.95)), 0.0);
}

/// `direction` inverts `uv`, and the Jacobian is the solid angle of a small square of the image
/// (two triangles of mapped corners) over its area.
#[test]
fn directions_invert_uv_and_the_jacobian_measures_solid_angle() {
    let mut rng = Lcg(11);
    for mapping in [EnvMapping::LatLong, EnvMapping::Probe] {
        let m = map(mapping);
        for _ in 0..2000 {
            let uv = Vec2::new(0.02, 0.02) + rng.next_2d() * 0.96;
            let Some(d) = m.direction(uv) else {
                assert!(mapping == EnvMapping::Probe && (2.0 * uv - Vec2::ONE).length() > 1.0);
                continue;
            };
            assert!((d.length() - 1.0).abs() < 1e-5);
            if mapping == EnvMapping::Probe && (2.0 * uv - Vec2::ONE).length() > 0.95 {
                // acos near the rim (+z) loses the precision the comparison needs.
                continue;
            }
            assert!((m.uv(d) - uv).length() < 2e-4, "{mapping:?}: {uv} -> {d} -> {}", m.uv(d));
            let h = 1e-3;
            let (Some(a), Some(b), Some(c)) = (
                m.direction(uv + Vec2::new(h, 0.0)),
                m.direction(uv + Vec2::new(0.0, h)),
                m.direction(uv + Vec2::new(h, h)),
            ) else {
                continue;
            };
            let area = 0.5 * ((a - d).cross(b - d).length() + (a - c).cross(b - c).length());
            let j = m.jacobian(uv + Vec2::splat(h / 2.0));
            assert!((area / (h * h) - j).abs() <= 3e-3 * j + 1e-3, "{mapping:?} at {uv}: {} vs {j}", area / (h * h));
        }
    }
}

/// Importance sampling: each sample's pdf is pdf_li of its direction, the weight is L / pdf, and
/// pdf_li integrates to 1 over the sphere.
#[test]
fn importance_samples_agree_with_their_density() {
    for mapping in [EnvMapping::LatLong, EnvMapping::Probe] {
        let env = sunny(mapping, 64, if mapping == EnvMapping::Probe { 64 } else { 32 });
        let light = crate::light::Light::Environment(env.clone());
        let mut rng = Lcg(5);
        for _ in 0..5000 {
            // (A probe's texels that straddle the rim may draw points outside the disk: no sample.)
            let Some(s) = light.sample_li(Vec3::new(1.0, 2.0, 3.0), rng.next_2d()) else { continue };
            assert!(!s.delta && s.dist == f32::INFINITY);
            let pdf = light.pdf_li(Vec3::ZERO, s.wi);
            assert!((pdf - s.pdf).abs() <= 1e-3 * s.pdf, "{mapping:?}: {} vs {pdf}", s.pdf);
            assert!((s.weight * s.pdf - env.le(s.wi)).abs().max_element() <= 1e-3 * env.le(s.wi).max_element());
        }
        let total = integrate_over_sphere(1200, |d| env.pdf_importance(d) as f64);
        assert!((total - 1.0).abs() < 5e-3, "{mapping:?}: pdf_li integrates to {total}");
    }
}

/// Chi-square of importance-sampled directions against pdf_li. For latlong the test's
/// (theta, phi) bins are turned onto the map's own axes (its pole on +y, phi from -z), so that
/// every bin holds whole texels and the expected counts are exact.
#[test]
fn importance_sampling_passes_the_chi_square_test() {
    let env = sunny(EnvMapping::LatLong, 64, 32);
    let to_test = |d: Vec3| Vec3::new(-d.z, d.x, d.y);
    let from_test = |t: Vec3| Vec3::new(t.y, t.z, -t.x);
    let mut rng = Lcg(17);
    let samples: Vec<Vec3> =
        (0..200_000).filter_map(|_| env.sample_importance(rng.next_2d())).map(|s| to_test(s.wi)).collect();
    let (stat, dof) = chi_square(&samples, |t| env.pdf_importance(from_test(t)) as f64);
    assert!(chi_square_passes(stat, dof), "latlong: chi-square {stat} with {dof} degrees of freedom");
    // A probe map that varies smoothly from texel to texel (the bins cut its texels).
    let img = image(48, 48, |x, y| Vec3::splat(1.0 + 0.8 * ((x as f32 * 0.2).sin() * (y as f32 * 0.13).cos())));
    let env = EnvironmentLight::new(EnvMap { image: img, mapping: EnvMapping::Probe }, EnvSampling::Importance);
    let samples: Vec<Vec3> = (0..200_000).filter_map(|_| env.sample_importance(rng.next_2d())).map(|s| s.wi).collect();
    let (stat, dof) = chi_square(&samples, |d| env.pdf_importance(d) as f64);
    assert!(chi_square_passes(stat, dof), "probe: chi-square {stat} with {dof} degrees of freedom");
    // And a density that is wrong by a little fails.
    let (stat, dof) = chi_square(&samples, |d| env.pdf_importance(d) as f64 * 0.5 + 0.25 / TAU as f64);
    assert!(!chi_square_passes(stat, dof));
}

/// Under a uniform sky of radiance 1 a surface receives irradiance pi; every sampler's estimate
/// of it is unbiased, and the hemisphere densities integrate to 1.
#[test]
fn every_sampler_estimates_the_irradiance_of_a_uniform_sky() {
    let n = Vec3::new(0.3, 0.8, -0.52).normalize();
    for mapping in [EnvMapping::LatLong, EnvMapping::Probe] {
        for sampling in [EnvSampling::Uniform, EnvSampling::Cosine, EnvSampling::Importance] {
            let env = EnvironmentLight::new(EnvMap { image: image(32, 32, |_, _| Vec3::ONE), mapping }, sampling);
            let light = crate::light::Light::Environment(env.clone());
            let mut rng = Lcg(23);
            let count = 100_000;
            let mut e = 0.0f64;
            for _ in 0..count {
                let Some(s) = light.sample_li_surface(Vec3::ZERO, Vec3::ZERO, n, rng.next_2d()) else { continue };
                let pdf = light.pdf_li_surface(Vec3::ZERO, n, s.wi);
                // Next to a probe's rim (+z), f32 image coordinates hold 1 - rho = angle / pi, and
                // with it the Jacobian, to about 1e-7 / (1 - rho) only.
                let from_rim = (s.wi.x.hypot(s.wi.y)).atan2(s.wi.z) / PI;
                let tol = if mapping == EnvMapping::Probe { 1e-3 + 2e-7 / from_rim } else { 1e-3 };
                assert!(
                    (pdf - s.pdf).abs() <= tol * s.pdf,
                    "{mapping:?} {sampling:?}: {} vs {pdf} at {}, uv {}",
                    s.pdf,
                    s.wi,
                    env.map.uv(s.wi)
                );
                if n.dot(s.wi) > 0.0 {
                    e += (n.dot(s.wi) * s.weight.x) as f64;
                }
            }
            e /= count as f64;
            assert!((e - std::f64::consts::PI).abs() < 0.02 * std::f64::consts::PI, "{mapping:?} {sampling:?}: {e}");
            let total = integrate_over_sphere(600, |d| env.pdf_surface(n, d) as f64);
            // A probe's rim texels (centres outside the disk) are never drawn: a little is missing.
            assert!((total - 1.0).abs() < 5e-3, "{mapping:?} {sampling:?}: {total}");
        }
    }
}

#[test]
fn rays_that_escape_see_the_map_and_the_light_is_not_a_delta() {
    let env = sunny(EnvMapping::LatLong, 16, 8);
    let light = crate::light::Light::Environment(env.clone());
    let ray = crate::geometry::Ray::new(Vec3::ZERO, Vec3::new(0.3, -0.2, -1.0).normalize());
    assert_eq!(light.le(&ray), env.map.radiance(ray.d));
    assert!(light.needs_sample());
    assert_eq!(EnvSampling::parse(" Cosine"), Some(EnvSampling::Cosine));
    assert_eq!(EnvMapping::parse("probe"), Some(EnvMapping::Probe));
    assert_eq!(EnvSampling::parse("stratified"), None);
    assert!(format!("{light:?}").contains("16 x 8 HDR"), "Debug shows no texels: {light:?}");
}
