//! `glint check` on "student" images made from glint itself with one known defect each: the
//! check must name the defect's object or pattern first.

mod common;

use glint::check::{CheckOptions, ImageCheck, check_scene};
use glint::develop::{DevelopOptions, develop};
use glint::image::{RgbImage, write_png};
use glint::pipeline::{self, Options, Prepared};
use glint::scene::GeometryCache;
use std::path::{Path, PathBuf};

fn scene_text() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes/check_room.json")).unwrap()
}

/// A fresh folder for one test: the scene as it is, and `theirs/` for the student's image.
fn setup(name: &str) -> (PathBuf, PathBuf) {
    let dir = std::env::temp_dir().join(format!("glint-check-{name}-{}", std::process::id()));
    let theirs = dir.join("theirs");
    std::fs::create_dir_all(&theirs).unwrap();
    let scene = dir.join("check_room.json");
    std::fs::write(&scene, scene_text()).unwrap();
    (scene, theirs)
}

fn prepare(file: &Path) -> Prepared {
    pipeline::prepare(file, &GeometryCache::new(), &Options { object_ids: true, ..Default::default() }).unwrap()
}

fn image_of(p: &Prepared) -> RgbImage {
    let r = pipeline::render_camera(p, 0, &Options::default(), &|_| {}).unwrap();
    develop(&r.film, &DevelopOptions::default())
}

/// Glint's image of the scene text `text` (a changed copy of the scene).
fn render_text(dir: &Path, text: &str) -> RgbImage {
    let file = dir.join("variant.json");
    std::fs::write(&file, text).unwrap();
    image_of(&prepare(&file))
}

fn check(scene: &Path, theirs_dir: &Path, theirs: &RgbImage) -> ImageCheck {
    write_png(&theirs_dir.join("check_room.png"), theirs).unwrap();
    let opts = CheckOptions { theirs: theirs_dir.to_path_buf(), ..Default::default() };
    let mut checks = check_scene(scene, &opts, &GeometryCache::new());
    assert_eq!(checks.len(), 1);
    let c = checks.remove(0);
    assert_eq!(c.error, None);
    eprintln!("{}", glint::check::output::to_text(&c));
    assert!(!c.analysis.findings.is_empty(), "no finding");
    c
}

#[test]
fn glints_own_image_has_no_finding() {
    let (scene, theirs) = setup("same");
    write_png(&theirs.join("check_room.png"), &image_of(&prepare(&scene))).unwrap();
    let opts = CheckOptions { theirs, ..Default::default() };
    let c = check_scene(&scene, &opts, &GeometryCache::new()).remove(0);
    assert_eq!(c.error, None);
    assert!(c.analysis.findings.is_empty(), "{:?}", c.analysis.findings);
    assert_eq!(c.vs_glint.unwrap().psnr, f64::INFINITY);
    assert_eq!(c.vs_glint.unwrap().flip, 0.0);
}

#[test]
fn a_changed_refraction_index_names_the_glass_object() {
    let (scene, theirs) = setup("eta");
    let text = scene_text();
    assert_eq!(text.matches("\"RefractionIndex\": \"1.5\"").count(), 1);
    let student = render_text(
        theirs.parent().unwrap(),
        &text.replace("\"RefractionIndex\": \"1.5\"", "\"RefractionIndex\": \"1.2\""),
    );
    let c = check(&scene, &theirs, &student);
    let first = &c.analysis.findings[0];
    assert_eq!((first.word, first.object), ("region", Some(2)), "{first:?}");
    assert!(first.text.starts_with("object 3 (Sphere id 2, material 3, dielectric)"), "{}", first.text);
}

#[test]
fn a_missing_object_is_named_missing() {
    let (scene, theirs) = setup("missing");
    let text = scene_text();
    let sphere = r#",
        { "_id": "3", "Material": "4", "Center": "4", "Radius": "0.6" }"#;
    assert_eq!(text.matches(sphere).count(), 1);
    let student = render_text(theirs.parent().unwrap(), &text.replace(sphere, ""));
    let c = check(&scene, &theirs, &student);
    let first = &c.analysis.findings[0];
    assert_eq!((first.word, first.object), ("missing-object", Some(3)), "{first:?}");
    assert!(first.text.starts_with("object 4 (Sphere id 3, material 4, conductor) is missing"), "{}", first.text);
}

#[test]
fn shadow_acne_is_named_speckles() {
    // What an epsilon too small gives: shadow rays that hit their own surface, so that a
    // scattered share of the pixels a light reaches get that light's shadow. (glint cannot make
    // acne with a small ShadowRayEpsilon: it never offsets less than the hit point's rounding.)
    let (scene, theirs) = setup("acne");
    let mut p = prepare(&scene);
    let frame = pipeline::render_aovs(&p, 0, &Options::default()).unwrap();
    let lit = image_of(&p);
    p.scene.lights.remove(0);
    let unlit = image_of(&p);
    let mut student = lit.clone();
    let mut state = 0x2545_f491_u32;
    for (i, v) in frame.visibility[0].iter().enumerate() {
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        if *v == glint::aov::Visibility::Lit && state.is_multiple_of(3) {
            student.data[3 * i..3 * i + 3].copy_from_slice(&unlit.data[3 * i..3 * i + 3]);
        }
    }
    let c = check(&scene, &theirs, &student);
    let first = &c.analysis.findings[0];
    assert_eq!(first.word, "speckles", "{first:?}");
    assert!(first.text.contains("darker") && first.text.contains("acne"), "{}", first.text);
}

