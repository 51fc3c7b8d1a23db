//! The `glint` binary: exit codes, output files and messages.

use std::path::{Path, PathBuf};
use std::process::Command;

fn glint() -> Command {
    Command::new(env!("CARGO_BIN_EXE_glint"))
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("glint-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

#[test]
fn render_writes_the_image_and_a_summary_line() {
    let out = temp_dir("render");
    let r = glint()
        .args(["render", "--quiet"])
        .arg(repo("tests/scenes/two_spheres_small.json"))
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(out.join("small.png").is_file());
    let r = glint()
        .arg("render")
        .arg(repo("tests/scenes/two_spheres_small.json"))
        .arg("--output-dir")
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(stdout.contains("64x64") && stdout.contains("Mrays/s"), "{stdout}");
    // No temporary files left behind.
    let names: Vec<_> = std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names.len(), 1, "{names:?}");
}

#[test]
fn bad_scene_exits_1_with_file_line_and_path_and_writes_nothing() {
    let out = temp_dir("bad");
    let scene = out.join("bad.json");
    std::fs::write(
        &scene,
        r#"{"Scene": {
  "Cameras": {"Camera": {"_id": "1", "Position": "0 0 0", "Gaze": "0 0 -1", "Up": "0 1 0",
     "NearPlane": "-1 1 -1 1", "NearDistance": "1", "ImageResolution": "8 8", "ImageName": "bad.png"}},
  "Materials": {"Material": {"_id": "1"}},
  "VertexData": {"_data": "0 0 -2 1 0 -2 0 1 -2"},
  "Objects": {"Mesh": {"_id": "1", "Material": "7", "Faces": {"_data": "1 2 3"}}}
}}"#,
    )
    .unwrap();
    let r = glint().arg("render").arg(&scene).arg("-o").arg(&out).output().unwrap();
    assert_eq!(r.status.code(), Some(1));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("bad.json:6:")
            && err.contains("Objects.Mesh.Material")
            && err.contains("unknown material id \"7\""),
        "{err}"
    );
    assert!(err.contains("defined material ids: 1"), "{err}");
    assert!(!out.join("bad.png").exists());
}

#[test]
fn bad_command_line_exits_2() {
    let r = glint().args(["render"]).output().unwrap();
    assert_eq!(r.status.code(), Some(2));
    let r = glint().args(["render", "x.json", "--no-such-flag"]).output().unwrap();
    assert_eq!(r.status.code(), Some(2));
    let r = glint().args(["--help"]).output().unwrap();
    assert_eq!(r.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&r.stdout).contains("Exit status"));
    for bad in [["--clamp", "0"], ["--clamp", "inf"], ["--texture-filter", "cubic"]] {
        let r = glint().args(["render", "examples/showcase.json"]).args(bad).output().unwrap();
        assert_eq!(r.status.code(), Some(2), "{bad:?}");
    }
}

#[test]
fn compare_reports_psnr_and_enforces_min_psnr() {
    let out = temp_dir("compare");
    glint()
        .arg("render")
        .arg("-q")
        .arg(repo("tests/scenes/two_spheres_small.json"))
        .arg("-o")
        .arg(&out)
        .status()
        .unwrap();
    let img = out.join("small.png");
    let r = glint().arg("compare").arg(&img).arg(&img).arg("--min-psnr").arg("40").output().unwrap();
    assert!(r.status.success());
    assert!(String::from_utf8_lossy(&r.stdout).contains("PSNR inf dB"));
    // Against a different image: the showcase is another size, which is an error (exit 1).
    glint().arg("render").arg("-q").arg(repo("examples/showcase.json")).arg("-o").arg(&out).status().unwrap();
    let r = glint().arg("compare").arg(&img).arg(out.join("showcase.png")).output().unwrap();
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("size"));
}

