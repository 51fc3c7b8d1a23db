//! Mutation fuzzing of the scene readers (JSON and XML) and the PLY reader, on stable Rust (no
//! cargo-fuzz).
//!
//! Seeds: a few scenes and meshes written here, the scenes of `tests/` and `examples/`, and when
//! the course corpus is present (`../shared/scenes`, or `GLINT_SCENES`) its small HW1-HW3 scene
//! files (< 200 KB, at most 3 per folder: animation frames are alike), its small HW4-HW6 XML
//! scenes (the XML target; also our own scene written as XML) and small PLY files. XML inputs
//! also get XML-aware mutations (entities, CDATA, stray tags, deep nesting) and meaning mutations
//! made on the JSON spelling and written back as XML. What either scene reader accepts also goes
//! through `convert`'s writers, whose output must read back. Each
//! round mutates a seed (bytes and text in `fuzz/mutate.rs`, meaning in `fuzz/tree.rs`) and feeds it through the whole front end: scenes
//! through `load::load_bytes` (sometimes `load_file`), and those that load through `build` and a
//! tiny render; meshes through `ply::parse_ply` and `Mesh::new`, checking what they return.
//!
//! Nothing may panic, and no input may take longer than [`SLOW`]. A failing input is written to
//! `target/fuzz-crashes/` and the test fails (a round that runs past [`HANG`] ends the process).
//! The run is deterministic for a given seed and stops after `GLINT_FUZZ_SECONDS` (default 5) per
//! target; `GLINT_FUZZ_SEED` picks another sequence. CI runs each target for about a minute:
//! `GLINT_FUZZ_SECONDS=60 cargo test --locked --test fuzz -- --nocapture` (the three targets run
//! side by side, so that takes about a minute of wall time).

#[path = "fuzz/mutate.rs"]
mod mutate;
#[path = "fuzz/tree.rs"]
mod tree;

mod common;
use common::corpus_root;
use glam::Vec3;
use glint::geometry::mesh::{Mesh, Shading};
use glint::integrator::Options;
use glint::scene::desc::{GeometrySource, SceneDesc};
use glint::scene::{GeometryCache, build, convert, load, ply, source};
use mutate::{Rng, mutate, mutate_ply_header, mutate_xml};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Longest one input may take.
const SLOW: Duration = Duration::from_secs(10);
/// An input still running after this long is taken for a hang: the watchdog saves it and ends
/// the test process, so that a CI run always finishes.
const HANG: Duration = Duration::from_secs(120);
/// Mutated inputs are cut to this size.
const MAX_INPUT: usize = 4 << 20;

fn budget() -> Duration {
    let secs = std::env::var("GLINT_FUZZ_SECONDS").ok().and_then(|s| s.parse::<f64>().ok()).unwrap_or(5.0);
    Duration::from_secs_f64(secs.max(0.0))
}

