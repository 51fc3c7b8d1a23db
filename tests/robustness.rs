//! Bad input through the `glint` binary: one test per class of problem, each asserting the exit
//! status, that the message names the file, line, column and scene path and says what was found
//! and what is accepted, and that a failed render leaves no image behind.

use std::path::{Path, PathBuf};
use std::process::Command;

/// A small scene that renders; tests break one thing in it with [`edit`].
const BASE: &str = r#"{"Scene": {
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

/// `BASE` with each `(from, to)` replaced (each `from` must occur).
fn edit(edits: &[(&str, &str)]) -> String {
    let mut s = BASE.to_string();
    for (from, to) in edits {
        assert!(s.contains(from), "BASE has no {from:?}");
        s = s.replacen(from, to, 1);
    }
    s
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

/// A fresh, empty directory for one test.
fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("glint-robust-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

struct Run {
    code: Option<i32>,
    stderr: String,
    stdout: String,
}

/// Runs glint in `cwd` (so that messages name files as a user typing relative paths sees them).
fn glint_in(cwd: &Path, args: &[&str], files: &[&Path]) -> Run {
    let out = Command::new(env!("CARGO_BIN_EXE_glint")).current_dir(cwd).args(args).args(files).output().unwrap();
    Run {
        code: out.status.code(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
    }
}

fn glint(args: &[&str], files: &[&Path]) -> Run {
    glint_in(&std::env::temp_dir(), args, files)
}

/// Writes `scene` as `dir/NAME` and renders it into `dir/out` from `dir` (quietly, plus `extra`).
fn render(dir: &Path, name: &str, scene: &[u8], extra: &[&str]) -> Run {
    std::fs::write(dir.join(name), scene).unwrap();
    let mut args = vec!["render", "-q"];
    args.extend_from_slice(extra);
    let r = glint_in(dir, &args, &[Path::new(name), Path::new("-o"), Path::new("out")]);
    assert_ne!(r.code, Some(101), "glint panicked:\n{}", r.stderr);
    assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
    r
}

/// The files in `dir/out` (none when it does not exist).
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
fn the_base_scene_renders_cleanly() {
    let dir = temp_dir("base");
    let r = render(&dir, "base.json", BASE.as_bytes(), &["--strict"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(r.stderr.is_empty(), "{}", r.stderr);
    assert_eq!(images(&dir), ["out.png"]);
}

#[test]
fn malformed_and_truncated_json() {
    let dir = temp_dir("malformed");
    let bad = edit(&[(r#""Up": "0 1 0","#, r#""Up" "0 1 0","#)]);
    let r = render(&dir, "bad.json", bad.as_bytes(), &[]);
    let at = loc(&bad, r#""Up" "#, r#""0 1 0""#);
    fails(&r, &dir, &[&format!("bad.json:{at}: malformed JSON: expected ':' after key \"Up\", found '\"'")]);

    let cut = &BASE[..BASE.find("\"Objects\"").unwrap() + 30];
    let r = render(&dir, "cut.json", cut.as_bytes(), &[]);
    let open = loc(BASE, "\"Mesh\": ", "{");
    fails(&r, &dir, &["cut.json:", "malformed JSON", &format!("the object that begins at {open}"), "truncated"]);

    let comma = edit(&[(r#""Radius": "1"}"#, r#""Radius": "1",}"#)]);
    let r = render(&dir, "comma.json", comma.as_bytes(), &[]);
    fails(
        &r,
        &dir,
        &[&format!("comma.json:{}:", loc(&comma, "\"Radius\": \"1\",", "}")), "JSON allows no comma before '}'"],
    );
}

#[test]
fn empty_file_and_binary_garbage() {
    let dir = temp_dir("garbage");
    let r = render(&dir, "empty.json", b"", &[]);
    fails(&r, &dir, &["empty.json:1:1: malformed JSON: the file is empty"]);
    let r = render(&dir, "blank.json", b"  \n\n ", &[]);
    fails(&r, &dir, &["blank.json:3:2: malformed JSON: the file is empty"]);

    let garbage: Vec<u8> = (0..4000u32).map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8).collect();
    let r = render(&dir, "garbage.json", &garbage, &[]);
    fails(&r, &dir, &["garbage.json:1:", "the file is not UTF-8 text"]);
    let r = render(&dir, "nul.json", b"{\"Scene\": \0\0\0}", &[]);
    fails(&r, &dir, &["nul.json:1:11: malformed JSON", "looks like a binary file"]);
    let r = render(&dir, "mesh.json", b"ply\nformat ascii 1.0\nend_header\n", &[]);
    fails(&r, &dir, &["mesh.json:1:1", "this is a PLY mesh, not a scene"]);
    let r = render(&dir, "utf16.json", b"\xff\xfe{\0\"\0", &[]);
    fails(&r, &dir, &["utf16.json:1:1: the file is not UTF-8 text", "this file is UTF-16 text; save it as UTF-8"]);
    let r = render(&dir, "old.json", b"<Scene><Cameras/></Scene>", &[]);
    fails(&r, &dir, &["old.json:1:1", "XML scene"]);
}

#[test]
fn extreme_nesting_is_refused() {
    let dir = temp_dir("nesting");
    let deep = format!("{{\"Scene\": {}\"1\"{}}}", "[".repeat(100_000), "]".repeat(100_000));
    let r = render(&dir, "deep.json", deep.as_bytes(), &[]);
    fails(&r, &dir, &["deep.json:1:", "nesting deeper than 256 levels"]);
}

#[test]
fn missing_scene_root_or_cameras() {
    let dir = temp_dir("root");
    let r = render(&dir, "root.json", br#"{"scene": {}}"#, &[]);
    fails(&r, &dir, &["root.json:1:1: no \"Scene\" object at the root; the root has scene", "= help:"]);
    let r = render(&dir, "list.json", b"[1, 2]", &[]);
    fails(&r, &dir, &["list.json:1:1: no \"Scene\" object at the root; the root is a list"]);
    let no_cams = edit(&[(BASE.lines().nth(2).unwrap(), ""), (BASE.lines().nth(3).unwrap(), "")]);
    let r = render(&dir, "nocam.json", no_cams.as_bytes(), &[]);
    fails(&r, &dir, &["nocam.json:1:11: Scene: the scene has no cameras", "= help: add Cameras.Camera"]);
    let empty = edit(&[(r#""Cameras": {"Camera": {"#, r#""Cameras": {"Camera": [], "x": {"#)]);
    let r = render(&dir, "empty.json", empty.as_bytes(), &[]);
    fails(&r, &dir, &["empty.json:3:14: Cameras: no Camera element"]);
}

#[test]
fn references_that_point_nowhere_are_all_reported_in_one_pass() {
    let dir = temp_dir("refs");
    let bad = edit(&[
        (
            r#""Mesh": {"_id": "1", "Material": "1", "Faces": {"_data": "1 2 3"}},"#,
            r#""Mesh": [{"_id": "1", "Material": "9", "Faces": {"_data": "1 2 3"}},
      {"_id": "5", "Material": "1", "Transformations": "t1 s4", "Faces": {"_data": "1 2 3"}},
      {"_id": "6", "Material": "1", "Faces": {"_data": "1 2 5"}}],
    "MeshInstance": [{"_id": "7", "_baseMeshId": "42"}, {"_id": "8", "_baseMeshId": "9"}, {"_id": "9", "_baseMeshId": "8"}],
    "Plane": {"_id": "1", "Material": "1", "Point": "0", "Normal": "0 1 0"},
    "Triangle": {"_id": "1", "Material": "1", "Indices": "1 2 77"},"#,
        ),
        (r#""Center": "4""#, r#""Center": "12""#),
    ]);
    let r = render(&dir, "refs.json", bad.as_bytes(), &[]);
    let f = "refs.json";
    fails(
        &r,
        &dir,
        &[
            &format!(
                "{f}:{}: Objects.Mesh[1].Material: unknown material id \"9\"",
                loc(&bad, "\"_id\": \"1\", \"Material\": ", "\"9\"")
            ),
            "= help: defined material ids: 1, 2",
            &format!(
                "{f}:{}: Objects.Mesh[2].Transformations: \"s4\" refers to Scaling 4, which is not defined",
                loc(&bad, "\"_id\": \"5\"", "\"t1 s4\"")
            ),
            "= help: the scene defines no Scaling",
            &format!(
                "{f}:{}: Objects.Mesh[3].Faces._data: face 1 uses vertex 5, which does not exist",
                loc(&bad, "\"_id\": \"6\"", "\"1 2 5\"")
            ),
            "= help: VertexData has 4 vertices, numbered from 1",
            &format!(
                "{f}:{}: Objects.MeshInstance[1]._baseMeshId: base mesh 42 does not exist",
                loc(&bad, "\"_id\": \"7\"", "\"42\"")
            ),
            "= help: defined Mesh/MeshInstance ids: 1, 5, 6, 7, 8, 9",
            "Objects.MeshInstance[3]._baseMeshId: instance cycle: Objects.MeshInstance[2] -> Objects.MeshInstance[3] -> Objects.MeshInstance[2]",
            &format!("{f}:{}: Objects.Plane.Point: vertex 0 does not exist", loc(&bad, "\"Point\": ", "\"0\"")),
            &format!(
                "{f}:{}: Objects.Triangle.Indices: vertex 77 does not exist",
                loc(&bad, "\"Indices\": ", "\"1 2 77\"")
            ),
            &format!("{f}:{}: Objects.Sphere.Center: vertex 12 does not exist", loc(&bad, "\"Center\": ", "\"12\"")),
        ],
    );
    assert_eq!(r.stderr.matches("error: ").count(), 8, "one error per problem:\n{}", r.stderr);
}

#[test]
fn wrong_counts_non_numbers_nan_and_infinities() {
    let dir = temp_dir("numbers");
    let cases: [(&str, &str, &str, &str); 6] = [
        (
            r#""Position": "0 0 0""#,
            r#""Position": "0 0""#,
            "Cameras.Camera.Position",
            "expected 3 numbers, found 2 in \"0 0\"",
        ),
        (
            r#""Position": "0 0 0""#,
            r#""Position": "0 zero 0""#,
            "Cameras.Camera.Position",
            "\"zero\" (item 2) is not a number",
        ),
        (
            r#""Radius": "1""#,
            r#""Radius": "nan""#,
            "Objects.Sphere.Radius",
            "number 1 is \"nan\"; only finite numbers are accepted",
        ),
        (
            r#""_data": "0 0 -1""#,
            r#""_data": "0 0 1e400""#,
            "Scene.Transformations.Translation._data",
            "number 3 is \"1e400\"; only finite",
        ),
        (
            r#""AmbientLight": "50 50 50""#,
            r#""AmbientLight": "50 1e19 50""#,
            "Lights.AmbientLight",
            "number 2 is \"1e19\", too large",
        ),
        (
            r#""NearPlane": "-1 1 -1 1""#,
            r#""NearPlane": ["-1 1 -1 1"]"#,
            "Cameras.Camera.NearPlane",
            "expected a string, found a list",
        ),
    ];
    for (i, (from, to, path, message)) in cases.into_iter().enumerate() {
        let bad = edit(&[(from, to)]);
        let value = &to[to.find(": ").unwrap() + 2..];
        let at = loc(&bad, to, value);
        let r = render(&dir, &format!("n{i}.json"), bad.as_bytes(), &[]);
        fails(&r, &dir, &[&format!("n{i}.json:{at}: {path}: {message}")]);
    }
}

#[test]
fn bad_resolutions_and_sample_counts() {
    let dir = temp_dir("resolution");
    let from = r#""ImageResolution": "8 8""#;
    for (i, res) in ["0 8", "-8 8", "8.5 8", "100000 8", "8"].iter().enumerate() {
        let bad = edit(&[(from, &format!(r#""ImageResolution": "{res}""#))]);
        let at = loc(&bad, "\"ImageResolution\": ", &format!("\"{res}\""));
        let r = render(&dir, &format!("r{i}.json"), bad.as_bytes(), &[]);
        let message = if *res == "8" {
            "expected 2 numbers, found 1"
        } else {
            "resolution must be two whole numbers from 1 to 65536"
        };
        fails(&r, &dir, &[&format!("r{i}.json:{at}: Cameras.Camera.ImageResolution: {message}")]);
    }
    // Fits the per-side limit, not memory: refused with the size it would need, before any work.
    let huge = edit(&[(from, r#""ImageResolution": "60000 60000""#)]);
    let r = render(&dir, "huge.json", huge.as_bytes(), &[]);
    let at = loc(&huge, "\"ImageResolution\": ", "\"60000 60000\"");
    fails(
        &r,
        &dir,
        &[
            &format!("huge.json:{at}: Cameras.Camera.ImageResolution: a 60000 x 60000 image needs 160.9 GiB"),
            "over 16.0 GiB",
        ],
    );

    for (i, n) in ["0", "-4", "1e3", "99999999999"].iter().enumerate() {
        let bad = edit(&[(r#""ImageName": "out.png""#, &format!(r#""ImageName": "out.png", "NumSamples": "{n}""#))]);
        let at = loc(&bad, "\"NumSamples\": ", &format!("\"{n}\""));
        let r = render(&dir, &format!("s{i}.json"), bad.as_bytes(), &[]);
        fails(
            &r,
            &dir,
            &[&format!("s{i}.json:{at}: Cameras.Camera.NumSamples: expected a whole number from 1 to 65536")],
        );
    }
}

#[test]
fn degenerate_cameras() {
    let dir = temp_dir("camera");
    let cases = [
        (
            r#""Gaze": "0 0 -1""#,
            r#""Gaze": "0 0 0""#,
            "Cameras.Camera.Gaze: the gaze direction is zero (Gaze is 0 0 0)",
        ),
        (r#""Up": "0 1 0""#, r#""Up": "0 0 2""#, "Cameras.Camera.Up: Up is zero or parallel to the gaze direction"),
        (r#""Up": "0 1 0""#, r#""Up": "0 0 0""#, "Cameras.Camera.Up: Up is zero or parallel to the gaze direction"),
        (
            r#""NearDistance": "1""#,
            r#""NearDistance": "0""#,
            "Cameras.Camera.NearDistance: the near distance must be positive, found 0",
        ),
        (
            r#""NearPlane": "-1 1 -1 1""#,
            r#""NearPlane": "1 1 -1 1""#,
            "Cameras.Camera.NearPlane: the near plane has zero width (left = right)",
        ),
        (
            r#""NearDistance": "1""#,
            r#""NearDistance": "1e-30""#,
            "Cameras.Camera.NearDistance: the camera's rays cannot be computed in 32-bit floats: NearDistance 1e-30",
        ),
        (
            r#""ImageName": "out.png""#,
            r#""ImageName": "..""#,
            "Cameras.Camera.ImageName: ImageName \"..\" has no file name",
        ),
    ];
    for (i, (from, to, message)) in cases.into_iter().enumerate() {
        let bad = edit(&[(from, to)]);
        let value = &to[to.find(": ").unwrap() + 2..];
        let at = loc(&bad, to, value);
        let r = render(&dir, &format!("c{i}.json"), bad.as_bytes(), &[]);
        fails(&r, &dir, &[&format!("c{i}.json:{at}: {message}")]);
    }
    let look = edit(&[(r#""Gaze": "0 0 -1""#, r#""_type": "lookAt", "GazePoint": "0 0 0", "FovY": "45""#)]);
    let r = render(&dir, "look.json", look.as_bytes(), &[]);
    fails(
        &r,
        &dir,
        &["look.json:3:", "Cameras.Camera.GazePoint: the gaze direction is zero (GazePoint equals Position)"],
    );
}

/// The scene with its mesh read from `mesh.ply` (written next to it).
fn ply_scene() -> String {
    edit(&[(r#""Faces": {"_data": "1 2 3"}"#, r#""Faces": {"_plyFile": "mesh.ply"}"#)])
}

fn ply_case(name: &str, ply: Option<&[u8]>, needles: &[&str]) {
    let dir = temp_dir(name);
    if let Some(bytes) = ply {
        std::fs::write(dir.join("mesh.ply"), bytes).unwrap();
    }
    let scene = ply_scene();
    let at = loc(&scene, "\"_plyFile\": ", "\"mesh.ply\"");
    let r = render(&dir, "s.json", scene.as_bytes(), &[]);
    let head = format!("s.json:{at}: Objects.Mesh.Faces._plyFile: ");
    let mut all = vec![head.as_str()];
    all.extend_from_slice(needles);
    fails(&r, &dir, &all);
}

const PLY_HEAD: &str = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
    element face 1\nproperty list uchar int vertex_indices\nend_header\n";

#[test]
fn ply_missing() {
    ply_case("ply-missing", None, &["PLY file \"mesh.ply\" cannot be opened", "= help: looked for"]);
}

#[test]
fn ply_not_a_ply_file() {
    ply_case(
        "ply-not",
        Some(b"solid ascii STL\nfacet normal 0 0 1\n"),
        &["mesh.ply: not a PLY file: the first line must be `ply`"],
    );
}

#[test]
fn ply_truncated() {
    let ply = format!("{PLY_HEAD}-1 -1 -3\n1 -1 -3\n0 1");
    ply_case(
        "ply-cut",
        Some(ply.as_bytes()),
        &["mesh.ply: PLY body ends at line 12 while reading vertex 2", "truncated"],
    );
}

#[test]
fn ply_header_claims_more_than_the_file_holds() {
    let ply = format!("{}-1 -1 -3\n1 -1 -3\n0 1 -3\n3 0 1 2\n", PLY_HEAD.replace("vertex 3", "vertex 4000000000"));
    ply_case("ply-lies", Some(ply.as_bytes()), &["mesh.ply: PLY body ends", "of the 4000000000 its header declares"]);
    let bin = b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n\0\0\0\0";
    ply_case("ply-lies-bin", Some(bin), &["PLY body ends at byte", "of the 4000000000 its header declares"]);
}

#[test]
fn ply_faces_index_past_the_vertices() {
    let ply = format!("{PLY_HEAD}-1 -1 -3\n1 -1 -3\n0 1 -3\n3 0 1 3\n");
    ply_case(
        "ply-index",
        Some(ply.as_bytes()),
        &["mesh.ply: PLY line 13: face 0 (0-based) has vertex index 3, out of range for 3 vertices"],
    );
}

/// Renders `s.json` in `dir` with the process's address space capped at 1 GiB (`ulimit -v`), so
/// that reading a file of gigabytes whole fails instead of merely taking seconds.
fn render_capped(dir: &Path) -> Run {
    let out = Command::new("sh")
        .current_dir(dir)
        .args(["-c", "ulimit -v 1048576 && exec \"$0\" render -q s.json -o out", env!("CARGO_BIN_EXE_glint")])
        .output()
        .unwrap();
    Run {
        code: out.status.code(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
    }
}

/// Issue 22: a PLY file is judged by its first line before the rest is read: 2 GiB of zeros is
/// "not a PLY file" at once (it was read whole first: 8.5 s and 2 GB, here more than the
/// process may have), and a file over the 4 GiB cap is refused by its size (sparse files: no
/// disk is spent).
#[test]
fn ply_files_are_judged_before_they_are_read() {
    for (name, size, needle) in [
        ("ply-zeros", 2u64 << 30, "mesh.ply: not a PLY file: the first line must be `ply`"),
        ("ply-huge", 5u64 << 30, "mesh.ply: the PLY file is 5.0 GiB; glint reads PLY files up to 4.0 GiB"),
    ] {
        let dir = temp_dir(name);
        let f = std::fs::File::create(dir.join("mesh.ply")).unwrap();
        if name == "ply-huge" {
            use std::io::Write;
            (&f).write_all(PLY_HEAD.as_bytes()).unwrap();
        }
        f.set_len(size).unwrap();
        std::fs::write(dir.join("s.json"), ply_scene()).unwrap();
        let r = render_capped(&dir);
        fails(&r, &dir, &[needle]);
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// The header is read (and checked) before the body: a `ply` line followed by megabytes without
/// `end_header` stops after the first MiB.
#[test]
fn ply_header_without_an_end_stops_at_one_mib() {
    let ply = format!("ply\nformat ascii 1.0\n{}", "comment nothing ends this header\n".repeat(70_000));
    ply_case("ply-endless", Some(ply.as_bytes()), &["PLY header has no `end_header` line in its first 1.0 MiB"]);
}

/// Data after the body the header declares is ignored with a warning that says how much, for
/// ascii and binary files; under --strict it fails the render.
#[test]
fn ply_data_after_the_declared_body_is_warned_about() {
    let ascii = format!("{PLY_HEAD}-1 -1 -3\n1 -1 -3\n0 1 -3\n3 0 1 2\n3 0 2 1\n\n");
    let mut bin = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n".to_vec();
    for v in [-1.0f32, -1.0, -3.0, 1.0, -1.0, -3.0, 0.0, 1.0, -3.0] {
        bin.extend_from_slice(&v.to_le_bytes());
    }
    bin.extend_from_slice(&[0; 12]);
    for (name, ply, bytes) in [("ply-tail-ascii", ascii.into_bytes(), 9), ("ply-tail-bin", bin, 12)] {
        let dir = temp_dir(name);
        std::fs::write(dir.join("mesh.ply"), &ply).unwrap();
        let r = render(&dir, "s.json", ply_scene().as_bytes(), &[]);
        assert_eq!(r.code, Some(0), "{}", r.stderr);
        let warning = format!("mesh.ply: {bytes} byte(s) after the body its header declares, ignored");
        assert!(r.stderr.contains(&warning), "{name}: no {warning:?} in\n{}", r.stderr);
        assert_eq!(images(&dir), ["out.png"]);
    }
}

#[test]
fn suspicious_input_warns_renders_and_fails_under_strict() {
    let dir = temp_dir("warn");
    let odd = edit(&[
        (r#""Radius": "1""#, r#""Radius": "-1""#),
        (r#"{"_id": "2"}"#, r#"{"_id": "2", "_type": "velvet", "Sheen": "1"}"#),
        (r#""_data": "1 2 3""#, r#""_data": "1 2 3  1 1 2""#),
        (r#""MaxRecursionDepth": "2""#, r#""MaxRecursionDepth": "1000000""#),
    ]);
    let r = render(&dir, "odd.json", odd.as_bytes(), &[]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    for needle in [
        format!(
            "warning: odd.json:{}: Objects.Sphere.Radius: negative radius; its absolute value 1 is used",
            loc(&odd, "\"Radius\": ", "\"-1\"")
        ),
        format!(
            "warning: odd.json:{}: Materials.Material[2]._type: unknown material type \"velvet\"; rendered as a plain",
            loc(&odd, "\"_type\": ", "\"velvet\"")
        ),
        "= help: known types: mirror, conductor, dielectric".into(),
        format!(
            "warning: odd.json:{}: Materials.Material[2].Sheen: unknown key, ignored",
            loc(&odd, "\"Sheen\": ", "\"1\"")
        ),
        format!(
            "warning: odd.json:{}: Objects.Mesh.Faces._data: 1 zero-area face(s) skipped (the first is face 2, vertices 1 1 2)",
            loc(&odd, "\"Faces\": ", "\"1 2 3  1 1 2\"")
        ),
        "Scene.MaxRecursionDepth: MaxRecursionDepth 1000000 is above glint's limit; 32 is used".into(),
    ] {
        assert!(r.stderr.contains(&needle), "stderr lacks {needle:?}:\n{}", r.stderr);
    }
    assert_eq!(images(&dir), ["out.png"]);

    let strict = temp_dir("strict");
    let r = render(&strict, "odd.json", odd.as_bytes(), &["--strict"]);
    fails(
        &r,
        &strict,
        &[
            "error: odd.json:",
            "Objects.Sphere.Radius: negative radius",
            "unknown key",
            "--strict: the warnings above are errors; no image written",
        ],
    );
    assert!(!r.stderr.contains("warning:"), "{}", r.stderr);
}

#[test]
fn image_names_cannot_escape_the_output_directory() {
    let dir = temp_dir("escape");
    let outside = dir.join("escaped.png");
    let abs = dir.join("abs").join("absolute.png");
    let scene = edit(&[(
        r#""ImageName": "out.png"}}"#,
        &format!(
            r#""ImageName": "../escaped.png"}}, {{"_id": "2", "Position": "0 0 0", "Gaze": "0 0 -1", "Up": "0 1 0",
    "NearPlane": "-1 1 -1 1", "NearDistance": "1", "ImageResolution": "8 8", "ImageName": "{}"}}, {{"_id": "3", "Position": "0 0 0", "Gaze": "0 0 -1", "Up": "0 1 0",
    "NearPlane": "-1 1 -1 1", "NearDistance": "1", "ImageResolution": "8 8", "ImageName": "..\\..\\win.jpg"}}, {{"_id": "4", "Position": "0 0 0", "Gaze": "0 0 -1", "Up": "0 1 0",
    "NearPlane": "-1 1 -1 1", "NearDistance": "1", "ImageResolution": "8 8", "ImageName": "../hdr/linear.exr"}}]}}"#,
            abs.display()
        ),
    )]);
    let scene = scene.replace(r#""Cameras": {"Camera": {"#, r#""Cameras": {"Camera": [{"#);
    let r = render(&dir, "escape.json", scene.as_bytes(), &[]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert_eq!(images(&dir), ["absolute.png", "escaped.png", "linear.exr", "win.png"]);
    // A float format's name keeps its extension, and the file is in that format.
    let exr = std::fs::read(dir.join("out/linear.exr")).unwrap();
    assert_eq!(exr[..4], [0x76, 0x2f, 0x31, 0x01], "an OpenEXR file");
    assert!(!outside.exists() && !abs.exists());
    assert!(r.stderr.contains(&format!(
        "escape.json:{}: Cameras.Camera[1].ImageName: ImageName \"../escaped.png\" has directory parts; the image is written as escaped.png in the output directory",
        loc(&scene, "\"ImageName\": ", "\"../escaped.png\"")
    )), "{}", r.stderr);
    assert!(
        r.stderr.contains(
            "ImageName \"..\\..\\win.jpg\" has directory parts and is not a .png, .exr, .hdr or .pfm; the image is written as win.png"
        ),
        "{}",
        r.stderr
    );
    assert!(r.stderr.contains("glint writes .png (8-bit) and .exr, .hdr, .pfm (linear float) images"), "{}", r.stderr);
    assert!(
        r.stderr.contains("ImageName \"../hdr/linear.exr\" has directory parts; the image is written as linear.exr"),
        "{}",
        r.stderr
    );
}

#[test]
fn a_failure_after_loading_leaves_no_image() {
    // Two cameras and a PLY file that is cut short: the scene loads, then fails while building.
    let dir = temp_dir("late");
    std::fs::write(dir.join("mesh.ply"), format!("{PLY_HEAD}-1 -1 -3\n")).unwrap();
    let second = r#"{"_id": "2", "Position": "0 0 1", "Gaze": "0 0 -1", "Up": "0 1 0", "NearPlane": "-1 1 -1 1", "ImageResolution": "4 4", "ImageName": "two.png"}"#;
    let scene = ply_scene()
        .replace(r#""Camera": {"#, r#""Camera": [{"#)
        .replace(r#""ImageName": "out.png"}}"#, &format!(r#""ImageName": "out.png"}}, {second}], "Lens": "1"}}"#));
    let r = render(&dir, "late.json", scene.as_bytes(), &[]);
    let at = loc(&scene, "\"_plyFile\": ", "\"mesh.ply\"");
    fails(
        &r,
        &dir,
        &[
            &format!("error: late.json:{at}: Objects.Mesh.Faces._plyFile: mesh.ply: PLY body ends"),
            "warning: late.json:4:",
            "Cameras.Lens: unknown key",
        ],
    );

    // Several scenes: the good ones are written, the bad one is not, and the exit status says so.
    let many = temp_dir("many");
    std::fs::write(many.join("a.json"), edit(&[(r#""out.png""#, r#""a.png""#)])).unwrap();
    std::fs::write(
        many.join("b.json"),
        edit(&[(r#""Material": "2""#, r#""Material": "3""#), (r#""out.png""#, r#""b.png""#)]),
    )
    .unwrap();
    std::fs::write(many.join("c.json"), edit(&[(r#""out.png""#, r#""c.png""#)])).unwrap();
    let out = many.join("out");
    let r = glint(&["render", "-q"], &[&many, Path::new("-o"), &out]);
    assert_eq!(r.code, Some(1), "{}", r.stderr);
    assert!(
        r.stderr.contains("b.json:11:40: Objects.Sphere.Material: unknown material id \"3\"")
            && r.stderr.contains("1 of 3 scene(s) failed"),
        "{}",
        r.stderr
    );
    assert_eq!(images(&many), ["a.png", "c.png"]);
}

#[test]
fn command_line_problems_exit_2_and_help_documents_every_flag() {
    for args in
        [&["render"][..], &["render", "x.json", "--threads", "0"], &["render", "x.json", "--bogus"], &["paint"], &[]]
    {
        let r = glint(args, &[]);
        assert_eq!(r.code, Some(2), "{args:?}: {}", r.stderr);
    }
    let help = glint(&["render", "--help"], &[]);
    assert_eq!(help.code, Some(0));
    for flag in [
        "--output-dir",
        "--threads",
        "--stats",
        "--quiet",
        "--strict",
        "--cull-backfaces",
        "--quantize",
        "Exit status: 0 success, 1",
        "2 bad command line",
    ] {
        assert!(help.stdout.contains(flag), "render --help lacks {flag}:\n{}", help.stdout);
    }
    let top = glint(&["--help"], &[]);
    assert!(
        top.stdout.contains("render") && top.stdout.contains("compare") && top.stdout.contains("Exit status"),
        "{}",
        top.stdout
    );
    let readme = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    assert!(
        readme.contains("**0** success, **1**") && readme.contains("**2** bad command line"),
        "README lost the exit codes"
    );
    assert!(readme.contains("--strict"), "README does not mention --strict");
}

#[test]
fn files_that_cannot_be_read() {
    let dir = temp_dir("unreadable");
    let r = glint(&["render", "-q"], &[&dir.join("nope.json"), Path::new("-o"), &dir.join("out")]);
    fails(&r, &dir, &["nope.json: No such file or directory"]);
    assert!(!r.stderr.contains("nope.json: nope.json"), "the file is named once:\n{}", r.stderr);
    let r = glint(&["render", "-q"], &[&dir, Path::new("-o"), &dir.join("out")]);
    fails(&r, &dir, &["the directory holds no .json or .xml scene files"]);
    // A device would never end: refused without reading it.
    #[cfg(unix)]
    {
        let r = glint(&["render", "-q"], &[Path::new("/dev/zero"), Path::new("-o"), &dir.join("out")]);
        fails(&r, &dir, &["/dev/zero: is not a regular file"]);
    }
    // The output directory is a file.
    let file = dir.join("file");
    std::fs::write(&file, "x").unwrap();
    std::fs::write(dir.join("ok.json"), BASE).unwrap();
    let r = glint(&["render", "-q"], &[&dir.join("ok.json"), Path::new("-o"), &file]);
    assert_eq!(r.code, Some(1), "{}", r.stderr);
    assert!(r.stderr.contains("cannot create the output directory"), "{}", r.stderr);
}

#[test]
fn two_scenes_of_a_batch_writing_one_image_name() {
    let dir = temp_dir("clash");
    std::fs::write(dir.join("a.json"), BASE).unwrap();
    std::fs::write(dir.join("b.json"), edit(&[("\"AmbientLight\": \"50 50 50\"", "\"AmbientLight\": \"90 90 90\"")]))
        .unwrap();
    let run = |extra: &[&str]| {
        let _ = std::fs::remove_dir_all(dir.join("out"));
        let mut args = vec!["render", "-q"];
        args.extend_from_slice(extra);
        glint_in(&dir, &args, &[Path::new("a.json"), Path::new("b.json"), Path::new("-o"), Path::new("out")])
    };
    // A warning that names both scenes, before b renders; b's image replaces a's.
    let r = run(&[]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(
        r.stderr.contains("warning: b.json: camera 1 writes out/out.png, as a.json (camera 1) does: the later image replaces the earlier"),
        "{}",
        r.stderr
    );
    let b_image = std::fs::read(dir.join("out/out.png")).unwrap();
    // With --strict, b fails before it renders and a's image stays.
    let r = run(&["--strict"]);
    assert_eq!(r.code, Some(1), "{}", r.stderr);
    assert!(
        r.stderr.contains(
            "error: b.json: camera 1 writes out/out.png, as a.json (camera 1) does: --strict: no image written"
        ),
        "{}",
        r.stderr
    );
    assert_ne!(std::fs::read(dir.join("out/out.png")).unwrap(), b_image, "a's image was replaced");
    // (Two cameras of one scene with one name: the loader's warning, Cameras.Camera[2].ImageName.)
}

#[test]
fn control_characters_in_scene_text_and_paths_are_escaped() {
    let dir = temp_dir("controls");
    // A NUL and a newline in a key, echoed by its message.
    let scene =
        edit(&[("\"ImageName\": \"out.png\"", "\"ImageName\": \"out.png\", \"X\\u0000\\nerror: forged\": \"1\"")]);
    let r = render(&dir, "nul.json", scene.as_bytes(), &[]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(!r.stderr.contains('\0'), "{:?}", r.stderr);
    assert!(!r.stderr.lines().any(|l| l.starts_with("error: forged")), "{}", r.stderr);
    assert!(r.stderr.contains("\\0\\nerror: forged"), "{}", r.stderr);
    // A scene path with a newline: one error line, the newline shown as \n.
    let name = "bad\nerror: forged.json";
    let r = render(&dir, name, b"{\"Scene\": ", &[]);
    assert_eq!(r.code, Some(1), "{}", r.stderr);
    assert!(!r.stderr.lines().any(|l| l.starts_with("error: forged")), "{}", r.stderr);
    assert!(r.stderr.contains("bad\\nerror: forged.json"), "{}", r.stderr);
    // And a path that is not there at all.
    let r =
        glint_in(&dir, &["render", "-q"], &[Path::new("gone\nerror: forged.json"), Path::new("-o"), Path::new("out")]);
    assert_eq!(r.code, Some(1), "{}", r.stderr);
    assert!(!r.stderr.lines().any(|l| l.starts_with("error: forged")), "{}", r.stderr);
}

#[test]
fn temporary_files_of_killed_runs_are_removed_on_the_next() {
    let dir = temp_dir("stale");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    // No process has pid 999999999 (Linux's pid_max is at most 4194304); this test's process
    // is alive, and the other two are not our naming.
    let live = format!(".out.png.tmp-{}-0", std::process::id());
    let names = [".out.png.tmp-999999999-3", live.as_str(), ".notes.tmp-abc", "keep.tmp-999999999-0"];
    for n in names {
        std::fs::write(out.join(n), b"partial").unwrap();
    }
    let r = render(&dir, "base.json", BASE.as_bytes(), &[]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let mut left = images(&dir);
    left.sort();
    if cfg!(target_os = "linux") {
        assert_eq!(left, [".notes.tmp-abc", live.as_str(), "keep.tmp-999999999-0", "out.png"]);
    }
    // Quiet runs say nothing about it; a run that is not quiet notes what it removed.
    std::fs::write(out.join(".out.png.tmp-999999999-4"), b"partial").unwrap();
    let r = glint_in(&dir, &["render"], &[Path::new("base.json"), Path::new("-o"), Path::new("out")]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    if cfg!(target_os = "linux") {
        assert!(
            r.stderr.contains(
                "note: out: removed 1 temporary file(s) left by an interrupted run (.out.png.tmp-999999999-4)"
            ),
            "{}",
            r.stderr
        );
    }
}

#[test]
fn report_refuses_a_missing_images_folder_and_says_which_scenes_failed() {
    let dir = temp_dir("report");
    std::fs::write(dir.join("base.json"), BASE).unwrap();
    std::fs::write(dir.join("broken.json"), "{\"Scene\": ").unwrap();
    let page = |extra: &[&str]| {
        let mut args = vec!["report", "--images-out", "imgs", "-o", "page.html"];
        args.extend_from_slice(extra);
        glint_in(&dir, &args, &[Path::new("base.json"), Path::new("broken.json")])
    };
    // A missing --images folder is an error, not "no image found: render everything".
    let r = page(&["--images", "no-such-dir"]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(r.stderr.contains("error: --images no-such-dir: does not exist"), "{}", r.stderr);
    assert!(!dir.join("imgs").exists() && !dir.join("page.html").exists());
    // A scene that fails to parse is reported as failed, not as lacking a reference.
    let r = page(&[]);
    assert_eq!(r.code, Some(1), "{}", r.stderr);
    let html = std::fs::read_to_string(dir.join("page.html")).unwrap();
    assert_eq!(html.matches("no reference found").count(), 1, "only base.json lacks a reference");
    assert!(html.contains("the scene failed: no image to look a reference up for"));
}

/// `compare --diff`'s help describes the map it writes: equal pixels are a dim gray copy of
/// the image under test (src/image/diff.rs), not black.
#[test]
fn compare_diff_help_matches_the_map() {
    let r = glint(&["compare", "--help"], &[]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let help = r.stdout.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(!help.contains("black: equal"), "{help}");
    assert!(help.contains("pixels within 2 levels show a dim gray copy of the image under test"), "{help}");
    assert!(help.contains("blue: 8 levels; green: 16; yellow: 32; red: 64 or more"), "{help}");
}
