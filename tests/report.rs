//! `glint::report`: per-image records (JSON, CSV), the HTML report and its summary, entries
//! rendered or taken from an images folder, and the page checked in a real browser: headless
//! Chromium loads it with no console errors, its script runs to the end, and a screenshot shows
//! the table. Skipped with a message where Chromium is not installed (Debian:
//! `apt-get install -y chromium`).

use glint::image::{RgbImage, read_png, write_png};
use glint::report::{
    CollectOptions, ImageRecord, Measured, ReportEntry, Timings, build_report, collect_entries, write_records,
};
use glint::scene::GeometryCache;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> TempDir {
        let dir = std::env::temp_dir().join(format!("glint-report-test-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn gradient(w: u32, h: u32) -> RgbImage {
    let mut img = RgbImage::new(w, h);
    for y in 0..h {
        for x in 0..w {
            img.put(x, y, [(x * 255 / w) as u8, (y * 255 / h) as u8, ((x + y) * 97 % 256) as u8]);
        }
    }
    img
}

fn sample_records() -> Vec<ImageRecord> {
    let measured = Measured {
        width: 64,
        height: 48,
        spp: 4,
        timings: Timings { parse_s: 0.001, build_s: 0.0025, render_s: 0.5 },
        rays: 1_000_000,
    };
    let mut ok =
        ImageRecord::rendered(Path::new("scenes/a, b.json"), "say \"hi\".png", Path::new("out/x.png"), measured);
    ok.peak_memory_mib = Some(12.25);
    let failed =
        ImageRecord::failed(Path::new("bad.json"), None, "bad.json:3:4: Objects: unknown key, \"Foo\"\nline 2");
    vec![ok, failed]
}

/// Splits CSV text into records of fields (RFC 4180 quoting), to check what we wrote.
fn parse_csv(text: &str) -> Vec<Vec<String>> {
    let (mut rows, mut row, mut field) = (Vec::new(), Vec::new(), String::new());
    let mut chars = text.chars().peekable();
    let mut quoted = false;
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (true, '"') if chars.peek() == Some(&'"') => {
                chars.next();
                field.push('"');
            }
            (true, '"') => quoted = false,
            (true, c) => field.push(c),
            (false, '"') => quoted = true,
            (false, ',') => row.push(std::mem::take(&mut field)),
            (false, '\n') => {
                row.push(std::mem::take(&mut field));
                rows.push(std::mem::take(&mut row));
            }
            (false, c) => field.push(c),
        }
    }
    assert!(!quoted && field.is_empty() && row.is_empty(), "CSV does not end with a complete line");
    rows
}

#[test]
fn records_as_csv_quote_commas_quotes_and_newlines() {
    let dir = TempDir::new("csv");
    let path = dir.0.join("r.csv");
    write_records(&path, &sample_records()).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let rows = parse_csv(&text);
    assert_eq!(rows.len(), 3, "{text}");
    assert_eq!(
        rows[0].join(","),
        "scene,image,output,width,height,spp,parse_s,build_s,render_s,rays,mrays_per_s,peak_memory_mib,error"
    );
    assert_eq!(
        rows[1],
        [
            "scenes/a, b.json",
            "say \"hi\".png",
            "out/x.png",
            "64",
            "48",
            "4",
            "0.001000",
            "0.002500",
            "0.500000",
            "1000000",
            "2.000",
            "12.2",
            ""
        ]
    );
    assert_eq!(rows[2][0], "bad.json");
    assert_eq!(rows[2][12], "bad.json:3:4: Objects: unknown key, \"Foo\"\nline 2");
    assert!(rows[2][1..11].iter().all(String::is_empty), "{:?}", rows[2]);
    assert!(text.contains("\"scenes/a, b.json\",\"say \"\"hi\"\".png\",out/x.png,"), "{text}");
}

#[test]
fn records_as_json_escape_strings_and_use_null() {
    let dir = TempDir::new("json");
    let path = dir.0.join("r.JSON");
    write_records(&path, &sample_records()).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 4, "{text}");
    assert_eq!((lines[0], lines[3]), ("[", "]"));
    assert_eq!(
        lines[1],
        "  {\"scene\": \"scenes/a, b.json\", \"image\": \"say \\\"hi\\\".png\", \"output\": \"out/x.png\", \
         \"width\": 64, \"height\": 48, \"spp\": 4, \"parse_s\": 0.001000, \"build_s\": 0.002500, \
         \"render_s\": 0.500000, \"rays\": 1000000, \"mrays_per_s\": 2.000, \"peak_memory_mib\": 12.2, \
         \"error\": null},"
    );
    assert!(lines[2].starts_with("  {\"scene\": \"bad.json\", \"image\": null, \"output\": null, \"width\": null,"));
    assert!(
        lines[2].ends_with("\"error\": \"bad.json:3:4: Objects: unknown key, \\\"Foo\\\"\\nline 2\"}"),
        "{}",
        lines[2]
    );
    // An empty batch is an empty array; a bad extension is refused with the file's name.
    write_records(&path, &[]).unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "[\n]\n");
    let err = write_records(&dir.0.join("r.xml"), &[]).unwrap_err();
    assert!(err.to_string().contains("r.xml: unknown report format"), "{err}");
}