fn base_seed() -> u64 {
    std::env::var("GLINT_FUZZ_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(795)
}

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

/// A seed: its bytes, and the path it pretends to live at (relative PLY paths resolve from there).
struct Seed {
    path: PathBuf,
    bytes: Vec<u8>,
}

/// Files under `dir` ending in `ext`, smaller than `max` bytes, at most `per_dir` per folder.
fn collect(dir: &Path, ext: &str, max: u64, per_dir: usize, out: &mut Vec<Seed>) {
    let Ok(rd) = std::fs::read_dir(dir) else { return };
    let mut entries: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
    entries.sort();
    let mut taken = 0;
    for p in entries {
        if p.is_dir() {
            collect(&p, ext, max, per_dir, out);
        } else if taken < per_dir
            && p.extension().is_some_and(|e| e.eq_ignore_ascii_case(ext))
            && p.metadata().is_ok_and(|m| m.len() < max)
            && let Ok(bytes) = std::fs::read(&p)
        {
            out.push(Seed { path: p, bytes });
            taken += 1;
        }
    }
}

/// A folder for the seeds written by this test.
fn own_dir() -> PathBuf {
    let d = repo("target/fuzz-seeds");
    std::fs::create_dir_all(&d).expect("create target/fuzz-seeds");
    d
}

const OWN_PLY_ASCII: &str = "ply\nformat ascii 1.0\ncomment a quad\nelement vertex 4\nproperty float x\n\
    property float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\n\
    element face 1\nproperty list uchar int vertex_indices\nend_header\n\
    -1 0 -3 0 0 1\n1 0 -3 0 0 1\n1 1 -3 0 0 1\n-1 1 -3 0 0 1\n4 0 1 2 3\n";

fn own_ply_binary(big: bool) -> Vec<u8> {
    let order = if big { "big" } else { "little" };
    let mut b = format!(
        "ply\nformat binary_{order}_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
         property float z\nproperty uchar red\nelement face 1\nproperty list uchar uint vertex_indices\nend_header\n"
    )
    .into_bytes();
    for p in [[0f32, 0., -2.], [1., 0., -2.], [0., 1., -2.]] {
        for c in p {
            b.extend(if big { c.to_be_bytes() } else { c.to_le_bytes() });
        }
        b.push(200);
    }
    b.push(3);
    for i in [0u32, 1, 2] {
        b.extend(if big { i.to_be_bytes() } else { i.to_le_bytes() });
    }
    b
}

const OWN_SCENE: &str = r#"{"Scene": {
  "MaxRecursionDepth": "3", "BackgroundColor": "1 2 3",
  "Cameras": {"Camera": [
    {"_id": "1", "Position": "0 0 2", "Gaze": "0 0 -1", "Up": "0 1 0", "NearPlane": "-1 1 -1 1",
     "NearDistance": "1", "ImageResolution": "6 4", "ImageName": "a.png", "Transformations": "r1"},
    {"_id": "2", "_type": "lookAt", "Position": "0 3 3", "GazePoint": "0 0 -3", "Up": "0 1 0", "FovY": "60",
     "NearDistance": "1", "ImageResolution": "4 4", "ImageName": "b.png", "NumSamples": "4"}]},
  "Lights": {"AmbientLight": "20 20 20", "PointLight": [{"_id": "1", "Position": "0 4 0", "Intensity": "900 900 900"},
    {"_id": "2", "Position": "1 1 1", "Intensity": "9 9 9", "Transformations": "t1"}]},
  "Materials": {"Material": [{"_id": "1", "DiffuseReflectance": "1 0 0"},
    {"_id": "2", "_type": "mirror", "MirrorReflectance": "0.5 0.5 0.5"},
    {"_id": "3", "_type": "dielectric", "RefractionIndex": "1.5", "AbsorptionCoefficient": "0.1 0.1 0.1"},
    {"_id": "4", "_type": "conductor", "RefractionIndex": "0.3", "AbsorptionIndex": "3", "MirrorReflectance": "1 1 1"}]},
  "Transformations": {"Translation": {"_id": "1", "_data": "0 0 -1"}, "Scaling": {"_id": "1", "_data": "1 2 1"},
    "Rotation": {"_id": "1", "_data": "10 0 1 0"}, "Composite": {"_id": "1", "_data": "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1"}},
  "VertexData": {"_data": "-1 -1 -4  1 -1 -4  0 1 -4  0 0 -3  0 -1 0", "_type": "xyz"},
  "Objects": {
    "Mesh": [{"_id": "1", "Material": "1", "Transformations": "t1 s1", "Faces": {"_data": "1 2 3", "_vertexOffset": "0"}},
             {"_id": "2", "Material": "3", "_shadingMode": "smooth", "Faces": {"_plyFile": "quad.ply"}}],
    "MeshInstance": [{"_id": "3", "_baseMeshId": "1", "Transformations": "c1", "Material": "2"},
                     {"_id": "4", "_baseMeshId": "3", "_resetTransform": "true", "Transformations": "t1"}],
    "Triangle": {"_id": "1", "Material": "4", "Indices": "1 3 4"},
    "Sphere": [{"_id": "1", "Material": "2", "Center": "4", "Radius": "0.5"}, {"_id": "2", "Material": "3", "Center": "1", "Radius": "-0.2"}],
    "Plane": {"_id": "1", "Material": "1", "Point": "5", "Normal": "0 1 0"}}
}}"#;