#[test]
fn render_writes_a_report_and_a_video_of_its_frames() {
    let out = temp_dir("video");
    let scene = repo("tests/scenes/two_spheres_small.json");
    let r = glint()
        .arg("render")
        .arg("-q")
        .arg(&scene)
        .arg("-o")
        .arg(&out)
        .arg("--report")
        .arg(out.join("run.json"))
        .arg("--video")
        .arg(out.join("anim.png"))
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let json = std::fs::read_to_string(out.join("run.json")).unwrap();
    assert!(json.contains("\"small.png\""), "{json}");
    assert!(json.contains("\"width\": 64") || json.contains("\"width\":64"), "{json}");
    // An animated PNG of the one frame: readable as a PNG of the frame's size.
    let video = glint::image::read_png(&out.join("anim.png")).unwrap();
    assert_eq!((video.width, video.height), (64, 64));
    // `glint video` on the output directory takes its PNG frames in name order.
    let r = glint().arg("video").arg(out.join("small.png")).arg("-o").arg(out.join("again.gif")).output().unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(String::from_utf8_lossy(&r.stdout).contains("1 frame(s)"));
}

/// Renders the small test scene into `out` once as `small.png` and once as `small.exr`.
fn render_png_and_exr(out: &Path) {
    let scene = std::fs::read_to_string(repo("tests/scenes/two_spheres_small.json")).unwrap();
    let exr_scene = out.join("exr.json");
    std::fs::write(&exr_scene, scene.replace("\"small.png\"", "\"small.exr\"")).unwrap();
    let r = glint()
        .args(["render", "-q"])
        .arg(repo("tests/scenes/two_spheres_small.json"))
        .arg(&exr_scene)
        .arg("-o")
        .arg(out)
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
}

#[test]
fn an_exr_image_name_writes_the_linear_film_and_compare_reads_it() {
    let out = temp_dir("exr");
    render_png_and_exr(&out);
    let (png, exr) = (out.join("small.png"), out.join("small.exr"));
    let film = glint::image::read_exr(&exr).unwrap();
    assert_eq!((film.width, film.height), (64, 64));
    // Developed as render develops a PNG, the EXR is the PNG byte for byte.
    assert_eq!(film.to_rgb8(glint::render::Quantize::Truncate), glint::image::read_png(&png).unwrap());
    assert!(film.pixels.iter().any(|p| p.max_element().fract() != 0.0), "the film is not quantized");

    let r = glint().arg("compare").arg(&exr).arg(&png).arg("--min-psnr").arg("99").output().unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(
        String::from_utf8_lossy(&r.stdout).lines().collect::<Vec<_>>(),
        [
            "PSNR inf dB, 0.00% of pixels differ by more than 8 levels (max 0 at 0,0)",
            "FLIP 0.0000 (mean; 0 for identical images)"
        ]
    );

    // Two EXRs: the 8-bit line, then the linear one; 10% brighter is a relative RMSE of 0.1.
    let brighter = out.join("brighter.exr");
    let scaled = glint::render::Film { pixels: film.pixels.iter().map(|p| *p * 1.1).collect(), ..film.clone() };
    glint::image::write_exr(&brighter, &scaled).unwrap();
    let (diff, flip_map) = (out.join("diff.png"), out.join("flip.png"));
    let r = glint()
        .arg("compare")
        .arg(&brighter)
        .arg(&exr)
        .arg("--diff")
        .arg(&diff)
        .arg("--flip-map")
        .arg(&flip_map)
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let stdout = String::from_utf8_lossy(&r.stdout);
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 4, "{stdout}");
    assert!(lines[0].starts_with("PSNR ") && !lines[0].starts_with("PSNR inf"), "{stdout}");
    assert!(lines[1].starts_with("relative RMSE 0.100000 in linear space (RMSE "), "{stdout}");
    // 10% brighter everywhere: the mean luminance ratio says so.
    assert!(lines[2].starts_with("mean luminance ratio 1.1000, block PSNR "), "{stdout}");
    // The perceptual difference of a 10% brighter image: small, not zero.
    let flip: f64 = lines[3].strip_prefix("FLIP ").and_then(|l| l.split(' ').next()).unwrap().parse().unwrap();
    assert!(flip > 0.0 && flip < 0.2, "{stdout}");
    assert_eq!(glint::image::read_png(&diff).unwrap().width, 64);
    assert_eq!(glint::image::read_png(&flip_map).unwrap().width, 64);
    let r = glint().arg("compare").arg(&exr).arg(&exr).output().unwrap();
    assert!(String::from_utf8_lossy(&r.stdout).contains("\nrelative RMSE 0.000000 in linear space (RMSE 0.000000)\n"));
}