#[test]
fn a_half_pixel_shift_is_named_a_shift() {
    // Pixel centres at (i, j) instead of (i + 0.5, j + 0.5): the near plane moved by half a pixel
    // to the upper left.
    let (scene, theirs) = setup("shift");
    let mut p = prepare(&scene);
    let cam = &mut p.scene.cameras[0];
    let [l, r, b, t] = cam.near_plane;
    let (hx, hy) = (0.5 * (r - l) / cam.width as f32, 0.5 * (t - b) / cam.height as f32);
    cam.near_plane = [l - hx, r - hx, b + hy, t + hy];
    let c = check(&scene, &theirs, &image_of(&p));
    let first = &c.analysis.findings[0];
    assert_eq!(first.word, "shift", "{first:?}");
    assert!(first.text.contains("(-0.5, -0.5)") && first.text.contains("(i + 0.5, j + 0.5)"), "{}", first.text);
    assert!(first.explains > 0.99, "{first:?}");
}

#[test]
fn gamma_applied_twice_is_named_a_tone_curve() {
    let (scene, theirs) = setup("gamma");
    let mut student = image_of(&prepare(&scene));
    for v in &mut student.data {
        *v = (255.0 * (f32::from(*v) / 255.0).powf(1.0 / 2.2)) as u8;
    }
    let c = check(&scene, &theirs, &student);
    let first = &c.analysis.findings[0];
    assert_eq!(first.word, "tone-curve", "{first:?}");
    assert!(first.text.contains("gamma of 2.2 applied once too often"), "{}", first.text);
}

#[test]
fn a_flipped_image_is_named_flipped() {
    let (scene, theirs) = setup("flip");
    let img = image_of(&prepare(&scene));
    let mut student = img.clone();
    for y in 0..img.height {
        for x in 0..img.width {
            student.put(img.width - 1 - x, y, img.get(x, y));
        }
    }
    let c = check(&scene, &theirs, &student);
    let first = &c.analysis.findings[0];
    assert_eq!(first.word, "flipped", "{first:?}");
    assert!(first.text.contains("mirrored left-right"), "{}", first.text);
}

/// The bytes of a standard base64 text (padding allowed).
fn unbase64(text: &str) -> Vec<u8> {
    let value = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("not base64: {c}"),
    };
    let digits: Vec<u8> = text.bytes().filter(|&c| c != b'=').map(value).collect();
    let mut out = Vec::new();
    for chunk in digits.chunks(4) {
        let n = chunk.iter().enumerate().fold(0u32, |n, (i, &d)| n | u32::from(d) << (18 - 6 * i));
        out.extend(n.to_be_bytes()[1..chunk.len()].iter());
    }
    out
}

#[test]
fn the_html_page_shows_the_findings_and_the_images_side_by_side() {
    let (scene, theirs) = setup("html");
    let mut student = image_of(&prepare(&scene));
    for v in &mut student.data {
        *v = (255.0 * (f32::from(*v) / 255.0).powf(1.0 / 2.2)) as u8;
    }
    write_png(&theirs.join("check_room.png"), &student).unwrap();
    let (times, warnings) = glint::report::TheirTimes::parse("check_room.json,4.5\n", "times.csv");
    assert!(warnings.is_empty(), "{warnings:?}");
    let opts = CheckOptions { theirs: theirs.clone(), their_times: Some(times), views: true, ..Default::default() };
    let checks = check_scene(&scene, &opts, &GeometryCache::new());
    let c = &checks[0];
    assert_eq!(c.their_render_s, Some(4.5));
    assert!(glint::check::output::to_json(&checks).contains("\"their_render_s\": 4.500"));
    assert!(glint::check::output::to_text(c).contains(", theirs 4.500 s ("), "{}", glint::check::output::to_text(c));
    let page = theirs.parent().unwrap().join("out/check.html");
    glint::check::html::write_page(&page, &checks, None).unwrap();
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(html.contains("<section class=\"check\" id=\"check\">\n<h2>glint check</h2>"), "{html}");
    // The findings in the console's order, the first the defect.
    let first = &c.analysis.findings[0];
    assert_eq!(first.word, "tone-curve");
    let items: Vec<&str> = html.match_indices("<li><span class=\"kind\">[").map(|(i, _)| &html[i..]).collect();
    assert_eq!(items.len(), c.analysis.findings.len());
    for (item, f) in items.iter().zip(&c.analysis.findings) {
        assert!(item.starts_with(&format!("<li><span class=\"kind\">[{} ", f.word)), "{item:.80}");
    }
    assert!(html.contains("gamma of 2.2 applied once too often"), "{html:.2000}");
    assert!(html.contains("theirs 4.500 s"));
    // Theirs, glint and the FLIP map (there is no reference beside this scene), each a PNG of
    // theirs' size (the thumbnails of a 160-pixel-wide image are not shrunk).
    let mut alts = Vec::new();
    for (i, _) in html.match_indices("<img ") {
        let tag = &html[i..i + html[i..].find('>').unwrap()];
        let b64 = tag.split("src=\"data:image/png;base64,").nth(1).unwrap().split('"').next().unwrap();
        let png = page.with_file_name(format!("img{}.png", alts.len()));
        std::fs::write(&png, unbase64(b64)).unwrap();
        let img = glint::image::read_png(&png).unwrap();
        assert_eq!((img.width, img.height), (student.width, student.height));
        alts.push(tag.split("alt=\"").nth(1).unwrap().split('"').next().unwrap().to_string());
    }
    assert_eq!(alts, ["theirs", "glint", "FLIP: theirs vs glint"]);
    assert!(html.contains("no reference"));
}

