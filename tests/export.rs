//! `glint export --to mitsuba`: the Mitsuba 3 scenes written for our own small scene
//! (tests/scenes/export_small.json: every light kind, the material kinds, an emissive mesh and
//! ellipsoid, a smooth transformed mesh, two cameras) and for the course's hw6 Cornell box,
//! parsed back: cameras, integrators, emitters, BSDF values, and the PLY files read back with
//! the triangles and bounds of glint's own built scene. The corpus test skips, saying so, when
//! the corpus is absent.

mod common;

use glint::export::mitsuba::{Export, export_file};
use glint::geometry::object::Shape;
use glint::scene::{GeometryCache, build, load::load_file, ply::parse_ply};
use roxmltree::{Document, Node};
use std::f32::consts::PI;
use std::path::Path;

fn file<'a>(e: &'a Export, name: &str) -> &'a [u8] {
    &e.files.iter().find(|(p, _)| p == Path::new(name)).unwrap_or_else(|| panic!("{name} missing")).1
}

fn xml(e: &Export, name: &str) -> String {
    String::from_utf8(file(e, name).to_vec()).expect("utf-8")
}

/// The `value` of the child property `name` of `n` (the `color` of an unbounded `srgb` texture).
fn prop<'a>(n: Node<'a, 'a>, name: &str) -> &'a str {
    n.children()
        .find(|c| c.is_element() && c.attribute("name") == Some(name))
        .and_then(|c| match c.attribute("type") {
            Some("srgb") => {
                assert_eq!(prop(c, "unbounded"), "true");
                Some(prop(c, "color"))
            }
            _ => c.attribute("value"),
        })
        .unwrap_or_else(|| panic!("no {name} in <{} type={:?}>", n.tag_name().name(), n.attribute("type")))
}

fn floats(s: &str) -> Vec<f32> {
    s.split([',', ' ']).filter(|t| !t.is_empty()).map(|t| t.parse().expect("number")).collect()
}

fn close(a: &[f32], b: &[f32]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-4 * (1.0 + y.abs()))
}

fn elements<'a>(doc: &'a Document, tag: &str) -> Vec<Node<'a, 'a>> {
    doc.root_element().children().filter(|c| c.has_tag_name(tag)).collect()
}

fn plugin<'a>(n: Node<'a, 'a>, tag: &str) -> Option<Node<'a, 'a>> {
    n.children().find(|c| c.has_tag_name(tag))
}

/// The BSDF with id `id`.
fn bsdf<'a>(doc: &'a Document, id: &str) -> Node<'a, 'a> {
    elements(doc, "bsdf").into_iter().find(|b| b.attribute("id") == Some(id)).expect("bsdf")
}

