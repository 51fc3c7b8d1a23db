//! The course's XML scenes (`../shared/scenes/hw4..hw6`, 2022): every one loads into a
//! `SceneDesc` through the same loader as the JSON scenes and builds, and every feature glint does not render
//! yet is named in a warning (which element, which feature). The expected features per file are
//! in `tests/xml.tsv`; a file whose warnings change fails with the new list, to update it on
//! purpose.
//!
//! Skips (saying so) when the corpus is absent. `GLINT_SCENES` points at another copy.

mod common;
use common::corpus_root;
use glint::scene::{GeometryCache, build, load};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Every `.xml` file under `dir`, sorted.
fn xml_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            xml_files(&p, out);
        } else if p.extension().is_some_and(|x| x.eq_ignore_ascii_case("xml")) {
            out.push(p);
        }
    }
    out.sort();
}

/// A warning reduced to what it is about: the scene path with element numbers dropped, and
/// the first words of its message (`Textures: textures is not supported yet`).
fn gist(w: &glint::Diagnostic) -> String {
    let mut path = String::new();
    let mut in_index = false;
    for c in w.path.chars() {
        match c {
            '[' => in_index = true,
            ']' => in_index = false,
            _ if !in_index => path.push(c),
            _ => {}
        }
    }
    let message = w.message.split(';').next().unwrap_or("");
    format!("{path}: {message}")
}

/// `tests/xml.tsv`: file (relative to the corpus) -> its warnings' gists, sorted and unique.
fn expected() -> BTreeMap<String, Vec<String>> {
    let mut out: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for line in include_str!("xml.tsv").lines().filter(|l| !l.starts_with('#') && !l.trim().is_empty()) {
        let (file, gist) = line.split_once('\t').unwrap_or_else(|| panic!("xml.tsv: bad row {line:?}"));
        out.entry(file.to_string()).or_default().push(gist.to_string());
    }
    out
}

#[test]
fn every_course_xml_scene_loads_and_names_what_it_does_not_render() {
    let Some(root) = corpus_root() else {
        eprintln!("SKIPPED: course corpus not found at ../shared/scenes (set GLINT_SCENES to its path)");
        return;
    };
    let mut files = Vec::new();
    for hw in ["hw4", "hw5", "hw6"] {
        xml_files(&root.join(hw), &mut files);
    }
    assert!(files.len() >= 48, "only {} XML scenes found under {}", files.len(), root.display());
    let expected = expected();
    let cache = GeometryCache::new();
    let mut problems = Vec::new();
    let mut table = String::new();
    let mut total = 0;
    for file in &files {
        let rel = file.strip_prefix(&root).unwrap().to_string_lossy().replace('\\', "/");
        let desc = match load::load_file(file) {
            Ok(d) => d,
            Err(e) => {
                problems.push(format!("{rel}: does not load: {e}"));
                continue;
            }
        };
        let mut gists: Vec<String> = desc.warnings.iter().map(gist).collect();
        gists.sort();
        gists.dedup();
        total += desc.warnings.len();
        println!("{rel}: {} warnings", desc.warnings.len());
        for g in &gists {
            println!("    {g}");
            table.push_str(&format!("{rel}\t{g}\n"));
        }
        let want = expected.get(&rel).cloned().unwrap_or_default();
        if gists != want {
            problems.push(format!("{rel}: warnings differ from tests/xml.tsv"));
        }
        // Building reads the PLY files: it may fail only for files the MANIFEST lists as absent
        // (every texture image the scenes name is present).
        if let Err(e) = build(&desc, &cache) {
            problems.push(format!("{rel}: does not build: {e}"));
        }
    }
    println!("{} XML scenes, {total} warnings", files.len());
    if !problems.is_empty() {
        let out = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/xml.tsv.new");
        std::fs::write(&out, &table).unwrap();
        panic!("{}\n(the warnings found are in {})", problems.join("\n"), out.display());
    }
}