#[test]
fn a_course_scene_without_its_sphere_is_named_missing() {
    let Some(root) = common::corpus_root() else {
        eprintln!("SKIPPED: the course scenes (../shared/scenes) are not here");
        return;
    };
    let scene = root.join("hw1/inputs/simple.json");
    let text = std::fs::read_to_string(&scene).unwrap();
    let sphere = r#""Sphere": {
        "_id": "1",
        "Material": "1",
        "Center": "8",
        "Radius": "0.3"
      },"#;
    assert_eq!(text.matches(sphere).count(), 1, "simple.json changed");
    let dir = std::env::temp_dir().join(format!("glint-check-course-{}", std::process::id()));
    let theirs = dir.join("theirs");
    std::fs::create_dir_all(&theirs).unwrap();
    write_png(&theirs.join("simple.png"), &render_text(&dir, &text.replace(sphere, ""))).unwrap();
    let opts = CheckOptions { theirs, ..Default::default() };
    let c = check_scene(&scene, &opts, &GeometryCache::new()).remove(0);
    eprintln!("{}", glint::check::output::to_text(&c));
    assert_eq!(c.error, None);
    assert!(c.reference.as_ref().is_some_and(|r| r.ends_with("hw1/reference/simple.png")), "{:?}", c.reference);
    assert!(c.glint_vs_reference.is_some_and(|s| s.psnr > 50.0), "{:?}", c.glint_vs_reference);
    let first = c.analysis.findings.first().expect("a finding");
    assert_eq!((first.word, first.object), ("missing-object", Some(2)), "{first:?}");
    assert!(first.text.starts_with("object 3 (Sphere id 1, material 1, diffuse) is missing"), "{}", first.text);
}

/// Records what a check tells its progress.
#[derive(Default)]
struct Recorder {
    stages: std::sync::Mutex<Vec<(String, String, u64)>>,
    pixels: std::sync::atomic::AtomicU64,
}

impl glint::check::Progress for Recorder {
    fn stage(&self, image: &str, what: &str, pixels: u64) {
        self.stages.lock().unwrap().push((image.to_string(), what.to_string(), pixels));
    }

    fn pixels(&self, n: u64) {
        self.pixels.fetch_add(n, std::sync::atomic::Ordering::Relaxed);
    }
}

#[test]
fn each_render_of_a_check_is_announced_to_its_progress() {
    // A half-pixel shift: the check renders glint's image, the AOVs and a shifted image.
    let (scene, theirs) = setup("progress");
    let mut p = prepare(&scene);
    let cam = &mut p.scene.cameras[0];
    let pixels = u64::from(cam.width) * u64::from(cam.height);
    let [l, r, b, t] = cam.near_plane;
    let (hx, hy) = (0.5 * (r - l) / cam.width as f32, 0.5 * (t - b) / cam.height as f32);
    cam.near_plane = [l - hx, r - hx, b + hy, t + hy];
    write_png(&theirs.join("check_room.png"), &image_of(&p)).unwrap();
    let opts = CheckOptions { theirs, ..Default::default() };
    let progress = Recorder::default();
    let c = glint::check::check_scene_with(&scene, &opts, &GeometryCache::new(), &progress).remove(0);
    assert_eq!(c.analysis.findings[0].word, "shift");
    let stages = progress.stages.into_inner().unwrap();
    let whats: Vec<&str> = stages.iter().map(|s| s.1.as_str()).collect();
    assert_eq!(whats[..3], ["loading and building the scene", "glint's image", "the AOVs (object ids, masks)"]);
    let renders = stages.iter().filter(|s| s.2 == pixels).count();
    assert!(whats.iter().any(|w| w.starts_with("glint's image shifted by")), "{whats:?}");
    assert!(stages[1..].iter().all(|s| s.0 == "check_room.png"), "{stages:?}");
    // Every render with a pixel count reports all its pixels.
    assert_eq!(progress.pixels.into_inner(), renders as u64 * pixels);
}