fn scene_seeds() -> Vec<Seed> {
    let dir = own_dir();
    std::fs::write(dir.join("quad.ply"), OWN_PLY_ASCII).expect("write seed PLY");
    let mut seeds = vec![Seed { path: dir.join("own.json"), bytes: OWN_SCENE.as_bytes().to_vec() }];
    for p in ["tests/scenes/two_spheres_small.json", "examples/showcase.json"] {
        if let Ok(bytes) = std::fs::read(repo(p)) {
            seeds.push(Seed { path: repo(p), bytes });
        }
    }
    match corpus_root() {
        Some(root) => {
            for hw in ["hw1", "hw2", "hw3"] {
                collect(&root.join(hw), "json", 200_000, 3, &mut seeds);
            }
        }
        None => {
            println!("fuzz: course corpus not found at ../shared/scenes (set GLINT_SCENES); using built-in seeds only")
        }
    }
    seeds
}

fn xml_seeds() -> Vec<Seed> {
    let dir = own_dir();
    std::fs::write(dir.join("quad.ply"), OWN_PLY_ASCII).expect("write seed PLY");
    let (tree, _) = source::parse(OWN_SCENE.as_bytes(), Path::new("own.json")).expect("own scene");
    let (xml, _) = convert::to_xml(&tree).expect("own scene as XML");
    let mut seeds = vec![Seed { path: dir.join("own.xml"), bytes: xml.into_bytes() }];
    match corpus_root() {
        Some(root) => {
            for hw in ["hw4", "hw5", "hw6"] {
                collect(&root.join(hw), "xml", 200_000, 3, &mut seeds);
            }
        }
        None => println!(
            "fuzz: course corpus not found at ../shared/scenes (set GLINT_SCENES); using our own XML seed only"
        ),
    }
    seeds
}

/// A meaning mutation of an XML seed: made on its JSON spelling (`tree::mutate_tree`), written
/// back as XML; `None` when the seed does not read or the result cannot be XML.
fn mutate_xml_tree(rng: &mut Rng, bytes: &[u8]) -> Option<Vec<u8>> {
    let (tree, _) = source::parse(bytes, Path::new("seed.xml")).ok()?;
    let meant = tree::mutate_tree(rng, convert::to_json(&tree).as_bytes())?;
    let (tree, _) = source::parse(&meant, Path::new("seed.json")).ok()?;
    convert::to_xml(&tree).ok().map(|(x, _)| x.into_bytes())
}

fn ply_seeds() -> Vec<Seed> {
    let dir = own_dir();
    let mut seeds = vec![
        Seed { path: dir.join("quad.ply"), bytes: OWN_PLY_ASCII.as_bytes().to_vec() },
        Seed { path: dir.join("le.ply"), bytes: own_ply_binary(false) },
        Seed { path: dir.join("be.ply"), bytes: own_ply_binary(true) },
    ];
    match corpus_root() {
        Some(root) => {
            for hw in ["hw1", "hw2", "hw3"] {
                collect(&root.join(hw), "ply", 200_000, 4, &mut seeds);
            }
        }
        None => {
            println!("fuzz: course corpus not found at ../shared/scenes (set GLINT_SCENES); using built-in seeds only")
        }
    }
    seeds
}

/// What one round reached, for the summary.
#[derive(Default)]
struct Tally {
    rounds: u64,
    accepted: u64,
    built: u64,
    rendered: u64,
}