#[test]
fn compare_refuses_a_diff_over_an_input_and_a_non_finite_min_psnr() {
    let out = temp_dir("compare-refuses");
    render_png_and_exr(&out);
    let (png, exr) = (out.join("small.png"), out.join("small.exr"));
    let before = std::fs::read(&png).unwrap();
    std::fs::create_dir_all(out.join("sub")).unwrap();
    for (diff, which) in [(png.clone(), "the image under test"), (out.join("sub/../small.exr"), "the reference")] {
        let r = glint().arg("compare").arg(&png).arg(&exr).arg("--diff").arg(&diff).output().unwrap();
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains(&format!("error: --diff {} is {which};", diff.display())), "{stderr}");
        assert!(r.stdout.is_empty());
    }
    assert_eq!(std::fs::read(&png).unwrap(), before, "the input is untouched");
    assert_eq!(glint::image::read_exr(&exr).unwrap().width, 64);

    for bad in ["nan", "inf", "-inf", "NaN", "infinity", "40dB"] {
        let r = glint().arg("compare").arg(&png).arg(&png).arg(format!("--min-psnr={bad}")).output().unwrap();
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{bad}: {stderr}");
        assert!(stderr.contains("--min-psnr"), "{bad}: {stderr}");
    }
    let r = glint().arg("compare").arg(&png).arg(&png).arg("--min-psnr=-3.5").output().unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
}

#[test]
fn quoted_globs_pick_frames_by_wildcard_and_range() {
    // Five frames, each writing its own image; a range picks two, a wildcard all, in name order.
    let dir = temp_dir("glob");
    let scene = std::fs::read_to_string(repo("tests/scenes/two_spheres_small.json")).unwrap();
    for i in 0..5 {
        std::fs::write(dir.join(format!("frame_00{i}.json")), scene.replace("small.png", &format!("f{i}.png")))
            .unwrap();
    }
    let render = |pattern: &str, out: &Path| {
        let r = glint().args(["render", "--quiet"]).arg(dir.join(pattern)).arg("-o").arg(out).output().unwrap();
        assert!(r.status.success(), "{pattern}: {}", String::from_utf8_lossy(&r.stderr));
        let mut names: Vec<String> =
            std::fs::read_dir(out).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        names.sort();
        names
    };
    assert_eq!(render("frame_00[1-2].json", &dir.join("range")), ["f1.png", "f2.png"]);
    assert_eq!(render("frame_*.json", &dir.join("all")).len(), 5);
    let r = glint().args(["render", "--quiet"]).arg(dir.join("nothing_*.json")).output().unwrap();
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("no file matches"));
}

#[test]
fn a_directory_renders_its_json_and_xml_scenes() {
    let dir = std::env::temp_dir().join(format!("glint-cli-dir-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("scenes")).unwrap();
    let json = std::fs::read_to_string(repo("tests/scenes/two_spheres_small.json")).unwrap();
    std::fs::write(dir.join("scenes/a.json"), &json).unwrap();
    let converted = dir.join("scenes/b.xml");
    let r = glint()
        .arg("convert")
        .arg(repo("tests/scenes/two_spheres_small.json"))
        .arg("-o")
        .arg(&converted)
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let xml = std::fs::read_to_string(&converted).unwrap();
    let name = json.split("\"ImageName\": \"").nth(1).and_then(|s| s.split('"').next()).unwrap().to_string();
    std::fs::write(&converted, xml.replace(&name, "from_xml.png")).unwrap();
    std::fs::write(dir.join("scenes/notes.txt"), "not a scene").unwrap();
    let out = dir.join("out");
    let r = glint().arg("render").arg("-q").arg(dir.join("scenes")).arg("-o").arg(&out).output().unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let a = std::fs::read(out.join(&name)).unwrap();
    assert_eq!(std::fs::read(out.join("from_xml.png")).unwrap(), a, "the XML renders differently");
}