/// A small report: `a` equals its reference, `b` differs in a block, `c` has no reference,
/// `d` failed to render. Returns the page and the summary.
fn small_report(dir: &Path) -> (PathBuf, glint::report::Summary) {
    let img = gradient(96, 64);
    let mut changed = img.clone();
    for y in 10..20 {
        for x in 30..50 {
            changed.put(x, y, [255, 0, 0]);
        }
    }
    let write = |name: &str, img: &RgbImage| {
        let p = dir.join(name);
        write_png(&p, img).unwrap();
        p
    };
    let times = Some(Timings { parse_s: 0.01, build_s: 0.02, render_s: 0.3 });
    let entry = |name: &str, ours: Option<PathBuf>, reference: Option<PathBuf>| ReportEntry {
        scene: dir.join(format!("{name}.json")),
        image_name: format!("{name}.png"),
        ours,
        reference,
        timings: times,
        features: vec!["spheres".into(), "mirror <&>".into()],
        error: None,
    };
    let entries = vec![
        entry("a", Some(write("a.png", &img)), Some(write("a_ref.png", &img))),
        entry("b", Some(write("b.png", &changed)), Some(write("b_ref.png", &img))),
        entry("c", Some(write("c.png", &img)), None),
        ReportEntry { error: Some("d.json:1:1: Scene: <broken>".into()), ..entry("d", None, None) },
    ];
    let page = dir.join("report.html");
    let summary = build_report(&entries, &page).unwrap();
    (page, summary)
}

#[test]
fn report_page_and_summary() {
    let dir = TempDir::new("page");
    let (page, s) = small_report(&dir.0);
    assert_eq!((s.count, s.compared, s.without_reference, s.failed), (4, 2, 1, 1));
    assert_eq!(s.median_psnr, Some(f64::INFINITY));
    assert_eq!(s.worst.as_deref(), Some("b.png"));
    let min = s.min_psnr.unwrap();
    assert!(min > 5.0 && min < 30.0, "{min}");
    let lines: Vec<&str> = s.table.lines().collect();
    assert_eq!(lines.len(), 5, "{}", s.table);
    assert!(lines[0].starts_with("image") && lines[0].contains("PSNR dB"), "{}", lines[0]);
    let order: Vec<&str> = lines[1..].iter().map(|l| l.split_whitespace().next().unwrap()).collect();
    assert_eq!(order, ["d.png", "b.png", "a.png", "c.png"]);
    assert!(lines[1].contains("FAILED") && lines[1].contains("<broken>"), "{}", lines[1]);
    assert!(lines[3].contains("inf") && lines[4].contains("no ref"), "{}", s.table);
    assert!(s.line().starts_with("4 image(s): 2 compared, median PSNR inf dB, worst "), "{}", s.line());

    let html = std::fs::read_to_string(&page).unwrap();
    // Ours x3, references x2, difference and FLIP maps x2 (the two compared rows).
    assert_eq!(html.matches("src=\"data:image/png;base64,").count(), 9);
    assert_eq!(html.matches("alt=\"FLIP error map\"").count(), 2);
    assert!(html.contains(">FLIP</th>") && html.contains(">FLIP map</th>"));
    // FLIP 0 for the identical pair, more for the changed one.
    assert!(html.contains("<td class=\"num\" data-v=\"0.000000\">0.0000</td>"), "no FLIP 0 cell");
    // Without --their-times, no column of theirs.
    assert!(!html.contains(">Theirs</th>") && !html.contains("num theirs"));
    for remote in ["http:", "https:", "src=\"file:", "src=\"/"] {
        assert!(!html.contains(remote), "the page refers to {remote}");
    }
    assert!(html.contains("mirror &lt;&amp;&gt;") && html.contains("&lt;broken&gt;"));
    let pos = |name: &str| html.find(&format!("<div class=\"name\">{name}</div>")).unwrap();
    assert!(pos("d.png") < pos("b.png") && pos("b.png") < pos("a.png") && pos("a.png") < pos("c.png"));
    assert!(html.contains("<title>glint report</title>") && html.contains("document.title += ': ok'"));
}