/// Whether a loaded scene is small enough to build and render in a fuzz round.
fn cheap(desc: &SceneDesc) -> bool {
    let inline: usize = (desc.geometries.iter())
        .map(|g| match &g.source {
            GeometrySource::Inline { triangles, .. } => triangles.len(),
            GeometrySource::Ply(_) => 0,
        })
        .sum();
    let plys_small = desc.geometries.iter().all(|g| match &g.source {
        GeometrySource::Ply(p) => p.metadata().is_ok_and(|m| m.len() < 1_000_000),
        GeometrySource::Inline { .. } => true,
    });
    inline < 200_000 && plys_small && desc.meshes.len() + desc.spheres.len() < 20_000
}

/// A description that loaded must be consistent: every index it holds points somewhere.
fn check_desc(desc: &SceneDesc) {
    let materials = desc.materials.len() as u32;
    for m in &desc.meshes {
        assert!(
            m.geometry < desc.geometries.len(),
            "mesh object with geometry {} of {}",
            m.geometry,
            desc.geometries.len()
        );
        assert!(m.material < materials, "mesh material {} of {materials}", m.material);
        assert!(m.world_from_object.is_finite());
    }
    for g in &desc.geometries {
        if let GeometrySource::Inline { positions, triangles } = &g.source {
            assert!(
                triangles.iter().flatten().all(|&i| (i as usize) < positions.len()),
                "{}: index past the vertices",
                g.origin
            );
            assert!(positions.iter().all(|p| p.is_finite()));
        }
    }
    assert!(desc.spheres.iter().all(|s| s.material < materials && s.radius > 0.0 && s.center.is_finite()));
    assert!(desc.planes.iter().all(|p| p.material < materials && p.normal.is_finite() && p.point.is_finite()));
    for c in &desc.cameras {
        assert!(c.width >= 1 && c.height >= 1 && load::film_bytes(c.width, c.height) <= load::MAX_FILM_BYTES);
        assert!(c.u.is_finite() && c.v.is_finite() && c.w.is_finite() && c.position.is_finite());
        let (w, h) = (c.width as f32, c.height as f32);
        for (x, y) in [(0.0, 0.0), (w, h), (w * 0.5, h * 0.5)] {
            assert!(c.ray(x, y).d.is_normalized(), "camera ray through ({x}, {y}) is {:?}", c.ray(x, y).d);
        }
    }
}

fn run_scene(input: &[u8], seed: &Path, round: u64, cache: &GeometryCache, tally: &mut Tally) {
    let loaded = if round.is_multiple_of(64) {
        let ext = seed.extension().and_then(|e| e.to_str()).unwrap_or("json");
        let tmp = own_dir().join(format!("round-{}.{ext}", std::process::id()));
        std::fs::write(&tmp, input).expect("write round input");
        let r = load::load_file(&tmp);
        let _ = std::fs::remove_file(&tmp);
        r
    } else {
        load::load_bytes(input, seed)
    };
    let desc = match loaded {
        Ok(desc) => desc,
        Err(e) => {
            // Every error names the file.
            let text = e.to_string();
            assert!(!text.is_empty());
            return;
        }
    };
    tally.accepted += 1;
    check_desc(&desc);
    if !cheap(&desc) {
        return;
    }
    let Ok((mut scene, _)) = build(&desc, cache) else { return };
    tally.built += 1;
    // A tiny render of each camera (at most two), with few samples and a shallow tree.
    scene.settings.max_recursion_depth = scene.settings.max_recursion_depth.min(4);
    for c in &mut scene.cameras {
        (c.width, c.height, c.samples) = (c.width.min(6), c.height.min(6), c.samples.min(4));
    }
    for ci in 0..scene.cameras.len().min(2) {
        let (film, _) = glint::render::render(&scene, ci, &Options::default(), &|_| {});
        assert_eq!(film.pixels.len(), (scene.cameras[ci].width * scene.cameras[ci].height) as usize);
        tally.rendered += 1;
    }
}

