//! Bad XML through the `glint` binary, in the style of `tests/robustness.rs`: each class of problem
//! (unclosed and crossed tags, truncation, two roots, unknown entities, a DTD entity bomb, 100 000
//! levels of nesting, huge attributes, bytes that are not UTF-8) fails with exit status 1 and a
//! message naming file:line:col, never a panic or a hang, and leaves no image behind. The good
//! XML scene renders the same image as the JSON scene it spells.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// The scene of `tests/robustness.rs`'s BASE, spelled in XML.
const BASE: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<!-- The base scene: one camera, a triangle and a sphere. -->
<Scene>
    <MaxRecursionDepth>2</MaxRecursionDepth>
    <Cameras>
        <Camera id="1">
            <Position>0 0 0</Position>
            <Gaze>0 0 -1</Gaze>
            <Up>0 1 0</Up>
            <NearPlane>-1 1 -1 1</NearPlane>
            <NearDistance>1</NearDistance>
            <ImageResolution>8 8</ImageResolution>
            <ImageName>out.png</ImageName>
        </Camera>
    </Cameras>
    <Lights>
        <AmbientLight>50 50 50</AmbientLight>
        <PointLight id="1"><Position>0 2 0</Position><Intensity>100 100 100</Intensity></PointLight>
    </Lights>
    <Materials>
        <Material id="1"><AmbientReflectance>1 1 1</AmbientReflectance><DiffuseReflectance>1 1 1</DiffuseReflectance></Material>
        <Material id="2"/>
    </Materials>
    <Transformations><Translation id="1">0 0 -1</Translation></Transformations>
    <VertexData>
        -1 -1 -3
         1 -1 -3
         0  1 -3
         0  0 -5
    </VertexData>
    <Objects>
        <Mesh id="1"><Material>1</Material><Faces>1 2 3</Faces></Mesh>
        <Sphere id="2"><Material>2</Material><Center>4</Center><Radius>1</Radius></Sphere>
    </Objects>
</Scene>
"#;

const BASE_JSON: &str = r#"{"Scene": {
  "MaxRecursionDepth": "2",
  "Cameras": {"Camera": {"_id": "1", "Position": "0 0 0", "Gaze": "0 0 -1", "Up": "0 1 0",
    "NearPlane": "-1 1 -1 1", "NearDistance": "1", "ImageResolution": "8 8", "ImageName": "out.png"}},
  "Lights": {"AmbientLight": "50 50 50", "PointLight": {"_id": "1", "Position": "0 2 0", "Intensity": "100 100 100"}},
  "Materials": {"Material": [{"_id": "1", "AmbientReflectance": "1 1 1", "DiffuseReflectance": "1 1 1"}, {"_id": "2"}]},
  "Transformations": {"Translation": {"_id": "1", "_data": "0 0 -1"}},
  "VertexData": {"_data": "-1 -1 -3  1 -1 -3  0 1 -3  0 0 -5"},
  "Objects": {
    "Mesh": {"_id": "1", "Material": "1", "Faces": {"_data": "1 2 3"}},
    "Sphere": {"_id": "2", "Material": "2", "Center": "4", "Radius": "1"}
  }
}}"#;

/// `BASE` with `from` replaced by `to` (which must occur).
fn edit(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "BASE has no {from:?}");
    BASE.replacen(from, to, 1)
}