/// One scene in both spellings, using every attribute of the format and both element forms.
const SAME_XML: &str = r#"<Scene>
    <MaxRecursionDepth>4</MaxRecursionDepth>
    <Cameras>
        <Camera id="1" handedness="left">
            <Position>0 0 5</Position><Gaze>0 0 -1</Gaze><Up>0 1 0</Up>
            <NearPlane>-1 1 -1 1</NearPlane><NearDistance>1</NearDistance>
            <ImageResolution>16 8</ImageResolution><ImageName>a.png</ImageName><NumSamples>4</NumSamples>
        </Camera>
        <Camera id="2" type="lookAt">
            <Position>0 0 5</Position><GazePoint>0 0 0</GazePoint><Up>0 1 0</Up><FovY>40</FovY>
            <ImageResolution>8 8</ImageResolution><ImageName>b.png</ImageName>
        </Camera>
    </Cameras>
    <Lights>
        <AmbientLight>10 10 10</AmbientLight>
        <PointLight id="1"><Position>0 5 0</Position><Intensity>100 100 100</Intensity></PointLight>
        <AreaLight id="1"><Position>0 4 0</Position><Normal>0 -1 0</Normal><Size>2</Size><Radiance>50 50 50</Radiance></AreaLight>
    </Lights>
    <Materials>
        <Material id="1" type="mirror"><DiffuseReflectance>0.5 0.5 0.5</DiffuseReflectance><MirrorReflectance>0.5 0.5 0.5</MirrorReflectance></Material>
        <Material id="2" type="dielectric"><RefractionIndex>1.5</RefractionIndex><AbsorptionCoefficient>0.1 0 0</AbsorptionCoefficient></Material>
        <Material id="3" BRDF="1"><DiffuseReflectance>0.5 0.5 0.5</DiffuseReflectance></Material><Material id="4" BRDF="2"><RefractionIndex>0.37</RefractionIndex><AbsorptionIndex>2.82</AbsorptionIndex></Material>
    </Materials>
    <Transformations>
        <Translation id="1">0 0 -2</Translation>
        <Rotation id="1">30 0 1 0</Rotation>
        <Composite id="1">1 0 0 1  0 1 0 0  0 0 1 0  0 0 0 1</Composite>
    </Transformations>
    <VertexData>
        -1 0 0  1 0 0  0 1 0  0 0 -3
    </VertexData>
    <Objects>
        <Mesh id="1" shadingMode="smooth"><Material>1</Material><Transformations>t1 r1</Transformations><Faces vertexOffset="1">0 1 2</Faces></Mesh>
        <MeshInstance id="2" baseMeshId="1" resetTransform="true"><Material>2</Material><Transformations>c1</Transformations></MeshInstance>
        <Sphere id="1"><Material>2</Material><Center>4</Center><Radius>0.5</Radius><MotionBlur>0 0.1 0</MotionBlur></Sphere>
        <Triangle id="1"><Material>1</Material><Indices>1 2 3</Indices></Triangle>
        <Plane id="1"><Material>1</Material><Point>1</Point><Normal>0 1 0</Normal></Plane>
    </Objects>
    <BRDFs>
        <ModifiedPhong id="1" normalized="true"><Exponent>20</Exponent></ModifiedPhong>
        <TorranceSparrow id="2" kdfresnel="true"><Exponent>50</Exponent></TorranceSparrow>
    </BRDFs>
</Scene>"#;