fn run_ply(input: &[u8], tally: &mut Tally) {
    let Ok(mesh) = ply::parse_ply(input) else { return };
    tally.accepted += 1;
    let n = mesh.positions.len();
    assert!(mesh.triangles.iter().flatten().all(|&i| (i as usize) < n), "face index past the vertices");
    assert!(mesh.positions.iter().flatten().all(|c| c.is_finite()));
    if let Some(normals) = &mesh.normals {
        assert_eq!(normals.len(), n);
    }
    if let Some(uvs) = &mesh.uvs {
        assert_eq!(uvs.len(), n);
    }
    if mesh.triangles.len() < 200_000 {
        let positions: Vec<Vec3> = mesh.positions.iter().map(|&p| Vec3::from(p)).collect();
        let normals = mesh.normals.map(|v| v.into_iter().map(Vec3::from).collect());
        let (m, _) = Mesh::new(positions, mesh.triangles, Shading::Smooth, normals);
        assert!(m.triangle_count() <= n.saturating_mul(n));
        tally.built += 1;
    }
}

/// Runs one target for the time budget; fails with the inputs that panicked or were slow.
fn fuzz(target: &str, seeds: &[Seed], text: bool, mut run: impl FnMut(&[u8], &Seed, u64, &mut Tally)) {
    assert!(!seeds.is_empty());
    let (start, budget, base) = (Instant::now(), budget(), base_seed());
    let mut tally = Tally::default();
    let mut failures = Vec::new();
    let salt = target.bytes().fold(0u64, |h, b| h.wrapping_mul(31).wrapping_add(u64::from(b)));
    let xml = target == "xml";
    let ext = if xml {
        "xml"
    } else if text {
        "json"
    } else {
        "ply"
    };
    let current = watchdog(format!("{target}-{base}"), ext);
    while start.elapsed() < budget && failures.len() < 5 {
        let round = tally.rounds;
        tally.rounds += 1;
        let mut rng = Rng::new(base ^ salt ^ round.wrapping_mul(0x9e37_79b9));
        let seed = &seeds[rng.below(seeds.len())];
        let other = &seeds[rng.below(seeds.len())];
        // Round 0 of each seed runs it unchanged.
        let textual = text || rng.chance(50);
        let mut input = if round < seeds.len() as u64 {
            seeds[round as usize].bytes.clone()
        } else if text && rng.chance(60) {
            // Valid JSON (or XML) that is wrong in meaning, sometimes corrupted a little on top.
            let meant =
                if xml { mutate_xml_tree(&mut rng, &seed.bytes) } else { tree::mutate_tree(&mut rng, &seed.bytes) };
            let meant = meant.unwrap_or_else(|| seed.bytes.clone());
            if rng.chance(10) { mutate(&mut rng, &meant, &other.bytes, true) } else { meant }
        } else if xml && rng.chance(50) {
            mutate_xml(&mut rng, seed.bytes.clone())
        } else {
            mutate(&mut rng, &seed.bytes, &other.bytes, textual)
        };
        if !text && rng.chance(30) {
            input = mutate_ply_header(&mut rng, input);
        }
        input.truncate(MAX_INPUT);
        let seed = if round < seeds.len() as u64 { &seeds[round as usize] } else { seed };
        let t = Instant::now();
        if let Ok(mut c) = current.lock() {
            *c = Some((t, round, input.clone()));
        }
        let outcome = catch_unwind(AssertUnwindSafe(|| run(&input, seed, round, &mut tally)));
        let took = t.elapsed();
        if let Ok(mut c) = current.lock() {
            *c = None;
        }
        let why = match outcome {
            Err(_) => "panicked",
            Ok(()) if took > SLOW => "was slow",
            Ok(()) => continue,
        };
        let saved = save(&format!("{target}-{base}-{round}.{ext}"), &input);
        failures.push(format!(
            "round {round} {why} ({took:.1?}); seed {}; input saved as {}",
            seed.path.display(),
            saved.display()
        ));
    }
    println!(
        "fuzz {target}: {} rounds in {:.1?} from {} seeds; {} accepted, {} built, {} camera renders",
        tally.rounds,
        start.elapsed(),
        seeds.len(),
        tally.accepted,
        tally.built,
        tally.rendered
    );
    assert!(failures.is_empty(), "fuzz {target}:\n{}", failures.join("\n"));
}