#[test]
fn their_times_get_a_column_beside_glints() {
    use glint::report::{ReportOptions, TheirTimes, build_report_with};
    let dir = TempDir::new("their-times");
    let img = gradient(32, 16);
    let (ours, reference) = (dir.0.join("a.png"), dir.0.join("a_ref.png"));
    write_png(&ours, &img).unwrap();
    write_png(&reference, &img).unwrap();
    let entry = |name: &str| ReportEntry {
        scene: dir.0.join(format!("hw1/inputs/{name}.json")),
        image_name: format!("{name}.png"),
        ours: Some(ours.clone()),
        reference: Some(reference.clone()),
        timings: Some(Timings { parse_s: 0.0, build_s: 0.0, render_s: 0.5 }),
        ..Default::default()
    };
    let (times, warnings) = TheirTimes::parse("scene,seconds\nhw1/inputs/a.json,2\nb.json,x\n", "t.csv");
    assert_eq!(warnings, ["t.csv:3: \"x\" is not a number of seconds (0 or more); line skipped"]);
    let opts = ReportOptions { their_times: Some(times), ..Default::default() };
    let page = dir.0.join("r.html");
    build_report_with(&[entry("a"), entry("b")], &page, &opts).unwrap();
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(html.contains(">Theirs</th>"));
    assert!(html.contains("<td class=\"num theirs\" data-v=\"2.000000\">2.000 s (4.0x glint&#39;s)</td>"), "{html}");
    assert!(html.contains("<td class=\"num theirs\" data-v=\"-1\">-</td>"));
}

#[test]
fn entries_rendered_then_taken_from_an_images_folder() {
    let dir = TempDir::new("collect");
    let root = dir.0.join("scenes");
    let inputs = root.join("hw9/inputs/sub");
    std::fs::create_dir_all(&inputs).unwrap();
    std::fs::create_dir_all(root.join("hw9/reference/sub")).unwrap();
    let scene = inputs.join("small.json");
    let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes/two_spheres_small.json");
    std::fs::copy(source, &scene).unwrap();
    let missing = inputs.join("missing.json");
    let scenes = [scene.clone(), missing.clone()];

    let opts = CollectOptions { scenes_root: Some(root.clone()), out_dir: dir.0.join("out"), ..Default::default() };
    let cache = GeometryCache::new();
    let mut seen = Vec::new();
    let entries = collect_entries(&scenes, &opts, &cache, &mut |e| seen.push(e.image_name.clone()));
    assert_eq!(seen, ["small.png", "missing.json"]);
    assert_eq!(entries.len(), 2);
    let e = &entries[0];
    assert_eq!(e.ours.as_deref(), Some(dir.0.join("out/small.png").as_path()));
    assert!(e.timings.is_some_and(|t| t.render_s > 0.0));
    assert_eq!(e.reference, None);
    assert!(e.features.contains(&"spheres".to_string()), "{:?}", e.features);
    assert!(entries[1].error.as_deref().unwrap_or("").contains("missing.json"), "{:?}", entries[1]);

    // The render becomes the reference; an images folder supplies a different "ours".
    let rendered = read_png(e.ours.as_ref().unwrap()).unwrap();
    write_png(&root.join("hw9/reference/sub/small.png"), &rendered).unwrap();
    let images = dir.0.join("images");
    std::fs::create_dir_all(&images).unwrap();
    write_png(&images.join("small.png"), &gradient(64, 64)).unwrap();
    // No scenes root given: it is inferred from the course layout (ROOT/hwN/inputs/...).
    let opts =
        CollectOptions { images_dir: Some(images.clone()), out_dir: dir.0.join("out2"), scenes_root: None, ..opts };
    let entries = collect_entries(&scenes[..1], &opts, &cache, &mut |_| {});
    assert_eq!(entries[0].ours.as_deref(), Some(images.join("small.png").as_path()));
    assert_eq!(entries[0].timings, None);
    assert!(entries[0].reference.as_ref().is_some_and(|r| r.ends_with("hw9/reference/sub/small.png")));
    assert!(!dir.0.join("out2").exists(), "nothing should have been rendered");
    let s = build_report(&entries, &dir.0.join("r.html")).unwrap();
    assert_eq!(s.compared, 1);
    assert!(s.min_psnr.unwrap() < 20.0);
}

/// Chromium, where installed (`GLINT_CHROMIUM` overrides).
fn chromium() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("GLINT_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH")?;
    let mut candidates = vec![PathBuf::from("/usr/bin/chromium")];
    for dir in std::env::split_paths(&path) {
        candidates.extend(["chromium", "chromium-browser"].map(|n| dir.join(n)));
    }
    candidates.into_iter().find(|p| p.is_file())
}