/// `line:col` (1-based, in characters) where `needle` first occurs after `after`.
fn loc(text: &str, after: &str, needle: &str) -> String {
    let start = text.find(after).unwrap_or_else(|| panic!("no {after:?}"));
    let at = start + text[start..].find(needle).unwrap_or_else(|| panic!("no {needle:?} after {after:?}"));
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().unwrap_or("").chars().count() + 1;
    format!("{line}:{col}")
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("glint-xml-robust-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

struct Run {
    code: Option<i32>,
    stderr: String,
    took: Duration,
}

/// Writes `scene` as `dir/NAME` and renders it into `dir/out` from `dir`.
fn render(dir: &Path, name: &str, scene: &[u8], extra: &[&str]) -> Run {
    std::fs::write(dir.join(name), scene).unwrap();
    let t = Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_glint"))
        .current_dir(dir)
        .args(["render", "-q"])
        .args(extra)
        .args([name, "-o", "out"])
        .output()
        .unwrap();
    let r =
        Run { code: out.status.code(), stderr: String::from_utf8_lossy(&out.stderr).into_owned(), took: t.elapsed() };
    assert_ne!(r.code, Some(101), "glint panicked:\n{}", r.stderr);
    assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
    assert!(r.took < Duration::from_secs(20), "{name} took {:?}", r.took);
    r
}

fn images(dir: &Path) -> Vec<String> {
    let Ok(rd) = std::fs::read_dir(dir.join("out")) else { return Vec::new() };
    let mut names: Vec<String> = rd.map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    names
}

/// Asserts a failed render (exit 1, no image) whose stderr holds every needle.
fn fails(r: &Run, dir: &Path, needles: &[&str]) {
    assert_eq!(r.code, Some(1), "{}", r.stderr);
    for n in needles {
        assert!(r.stderr.contains(n), "stderr lacks {n:?}:\n{}", r.stderr);
    }
    assert!(images(dir).is_empty(), "a failed render left {:?}", images(dir));
}

#[test]
fn the_xml_scene_renders_as_its_json_does() {
    let dir = temp_dir("base");
    let r = render(&dir, "base.xml", BASE.as_bytes(), &["--strict"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(r.stderr.is_empty(), "{}", r.stderr);
    let xml_image = std::fs::read(dir.join("out/out.png")).unwrap();
    std::fs::remove_dir_all(dir.join("out")).unwrap();
    let r = render(&dir, "base.json", BASE_JSON.as_bytes(), &["--strict"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert_eq!(std::fs::read(dir.join("out/out.png")).unwrap(), xml_image);
    // A BOM, CR LF line ends and an upper-case extension change nothing.
    std::fs::remove_dir_all(dir.join("out")).unwrap();
    let crlf = format!("\u{feff}{}", BASE.replace('\n', "\r\n"));
    let r = render(&dir, "crlf.XML", crlf.as_bytes(), &["--strict"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert_eq!(std::fs::read(dir.join("out/out.png")).unwrap(), xml_image);
}

#[test]
fn malformed_and_truncated_xml() {
    let dir = temp_dir("malformed");
    let bad = edit("<Up>0 1 0</Up>", "<Up>0 1 0</Gaze>");
    let r = render(&dir, "crossed.xml", bad.as_bytes(), &[]);
    let at = loc(&bad, "<Up>0 1 0", "</Gaze>");
    fails(&r, &dir, &[&format!("crossed.xml:{at}: malformed XML: expected the closing tag </Up>, found </Gaze>")]);

    let unclosed = edit("<Gaze>0 0 -1</Gaze>", "<Gaze>0 0 -1");
    let r = render(&dir, "unclosed.xml", unclosed.as_bytes(), &[]);
    fails(&r, &dir, &["unclosed.xml:", "malformed XML: expected the closing tag </Gaze>, found </Camera>"]);

    let cut = &BASE[..BASE.find("<Objects>").unwrap() + 20];
    let r = render(&dir, "cut.xml", cut.as_bytes(), &[]);
    let end = format!("{}:", cut.lines().count());
    fails(&r, &dir, &[&format!("cut.xml:{end}"), "malformed XML", "truncated"]);

    let two = format!("{BASE}<Scene/>\n");
    let r = render(&dir, "two.xml", two.as_bytes(), &[]);
    let at = format!("{}:1", BASE.lines().count() + 1);
    fails(&r, &dir, &[&format!("two.xml:{at}: malformed XML"), "second root"]);

    let entity = edit("<ImageName>out.png", "<ImageName>out&nbsp;.png");
    let r = render(&dir, "entity.xml", entity.as_bytes(), &[]);
    let at = loc(&entity, "<ImageName>", "&nbsp;");
    fails(&r, &dir, &[&format!("entity.xml:{at}: malformed XML: unknown entity &nbsp;")]);

    let r = render(&dir, "empty.xml", b"", &[]);
    fails(&r, &dir, &["empty.xml:1:1: malformed XML: the file is empty"]);
    let r = render(&dir, "json.xml", BASE_JSON.as_bytes(), &[]);
    fails(&r, &dir, &["json.xml:1:1: malformed XML", "this looks like a JSON scene"]);
}

#[test]
fn entity_bombs_deep_nesting_and_huge_attributes_are_bounded() {
    let dir = temp_dir("bombs");
    // A billion laughs: refused at its DOCTYPE, before any entity is expanded.
    let mut bomb = String::from("<?xml version=\"1.0\"?>\n<!DOCTYPE lolz [\n <!ENTITY lol \"lol\">\n");
    for i in 1..10 {
        let prev = if i == 1 { "lol".to_string() } else { format!("lol{}", i - 1) };
        bomb += &format!(" <!ENTITY lol{i} \"{}\">\n", format!("&{prev};").repeat(10));
    }
    bomb += "]>\n<Scene>&lol9;</Scene>\n";
    let r = render(&dir, "bomb.xml", bomb.as_bytes(), &[]);
    fails(&r, &dir, &["bomb.xml:2:1: malformed XML: a DOCTYPE (DTD) is not accepted"]);

    let deep = format!("<Scene>{}{}</Scene>", "<a>".repeat(100_000), "</a>".repeat(100_000));
    let r = render(&dir, "deep.xml", deep.as_bytes(), &[]);
    fails(&r, &dir, &["deep.xml:1:", "elements nested deeper than 256 levels"]);

    // A 64 MiB attribute: read, named in a warning without its value, and the scene renders.
    let huge = edit("<Scene>", &format!("<Scene note=\"{}\">", "x".repeat(64 << 20)));
    let r = render(&dir, "huge.xml", huge.as_bytes(), &[]);
    assert_eq!(r.code, Some(0), "{}", &r.stderr[..r.stderr.len().min(2000)]);
    assert!(r.stderr.contains("huge.xml:3:8: Scene._note: unknown key, ignored"), "{}", r.stderr);
    assert!(r.stderr.len() < 10_000, "the warning printed the value ({} bytes)", r.stderr.len());
}

#[test]
fn bytes_that_are_not_utf8_and_problems_in_meaning_are_located() {
    let dir = temp_dir("meaning");
    let mut bytes = BASE.as_bytes().to_vec();
    let at = BASE.find("<ImageName>").unwrap() + "<ImageName>".len();
    bytes.insert(at, 0xe9);
    let r = render(&dir, "latin1.xml", &bytes, &[]);
    fails(
        &r,
        &dir,
        &[
            &format!("latin1.xml:{}:", loc(BASE, "<ImageName>", "out.png")),
            "the file is not UTF-8 text (byte 0xe9",
            "save the file as UTF-8",
        ],
    );

    let dangling = edit("<Material>2</Material>", "<Material>7</Material>");
    let r = render(&dir, "dangling.xml", dangling.as_bytes(), &[]);
    let at = loc(&dangling, "<Sphere id=\"2\"><Material>", "7");
    fails(&r, &dir, &[&format!("dangling.xml:{at}: Objects.Sphere.Material: unknown material id \"7\"")]);

    let empty = edit("<ImageName>out.png</ImageName>", "<ImageName/>");
    let r = render(&dir, "empty.xml", empty.as_bytes(), &[]);
    let at = loc(&empty, "", "<ImageName/>");
    fails(
        &r,
        &dir,
        &[&format!(
            "empty.xml:{at}: Cameras.Camera.ImageName: expected a string, found nothing (null, or an empty XML element)"
        )],
    );

    let twice = edit("<Lights>", "<Lights><AmbientLight>1 1 1</AmbientLight></Lights>\n    <Lights>");
    let r = render(&dir, "twice.xml", twice.as_bytes(), &[]);
    let at = loc(&twice, "", "<Lights>");
    fails(
        &r,
        &dir,
        &[&format!("twice.xml:{at}: Scene.Lights: expected an object, found a list (or a repeated XML element)")],
    );

    let attr = edit("<Camera id=\"1\">", "<Camera id=\"1\" type=\"fisheye\">");
    let r = render(&dir, "attr.xml", attr.as_bytes(), &[]);
    let at = loc(&attr, "<Camera id=\"1\" ", "type");
    fails(&r, &dir, &[&format!("attr.xml:{at}: Cameras.Camera._type: unknown camera type \"fisheye\"")]);
}