const SAME_JSON: &str = r#"{"Scene": {"MaxRecursionDepth": "4",
  "Cameras": {"Camera": [
    {"_id": "1", "_handedness": "left", "Position": "0 0 5", "Gaze": "0 0 -1", "Up": "0 1 0", "NearPlane": "-1 1 -1 1",
     "NearDistance": "1", "ImageResolution": "16 8", "ImageName": "a.png", "NumSamples": "4"},
    {"_id": "2", "_type": "lookAt", "Position": "0 0 5", "GazePoint": "0 0 0", "Up": "0 1 0", "FovY": "40",
     "ImageResolution": "8 8", "ImageName": "b.png"}]},
  "Lights": {"AmbientLight": "10 10 10", "PointLight": {"_id": "1", "Position": "0 5 0", "Intensity": "100 100 100"},
    "AreaLight": {"_id": "1", "Position": "0 4 0", "Normal": "0 -1 0", "Size": "2", "Radiance": "50 50 50"}},
  "Materials": {"Material": [
    {"_id": "1", "_type": "mirror", "DiffuseReflectance": "0.5 0.5 0.5", "MirrorReflectance": "0.5 0.5 0.5"},
    {"_id": "2", "_type": "dielectric", "RefractionIndex": "1.5", "AbsorptionCoefficient": "0.1 0 0"},
    {"_id": "3", "_BRDF": "1", "DiffuseReflectance": "0.5 0.5 0.5"},
    {"_id": "4", "_BRDF": "2", "RefractionIndex": "0.37", "AbsorptionIndex": "2.82"}]},
  "BRDFs": {"ModifiedPhong": {"_id": "1", "_normalized": "true", "Exponent": "20"},
            "TorranceSparrow": {"_id": "2", "_kdfresnel": "true", "Exponent": "50"}},
  "Transformations": {"Translation": {"_id": "1", "_data": "0 0 -2"}, "Rotation": {"_id": "1", "_data": "30 0 1 0"},
    "Composite": {"_id": "1", "_data": "1 0 0 1 0 1 0 0 0 0 1 0 0 0 0 1"}},
  "VertexData": {"_data": "-1 0 0 1 0 0 0 1 0 0 0 -3", "_type": "xyz"},
  "Objects": {
    "Mesh": {"_id": "1", "_shadingMode": "smooth", "Material": "1", "Transformations": "t1 r1",
             "Faces": {"_data": "0 1 2", "_vertexOffset": "1"}},
    "MeshInstance": {"_id": "2", "_baseMeshId": "1", "_resetTransform": "true", "Material": "2", "Transformations": "c1"},
    "Sphere": {"_id": "1", "Material": "2", "Center": "4", "Radius": "0.5", "MotionBlur": "0 0.1 0"},
    "Triangle": {"_id": "1", "Material": "1", "Indices": "1 2 3"},
    "Plane": {"_id": "1", "Material": "1", "Point": "1", "Normal": "0 1 0"}}}}"#;

#[test]
fn an_xml_scene_loads_exactly_as_its_json_spelling() {
    let xml = load::load_bytes(SAME_XML.as_bytes(), Path::new("same.xml")).unwrap();
    let json = load::load_bytes(SAME_JSON.as_bytes(), Path::new("same.json")).unwrap();
    assert!(xml.warnings.is_empty() && json.warnings.is_empty(), "{:?} {:?}", xml.warnings, json.warnings);
    let meaning = |d: &glint::scene::desc::SceneDesc| {
        format!(
            "{:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?}",
            d.settings, d.cameras, d.ambient, d.lights, d.materials, d.geometries, d.meshes, d.spheres, d.planes
        )
    };
    assert_eq!(meaning(&xml), meaning(&json));
    let brdfs = format!("{:?} {:?}", xml.materials[2].brdf, xml.materials[3].brdf);
    assert!(brdfs.starts_with("ModifiedPhong { normalized: true } TorranceSparrow { kdfresnel: true"), "{brdfs}");
    assert_eq!((xml.cameras.len(), xml.meshes.len(), xml.spheres.len(), xml.planes.len()), (2, 3, 1, 1));
    // And an error in the XML points at the XML.
    let bad = SAME_XML.replace("<Radius>0.5</Radius>", "<Radius>zero</Radius>");
    let e = load::load_bytes(bad.as_bytes(), Path::new("same.xml")).unwrap_err().to_string();
    assert!(e.contains("same.xml:35:72: Objects.Sphere.Radius: \"zero\" (item 1) is not a number"), "{e}");
}