/// Writes a failing input under `target/fuzz-crashes/`.
fn save(name: &str, input: &[u8]) -> PathBuf {
    let dir = repo("target/fuzz-crashes");
    std::fs::create_dir_all(&dir).expect("create target/fuzz-crashes");
    let path = dir.join(name);
    std::fs::write(&path, input).expect("save failing input");
    path
}

/// The round in progress: when it began, its number and input.
type Current = Arc<Mutex<Option<(Instant, u64, Vec<u8>)>>>;

/// Starts a thread that ends the process (saving the input) when one round runs past [`HANG`].
fn watchdog(prefix: String, ext: &'static str) -> Current {
    let current: Current = Arc::new(Mutex::new(None));
    let watched = Arc::downgrade(&current);
    std::thread::spawn(move || {
        while let Some(c) = watched.upgrade() {
            if let Ok(guard) = c.lock()
                && let Some((t, round, input)) = guard.as_ref()
                && t.elapsed() > HANG
            {
                let saved = save(&format!("{prefix}-{round}-hang.{ext}"), input);
                eprintln!("fuzz: round {round} still running after {HANG:?}; input saved as {}", saved.display());
                std::process::exit(1);
            }
            drop(c);
            std::thread::sleep(Duration::from_millis(500));
        }
    });
    current
}

#[test]
fn fuzz_scene_reader() {
    let seeds = scene_seeds();
    let cache = GeometryCache::new();
    fuzz("scene", &seeds, true, |input, seed, round, tally| {
        run_convert(input, &seed.path);
        run_scene(input, &seed.path, round, &cache, tally)
    });
}

/// A tree without its locations, to compare trees read from different text.
fn shape(n: &glint::scene::tree::Node) -> String {
    use glint::scene::tree::Value;
    match &n.value {
        Value::Null => "null".into(),
        Value::Text(s) => format!("{s:?}"),
        Value::List(items) => format!("[{}]", items.iter().map(shape).collect::<Vec<_>>().join(",")),
        Value::Map(e) => {
            format!("{{{}}}", e.iter().map(|(k, v)| format!("{k:?}:{}", shape(v))).collect::<Vec<_>>().join(","))
        }
    }
}

/// `glint convert`'s writers on whatever a scene reader accepts: the JSON written reads back as
/// the same tree, and the XML written (when XML can say it) reads back.
fn run_convert(input: &[u8], seed: &Path) {
    let Ok((tree, _)) = source::parse(input, seed) else { return };
    let json = convert::to_json(&tree);
    let back = glint::scene::json::parse(&json).expect("the JSON written reads back");
    assert_eq!(shape(&back), shape(&tree), "the JSON written reads back differently");
    if let Ok((xml, _)) = convert::to_xml(&tree) {
        source::parse(xml.as_bytes(), Path::new("written.xml")).expect("the XML written reads back");
    }
}

#[test]
fn fuzz_xml_reader() {
    let seeds = xml_seeds();
    let cache = GeometryCache::new();
    fuzz("xml", &seeds, true, |input, seed, round, tally| {
        run_convert(input, &seed.path);
        run_scene(input, &seed.path, round, &cache, tally)
    });
}

#[test]
fn fuzz_ply_reader() {
    let seeds = ply_seeds();
    fuzz("ply", &seeds, false, |input, _, _, tally| run_ply(input, tally));
}
