//! Auxiliary outputs: object ids that name the scene file's objects, a tagged scene that renders
//! the image it renders untagged, and the debug views of the AOVs.

use glint::aov::{Aov, PathClass, Visibility};
use glint::integrator::Integrator;
use glint::pipeline::{self, Options};
use glint::scene::GeometryCache;
use std::path::PathBuf;

fn scene() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/scenes/check_room.json")
}

fn prepared(object_ids: bool) -> pipeline::Prepared {
    let opts = Options { object_ids, ..Default::default() };
    pipeline::prepare(&scene(), &GeometryCache::new(), &opts).unwrap()
}

#[test]
fn object_ids_leave_the_image_as_it_was() {
    let (plain, tagged) = (prepared(false), prepared(true));
    assert!(plain.objects.is_none());
    let opts = Options::default();
    let a = pipeline::render_camera(&plain, 0, &opts, &|_| {}).unwrap();
    let b = pipeline::render_camera(&tagged, 0, &opts, &|_| {}).unwrap();
    assert_eq!(a.film, b.film);
}

#[test]
fn object_ids_name_the_objects_of_the_file() {
    let p = prepared(true);
    let table = p.objects.as_ref().unwrap();
    // The mesh, three spheres and the plane, in the loader's order.
    let names: Vec<String> = (0..table.objects.len() as u32).map(|k| table.name(k)).collect();
    assert_eq!(
        names,
        [
            "object 1 (Mesh id 1, material 5, diffuse)",
            "object 2 (Sphere id 1, material 2, mirror)",
            "object 3 (Sphere id 2, material 3, dielectric)",
            "object 4 (Sphere id 3, material 4, conductor)",
            "object 5 (Plane id 1, material 1, diffuse)",
        ]
    );
    let f = pipeline::render_aovs(&p, 0, &Options::default()).unwrap();
    let (w, h) = (f.width as usize, f.height as usize);
    let at = |x: usize, y: usize| y * w + x;
    // The glass sphere is in the middle of the image, the plane below it, the background above.
    assert_eq!(f.object[at(w / 2, h / 2)], Some(2));
    assert_eq!(f.material[at(w / 2, h / 2)], Some(2), "the file's third material, not the tag");
    assert_eq!(f.path[at(w / 2, h / 2)], PathClass::Specular);
    assert_eq!(f.object[at(w / 2, h - 1)], Some(4));
    assert_eq!(f.path[at(w / 2, h - 1)], PathClass::Direct);
    assert_eq!((f.object[at(w / 2, 0)], f.path[at(w / 2, 0)]), (None, PathClass::Background));
    assert!(f.depth[at(w / 2, 0)].is_infinite() && f.depth[at(w / 2, h / 2)] > 5.0);
    // Every object is seen; the plane is lit by the first light and shadowed somewhere.
    for k in 0..5 {
        assert!(f.object.contains(&Some(k)), "object {k} is not seen");
    }
    assert_eq!(f.visibility.len(), 2);
    let plane_vis: Vec<Visibility> =
        (0..w * h).filter(|&i| f.object[i] == Some(4)).map(|i| f.visibility[0][i]).collect();
    assert!(plane_vis.contains(&Visibility::Lit) && plane_vis.contains(&Visibility::Shadowed));
    assert_eq!(f.visibility[0][at(w / 2, 0)], Visibility::None, "the background has no light");
}

#[test]
fn every_aov_writes_an_exr_and_a_png() {
    let p = prepared(true);
    let f = pipeline::render_aovs(&p, 0, &Options::default()).unwrap();
    let dir = std::env::temp_dir().join(format!("glint-aov-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let written = glint::aov::write::write_aovs(&dir.join("room.png"), &f, &Aov::ALL).unwrap();
    // Seven AOVs and two visibility masks, an EXR and a PNG each.
    assert_eq!(written.len(), 2 * (7 + 2));
    let ids = glint::image::read_exr(&dir.join("room.object.exr")).unwrap();
    assert_eq!(ids.pixels[(f.height / 2 * f.width + f.width / 2) as usize].x, 2.0);
    assert!(dir.join("room.visibility-2.png").is_file());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_objects_view_gives_each_object_its_colour() {
    let p = prepared(true);
    let opts = Options {
        render: glint::render::RenderOptions { integrator: Some(Integrator::Objects), ..Default::default() },
        ..Default::default()
    };
    assert!(opts.wants_object_ids());
    let r = pipeline::render_camera(&p, 0, &opts, &|_| {}).unwrap();
    let f = pipeline::render_aovs(&p, 0, &opts).unwrap();
    // Two pixels show the same colour exactly when they show the same object.
    let (mut seen, n) = (std::collections::HashMap::new(), r.film.pixels.len());
    for i in 0..n {
        let c = r.film.pixels[i].to_array().map(f32::to_bits);
        if let Some(prev) = seen.insert(c, f.object[i]) {
            assert_eq!(prev, f.object[i], "pixel {i}");
        }
    }
    assert_eq!(seen.len(), 6, "five objects and the background");
}