/// Every PLY file's triangles and bounds, read back, against the built scene's meshes (the
/// exported meshes are the scene's mesh objects; spheres the scene keeps as spheres).
fn check_meshes_read_back(e: &Export, scene: &Path, extra_triangles: usize) {
    let mut tris = 0;
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for (path, bytes) in &e.files {
        if path.extension().is_some_and(|x| x == "ply") && path.to_string_lossy().contains("mesh_") {
            let m = parse_ply(bytes).unwrap_or_else(|err| panic!("{}: {err}", path.display()));
            assert_eq!(m.skipped_faces, 0);
            tris += m.triangles.len();
            for p in &m.positions {
                for k in 0..3 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
        }
    }
    let desc = load_file(scene).expect("loads");
    let (built, _) = build(&desc, &GeometryCache::new()).expect("builds");
    assert_eq!(tris + extra_triangles, built.triangle_count, "{}", scene.display());
    let (mut blo, mut bhi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for o in &built.objects {
        let Shape::Mesh(m) = &o.shape else { continue };
        // Merged meshes hold the untransformed spheres too: bound the triangles alone.
        for t in &m.tris {
            for &i in t {
                let p = m.positions[i as usize];
                let p = o.transform.as_ref().map_or(p, |x| x.point_to_world(p));
                for k in 0..3 {
                    blo[k] = blo[k].min(p[k]);
                    bhi[k] = bhi[k].max(p[k]);
                }
            }
        }
    }
    assert!(close(&lo, &blo) && close(&hi, &bhi), "{lo:?}..{hi:?} against {blo:?}..{bhi:?}");
}

#[test]
fn our_small_scene() {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes/export_small.json");
    let e = export_file(&scene, &GeometryCache::new()).expect("exports");
    assert_eq!(e.cameras.len(), 2);
    assert_eq!(e.cameras[1].image_name, "path.exr");

    // Camera 0: ray traced -> direct (warned); the horizontal fov of the near plane.
    let text = xml(&e, "scene.xml");
    let doc = Document::parse(&text).expect("well-formed XML");
    assert_eq!(doc.root_element().attribute("version"), Some("3.0.0"));
    let integrator = plugin(doc.root_element(), "integrator").expect("integrator");
    assert_eq!(integrator.attribute("type"), Some("direct"));
    let sensor = plugin(doc.root_element(), "sensor").expect("sensor");
    assert_eq!(sensor.attribute("type"), Some("perspective"));
    assert!(close(&floats(prop(sensor, "fov")), &[90.0]));
    assert_eq!(prop(sensor, "fov_axis"), "x");
    let look = sensor.descendants().find(|n| n.has_tag_name("lookat")).expect("lookat");
    assert!(close(&floats(look.attribute("origin").unwrap()), &[0.0, 1.0, 6.0]));
    assert!(close(&floats(look.attribute("target").unwrap()), &[0.0, 1.0, 5.0]));
    assert!(close(&floats(look.attribute("up").unwrap()), &[0.0, 1.0, 0.0]));
    let film = plugin(sensor, "film").expect("film");
    assert_eq!((prop(film, "width"), prop(film, "height")), ("64", "32"));
    assert_eq!(prop(plugin(sensor, "sampler").unwrap(), "sample_count"), "$spp");
    let default = plugin(doc.root_element(), "default").expect("spp default");
    assert_eq!(default.attribute("value"), Some("9"));
    assert!(e.warnings.iter().any(|w| w.message.contains("Whitted recursion is approximated")));

    // Camera 1: path tracing with Russian roulette from MinRecursionDepth.
    let text1 = xml(&e, "scene_1.xml");
    let doc1 = Document::parse(&text1).expect("well-formed XML");
    let integrator = plugin(doc1.root_element(), "integrator").expect("integrator");
    assert_eq!(integrator.attribute("type"), Some("path"));
    assert_eq!((prop(integrator, "max_depth"), prop(integrator, "rr_depth")), ("-1", "3"));
    assert_eq!(plugin(doc1.root_element(), "default").unwrap().attribute("value"), Some("16"));

    // Lights.
    let emitters = elements(&doc, "emitter");
    let of =
        |t: &str| emitters.iter().copied().find(|n| n.attribute("type") == Some(t)).unwrap_or_else(|| panic!("{t}"));
    let point = of("point");
    assert!(close(&floats(prop(point, "position")), &[0.0, 4.0, 0.0]));
    assert!(close(&floats(prop(point, "intensity")), &[20.0; 3]));
    let dir = of("directional");
    assert!(close(&floats(prop(dir, "irradiance")), &[0.5; 3]));
    let d = floats(prop(dir, "direction"));
    assert!(close(&d, &[0.0, -std::f32::consts::FRAC_1_SQRT_2, -std::f32::consts::FRAC_1_SQRT_2]), "{d:?}");
    let spot = of("spot");
    assert!(close(&floats(prop(spot, "cutoff_angle")), &[30.0]));
    assert!(close(&floats(prop(spot, "beam_width")), &[10.0]));
    assert!(close(&floats(prop(of("constant"), "radiance")), &[0.1, 0.2, 0.3]));
    // The square area light: two rectangles with its radiance; the emissive mesh and ellipsoid.
    let shapes = elements(&doc, "shape");
    let area: Vec<_> = shapes
        .iter()
        .filter_map(|s| plugin(*s, "emitter").map(|em| (s.attribute("type").unwrap(), floats(prop(em, "radiance")))))
        .collect();
    let rects: Vec<_> = area.iter().filter(|(t, _)| *t == "rectangle").collect();
    assert_eq!(rects.len(), 2);
    assert!(rects.iter().all(|(_, r)| close(r, &[7.0; 3])));
    assert!(area.iter().any(|(t, r)| *t == "ply" && close(r, &[4.0; 3])), "the LightMesh");
    assert!(area.iter().any(|(t, r)| *t == "ply" && close(r, &[6.0, 5.0, 4.0])), "the ellipsoid, tessellated");
    assert!(e.warnings.iter().any(|w| w.message.contains("not a similarity")));
    // Spheres under similarities stay spheres, placed in the world.
    let spheres: Vec<_> = shapes.iter().filter(|s| s.attribute("type") == Some("sphere")).collect();
    assert_eq!(spheres.len(), 4);
    assert!(close(&floats(prop(*spheres[1], "center")), &[1.0, 2.0, -1.0]));
    assert!(close(&floats(prop(*spheres[1], "radius")), &[0.25]));

    // Materials: the default (non-normalized) model's diffuse is pi kd; the normalized one's kd.
    let diffuse = |id: &str| {
        let b = bsdf(&doc, id);
        assert_eq!(b.attribute("type"), Some("twosided"));
        floats(prop(plugin(b, "bsdf").unwrap(), "reflectance"))
    };
    assert!(close(&diffuse("mat0"), &[0.2 * PI, 0.1 * PI, 0.05 * PI]));
    assert!(close(&diffuse("mat1"), &[0.5; 3]));
    // A mirror with a diffuse part: the sum as a blend of both, each doubled.
    let blend = plugin(bsdf(&doc, "mat2"), "bsdf").unwrap();
    assert_eq!(blend.attribute("type"), Some("blendbsdf"));
    assert_eq!(prop(blend, "weight"), "0.5");
    let parts: Vec<_> = blend.children().filter(|c| c.has_tag_name("bsdf")).collect();
    assert!(close(&floats(prop(parts[0], "reflectance")), &[0.2 * PI; 3]));
    assert_eq!(parts[1].attribute("type"), Some("conductor"));
    assert_eq!(prop(parts[1], "material"), "none");
    assert!(close(&floats(prop(parts[1], "specular_reflectance")), &[1.6; 3]));
    let conductor = plugin(bsdf(&doc, "mat3"), "bsdf").unwrap();
    assert_eq!((prop(conductor, "eta"), prop(conductor, "k")), ("0.37", "2.82"));
    let glass = bsdf(&doc, "mat4");
    assert_eq!((glass.attribute("type"), prop(glass, "int_ior")), (Some("dielectric"), "1.5"));
    // Torrance-Sparrow: its diffuse part (with the 1/pi) plus a rough conductor, warned.
    let ts = plugin(bsdf(&doc, "mat5"), "bsdf").unwrap();
    let parts: Vec<_> = ts.children().filter(|c| c.has_tag_name("bsdf")).collect();
    assert!(close(&floats(prop(parts[0], "reflectance")), &[0.6; 3]));
    assert_eq!(parts[1].attribute("type"), Some("roughconductor"));
    assert!(close(&floats(prop(parts[1], "alpha")), &[(2.0f32 / 102.0).sqrt()]));
    assert!(e.warnings.iter().any(|w| w.message.contains("roughconductor")));

    // The smooth mesh has normals, the flat ones face normals; everything reads back.
    let smooth = parse_ply(file(&e, "meshes/mesh_1.ply")).expect("reads");
    assert!(smooth.normals.is_some());
    assert!(parse_ply(file(&e, "meshes/mesh_0.ply")).unwrap().normals.is_none());
    check_meshes_read_back(&e, &scene, 0);
}

#[test]
fn the_course_cornell_box() {
    let Some(root) = common::corpus_root() else {
        eprintln!("skipped: the course corpus (../shared/scenes) is absent");
        return;
    };
    let scene = root.join("hw6/inputs/pathTracing/cornellbox_jaroslav_path_diffuse.xml");
    let e = export_file(&scene, &GeometryCache::new()).expect("exports");
    let text = xml(&e, "scene.xml");
    let doc = Document::parse(&text).expect("well-formed XML");
    let integrator = plugin(doc.root_element(), "integrator").unwrap();
    assert_eq!(integrator.attribute("type"), Some("path"));
    // MaxRecursionDepth 3 with next-event estimation (its last vertex samples the lights: five
    // segments), no Russian roulette.
    assert_eq!((prop(integrator, "max_depth"), prop(integrator, "rr_depth")), ("5", "5"));
    let sensor = plugin(doc.root_element(), "sensor").unwrap();
    assert!(close(&floats(prop(sensor, "fov")), &[45.0]), "FovY 45 on a square image");
    assert_eq!(plugin(doc.root_element(), "default").unwrap().attribute("value"), Some("4"));
    let look = sensor.descendants().find(|n| n.has_tag_name("lookat")).unwrap();
    assert!(close(&floats(look.attribute("origin").unwrap()), &[-0.0439815, -4.12529, 0.222539]));
    // The point light and the emissive box of radiance 31.831.
    let point = elements(&doc, "emitter").into_iter().find(|n| n.attribute("type") == Some("point")).unwrap();
    assert!(close(&floats(prop(point, "intensity")), &[3.9788735; 3]));
    let lit: Vec<_> = elements(&doc, "shape").into_iter().filter_map(|s| plugin(s, "emitter")).collect();
    assert_eq!(lit.len(), 1);
    assert!(close(&floats(prop(lit[0], "radiance")), &[31.831; 3]));
    // Normalized ModifiedPhong walls: reflectance = kd.
    let walls: Vec<Vec<f32>> = elements(&doc, "bsdf")
        .into_iter()
        .filter_map(|b| plugin(b, "bsdf").filter(|d| d.attribute("type") == Some("diffuse")))
        .map(|d| floats(prop(d, "reflectance")))
        .collect();
    assert!(walls.iter().any(|r| close(r, &[0.156863, 0.803922, 0.172549])), "{walls:?}");
    // Two spheres, the glass one a dielectric (its absorption warned) plus its normalized
    // ModifiedPhong lobe (ks 0.3, exponent 200) as a rough reflector of alpha sqrt(2 / 802),
    // both doubled in a blend.
    let spheres = elements(&doc, "shape").into_iter().filter(|s| s.attribute("type") == Some("sphere")).count();
    assert_eq!(spheres, 2);
    let glass = elements(&doc, "bsdf")
        .into_iter()
        .find(|b| {
            b.attribute("type") == Some("blendbsdf")
                && plugin(*b, "bsdf").is_some_and(|c| c.attribute("type") == Some("roughconductor"))
        })
        .expect("the glass: a blend of its lobe and a dielectric");
    let parts: Vec<_> = glass.children().filter(|c| c.has_tag_name("bsdf")).collect();
    let lobe = parts[0];
    assert_eq!(parts[1].attribute("type"), Some("dielectric"));
    assert!(close(&floats(prop(lobe, "alpha")), &[(2.0f32 / 802.0).sqrt()]));
    assert!(close(&floats(prop(lobe, "specular_reflectance")), &[0.6; 3]));
    assert!(e.warnings.iter().any(|w| w.message.contains("AbsorptionCoefficient")));
    assert!(e.warnings.iter().any(|w| w.message.contains("approximated by a roughconductor")));
    check_meshes_read_back(&e, &scene, 0);
}

/// An image map that replaces kd becomes a `bitmap` of kd times the BSDF's factor (pi for the
/// default model), raw, clamped, shifted by half a texel for bilinear lookups, in an EXR of its
/// own beside the scene; a checkerboard (solid in the course, 2D in Mitsuba) is baked into an
/// image over a flat mesh that alone has its material (looked up nearest through uvs across the
/// mesh's plane, each texel what the checkerboard gives there), and warned elsewhere (a sphere).
#[test]
fn image_maps_that_replace_kd() {
    let dir = std::env::temp_dir().join(format!("glint-export-maps-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A 4 x 2 image: levels 0, 60, ..., 420 (mod 256) in red, the row in green, 255 in blue.
    let data: Vec<u8> = (0..8u32).flat_map(|i| [(i * 60 % 256) as u8, (i / 4 * 100) as u8, 255]).collect();
    glint::image::write_png(&dir.join("map.png"), &glint::image::RgbImage { width: 4, height: 2, data: data.clone() })
        .unwrap();
    let scene = dir.join("maps.json");
    std::fs::write(
        &scene,
        r#"{"Scene": {
        "Cameras": {"Camera": {"_id": "1", "Position": "0 0 5", "Gaze": "0 0 -1", "Up": "0 1 0",
            "NearPlane": "-1 1 -1 1", "NearDistance": "1", "ImageResolution": "8 8", "ImageName": "maps.png"}},
        "Lights": {"PointLight": {"_id": "1", "Position": "0 0 4", "Intensity": "5 5 5"}},
        "Materials": {"Material": [{"_id": "1", "DiffuseReflectance": "0.3 0.3 0.3"},
                                   {"_id": "2", "DiffuseReflectance": "0.3 0.3 0.3"}]},
        "Textures": {
            "Images": {"Image": {"_id": "1", "_data": "map.png"}},
            "TextureMap": [
                {"_id": "1", "_type": "image", "ImageId": "1", "DecalMode": "replace_kd", "Interpolation": "bilinear"},
                {"_id": "2", "_type": "checkerboard", "DecalMode": "replace_kd", "BlackColor": "0 0 0",
                 "WhiteColor": "1 1 1", "Scale": "2", "Offset": "0.25"}]},
        "VertexData": {"_data": "-1 -1 0  1 -1 0  1 1 0  -1 1 0  -1 -0.5 0.1  1 -0.5 0.1  1 0.5 0.1  -1 0.5 0.1"},
        "TexCoordData": {"_data": "0 1  1 1  1 0  0 0  0 0  0 0  0 0  0 0"},
        "Objects": {"Mesh": [
            {"_id": "1", "Material": "1", "Textures": "1", "Faces": {"_data": "1 2 3  1 3 4"}},
            {"_id": "2", "Material": "1", "Textures": "2", "Faces": {"_data": "5 7 6  5 8 7"}}],
            "Sphere": {"_id": "1", "Material": "2", "Textures": "2", "Center": "1", "Radius": "0.5"}}}}"#,
    )
    .unwrap();
    let e = export_file(&scene, &GeometryCache::new()).expect("exports");
    let text = xml(&e, "scene.xml");
    let doc = Document::parse(&text).expect("well-formed XML");
    let maps: Vec<_> =
        doc.descendants().filter(|t| t.has_tag_name("texture") && t.attribute("type") == Some("bitmap")).collect();
    assert_eq!(maps.len(), 2, "the image map and the checkerboard baked over the flat mesh");
    let (map, baked) = match prop(maps[0], "filter_type") {
        "bilinear" => (maps[0], maps[1]),
        _ => (maps[1], maps[0]),
    };
    assert_eq!(map.attribute("name"), Some("reflectance"));
    assert_eq!(map.parent().and_then(|p| p.attribute("type")), Some("diffuse"));
    assert_eq!((prop(map, "filter_type"), prop(map, "wrap_mode"), prop(map, "raw")), ("bilinear", "clamp", "true"));
    let shift = map.descendants().find(|n| n.has_tag_name("translate")).expect("to_uv");
    assert_eq!((shift.attribute("x"), shift.attribute("y")), (Some("0.125"), Some("0.25")));
    // The file: every texel over the Normalizer (255) times pi, within a half float's rounding.
    let file = prop(map, "filename");
    e.write(&dir).unwrap();
    let film = glint::image::read_exr(&dir.join(file)).expect("the map's EXR reads");
    assert_eq!((film.width, film.height), (4, 2));
    for (p, t) in film.pixels.iter().zip(data.chunks(3)) {
        let want = t.iter().map(|&b| b as f32 / 255.0 * PI).collect::<Vec<_>>();
        let got = p.to_array();
        assert!(got.iter().zip(&want).all(|(g, w)| (g - w).abs() <= 2e-3 * w.max(1.0)), "{got:?} {want:?}");
    }
    // The baked checkerboard: nearest, no shift; the flat mesh's uvs run across its plane, and
    // the texel a point of the mesh looks up is the checkerboard's colour there (times pi).
    assert_eq!((prop(baked, "filter_type"), prop(baked, "raw")), ("nearest", "true"));
    assert!(!baked.descendants().any(|n| n.has_tag_name("translate")));
    let film = glint::image::read_exr(&dir.join(prop(baked, "filename"))).expect("the baked EXR reads");
    // Two units by one (the mesh at z = 0.1) at 2 cells a unit, 8 texels a cell.
    assert_eq!((film.width, film.height), (32, 16));
    let ply = parse_ply(self::file(&e, "meshes/mesh_1.ply")).expect("PLY");
    let uvs = ply.uvs.expect("the baked mesh's uvs");
    let corner = |x: f32, y: f32| {
        let i = ply.positions.iter().position(|p| p[0] == x && p[1] == y).expect("corner");
        glam::Vec2::from(uvs[i])
    };
    let (o, du, dv) =
        (corner(-1.0, -0.5), corner(1.0, -0.5) - corner(-1.0, -0.5), corner(-1.0, 0.5) - corner(-1.0, -0.5));
    // The course's cells (Offset 0.25, Scale 2, truncated toward zero); z = 0.1 is in cell 0.
    let odd = |c: f32| ((c + 0.25) * 2.0).trunc() as i32 % 2 != 0;
    let mut checked = 0;
    for i in 0..20 {
        for j in 0..10 {
            // Points a twentieth of a cell from the cells' edges and more.
            let (x, y) = (-0.9875 + 0.1 * i as f32, -0.4875 + 0.1 * j as f32);
            let uv = o + du * (x + 1.0) / 2.0 + dv * (y + 0.5);
            let (tx, ty) = ((uv.x * 32.0) as usize, (uv.y * 16.0) as usize);
            let got = film.pixels[ty.min(15) * 32 + tx.min(31)].x;
            let want = if odd(x) != odd(y) { 0.0 } else { PI };
            assert!((got - want).abs() < 2e-3 * PI, "at ({x}, {y}): {got}, want {want}");
            checked += 1;
        }
    }
    assert_eq!(checked, 200);
    // The sphere's checkerboard is warned, the mesh's is not; no image map is warned.
    let warned: Vec<_> = e.warnings.iter().filter(|w| w.message.contains("checkerboard texture is solid")).collect();
    assert_eq!(warned.len(), 1, "{:?}", e.warnings);
    assert!(warned[0].message.contains("only over a flat mesh"), "{:?}", warned[0]);
    assert!(!e.warnings.iter().any(|w| w.message.contains("image map")), "{:?}", e.warnings);
    std::fs::remove_dir_all(&dir).ok();
}