/// Runs headless Chromium on `url` with `extra` arguments, with a fresh profile; returns (stdout,
/// stderr). Kills it after 120 seconds.
fn run_chromium(exe: &Path, work: &Path, url: &str, extra: &[&str]) -> (String, String) {
    static RUNS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let profile = work.join(format!("profile-{}", RUNS.fetch_add(1, std::sync::atomic::Ordering::Relaxed)));
    let (out, err) = (work.join("stdout.txt"), work.join("stderr.txt"));
    let mut child = Command::new(exe)
        .args(["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run"])
        .args(["--disable-background-networking", "--disable-component-update", "--disable-sync"])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(url)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out).unwrap())
        .stderr(std::fs::File::create(&err).unwrap())
        .spawn()
        .expect("chromium starts");
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            assert!(status.success(), "chromium failed ({status}): {}", std::fs::read_to_string(&err).unwrap());
            break;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("chromium did not finish within 120 s");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    (std::fs::read_to_string(&out).unwrap(), std::fs::read_to_string(&err).unwrap())
}

#[test]
fn report_page_in_headless_chromium() {
    let Some(exe) = chromium() else {
        eprintln!("SKIPPED: chromium not installed");
        return;
    };
    let dir = TempDir::new("chromium");
    let (page, _) = small_report(&dir.0);
    let url = format!("file://{}", std::fs::canonicalize(page).unwrap().display());

    // The script ran to its end (it appends ": ok" to the title) and logged no error.
    let (dom, log) = run_chromium(&exe, &dir.0, &url, &["--enable-logging=stderr", "--v=0", "--dump-dom"]);
    assert!(dom.contains("<title>glint report: ok</title>"), "the page's script did not finish:\n{log}");
    let console: Vec<&str> = log.lines().filter(|l| l.contains(":CONSOLE")).collect();
    assert!(console.is_empty(), "console messages:\n{}", console.join("\n"));
    // Rows in the default order, worst first.
    let pos = |name: &str| dom.find(&format!("<div class=\"name\">{name}</div>")).unwrap();
    assert!(pos("d.png") < pos("b.png") && pos("b.png") < pos("a.png"));

    // The page's self-test clicks the Image header (sort by name) and the first of our images
    // (flip to the reference).
    let (dom, log) =
        run_chromium(&exe, &dir.0, &format!("{url}#selftest"), &["--enable-logging=stderr", "--v=0", "--dump-dom"]);
    assert!(dom.contains("data-selftest=\"order=a.png,b.png,c.png,d.png flipped=true\""), "{log}\n{dom}");

    // A screenshot shows the table, images and all.
    let shot = dir.0.join("shot.png");
    let arg = format!("--screenshot={}", shot.display());
    run_chromium(&exe, &dir.0, &url, &[&arg, "--window-size=1200,900"]);
    let img = read_png(&shot).expect("a screenshot");
    assert_eq!((img.width, img.height), (1200, 900));
    let colours: std::collections::HashSet<&[u8]> = img.data.chunks_exact(3).collect();
    assert!(colours.len() > 200, "the screenshot looks blank: {} colours", colours.len());
    if let Ok(keep) = std::env::var("GLINT_KEEP_SHOT") {
        std::fs::copy(&shot, keep).unwrap();
    }
}

#[test]
fn scenes_with_the_same_image_name_do_not_overwrite_each_other() {
    let dir = TempDir::new("collide");
    let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes/two_spheres_small.json");
    let text = std::fs::read_to_string(source).unwrap();
    let mut scenes = Vec::new();
    for (hw, background) in [("hw1", "10 20 30"), ("hw2", "200 100 0")] {
        let inputs = dir.0.join(hw).join("inputs");
        std::fs::create_dir_all(&inputs).unwrap();
        let scene = inputs.join("small.json");
        std::fs::write(&scene, text.replace("10 20 30", background)).unwrap();
        scenes.push(scene);
    }
    let opts = CollectOptions { out_dir: dir.0.join("out"), ..Default::default() };
    let entries = collect_entries(&scenes, &opts, &GeometryCache::new(), &mut |_| {});
    let outs: Vec<&Path> = entries.iter().map(|e| e.ours.as_deref().unwrap()).collect();
    assert_eq!(outs, [dir.0.join("out/small.png"), dir.0.join("out/small-2.png")]);
    assert_eq!(read_png(outs[0]).unwrap().get(0, 0), [10, 20, 30]);
    assert_eq!(read_png(outs[1]).unwrap().get(0, 0), [200, 100, 0]);
}
