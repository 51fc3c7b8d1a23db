//! Tests of the loader: transformation order, instance chains, references, numbers, cameras.

use super::*;
use crate::error::Error;
use glam::DVec3;

const CAMERA: &str = r#""Cameras": {"Camera": {"_id": "1", "Position": "0 0 0", "Gaze": "0 0 -1", "Up": "0 1 0",
    "NearPlane": "-1 1 -1 1", "NearDistance": "1", "ImageResolution": "4 4", "ImageName": "a.png"}}"#;

fn scene(body: &str) -> Result<SceneDesc> {
    let text = format!(
        r#"{{"Scene": {{ {CAMERA}, "Materials": {{"Material": [{{"_id": "1"}}, {{"_id": "2"}}]}}, {body} }}}}"#
    );
    load_tree(&json::parse(&text).expect("test JSON"), Path::new("t.json"))
}

fn errors(body: &str) -> String {
    match scene(body) {
        Err(Error::Scene(d)) => d.iter().map(|d| d.to_string()).collect::<Vec<_>>().join("\n"),
        Err(e) => panic!("unexpected error {e}"),
        Ok(_) => panic!("loaded a bad scene"),
    }
}

const TRANSFORMS: &str = r#""Transformations": {
    "Translation": [{"_id": "1", "_data": "1 0 0"}, {"_id": "2", "_data": "0 0 5"}],
    "Scaling": {"_id": "1", "_data": "2 2 2"},
    "Rotation": {"_id": "1", "_data": "90 0 0 1"},
    "Composite": {"_id": "1", "_data": "1 0 0 0  0 1 0 3  0 0 1 0  0 0 0 1"}},
    "VertexData": {"_data": "0 0 0  1 0 0  0 1 0"}"#;

fn mesh_matrices(objects: &str) -> Vec<DMat4> {
    let d = scene(&format!("{TRANSFORMS}, \"Objects\": {{ {objects} }}")).unwrap();
    d.meshes.iter().map(|m| m.world_from_object).collect()
}

fn apply(m: DMat4, p: [f64; 3]) -> DVec3 {
    m.transform_point3(DVec3::from(p))
}

#[test]
fn transformations_apply_left_to_right() {
    // "t1 s1": translate by x then scale by 2, so the origin lands at (2, 0, 0).
    let m = mesh_matrices(
        r#""Mesh": {"_id": "1", "Material": "1", "Transformations": "t1 s1", "Faces": {"_data": "1 2 3"}}"#,
    );
    assert!((apply(m[0], [0.0; 3]) - DVec3::new(2.0, 0.0, 0.0)).length() < 1e-12);
    // "s1 t1": scale first, then translate: (1, 0, 0).
    let m = mesh_matrices(
        r#""Mesh": {"_id": "1", "Material": "1", "Transformations": "s1 t1", "Faces": {"_data": "1 2 3"}}"#,
    );
    assert!((apply(m[0], [0.0; 3]) - DVec3::new(1.0, 0.0, 0.0)).length() < 1e-12);
    // Rotation is counter-clockwise in degrees; composite is row-major.
    let m = mesh_matrices(
        r#""Mesh": {"_id": "1", "Material": "1", "Transformations": "r1 c1", "Faces": {"_data": "1 2 3"}}"#,
    );
    assert!((apply(m[0], [1.0, 0.0, 0.0]) - DVec3::new(0.0, 4.0, 0.0)).length() < 1e-12);
}

#[test]
fn instance_chains_compose_or_reset() {
    let m = mesh_matrices(
        r#""Mesh": {"_id": "1", "Material": "2", "Transformations": "t1", "Faces": {"_data": "1 2 3"}},
           "MeshInstance": [
             {"_id": "4", "_baseMeshId": "3", "Transformations": "t2"},
             {"_id": "2", "_baseMeshId": "1", "Transformations": "s1"},
             {"_id": "3", "_baseMeshId": "2", "_resetTransform": "false", "Transformations": "t2", "Material": "1"},
             {"_id": "5", "_baseMeshId": "3", "_resetTransform": "true", "Transformations": "t2"}]"#,
    );
    let d = scene(&format!(
        "{TRANSFORMS}, \"Objects\": {{ \"Mesh\": {{\"_id\": \"1\", \"Material\": \"2\", \"Faces\": {{\"_data\": \"1 2 3\"}}}}, \"MeshInstance\": {{\"_id\": \"2\", \"_baseMeshId\": \"1\"}} }}"
    ))
    .unwrap();
    // One geometry shared by the mesh and its instance; the instance inherits the material.
    assert_eq!(d.geometries.len(), 1);
    assert_eq!((d.meshes[0].geometry, d.meshes[1].geometry), (0, 0));
    assert_eq!(d.meshes[1].material, 1);
    let o = [0.0; 3];
    assert!((apply(m[0], o) - DVec3::new(1.0, 0.0, 0.0)).length() < 1e-12); // mesh: t1
    // Instances in file order 4, 2, 3, 5.
    assert!((apply(m[1], o) - DVec3::new(2.0, 0.0, 10.0)).length() < 1e-12); // 4 = t2 * 3
    assert!((apply(m[2], o) - DVec3::new(2.0, 0.0, 0.0)).length() < 1e-12); // 2 = s1 * t1
    assert!((apply(m[3], o) - DVec3::new(2.0, 0.0, 5.0)).length() < 1e-12); // 3 = t2 * 2
    assert!((apply(m[4], o) - DVec3::new(0.0, 0.0, 5.0)).length() < 1e-12); // 5 = t2 only
}

#[test]
fn instance_cycles_and_missing_bases_are_reported() {
    let e = errors(&format!(
        "{TRANSFORMS}, \"Objects\": {{ \"MeshInstance\": [{{\"_id\": \"2\", \"_baseMeshId\": \"3\"}}, {{\"_id\": \"3\", \"_baseMeshId\": \"2\"}}, {{\"_id\": \"4\", \"_baseMeshId\": \"9\"}}] }}"
    ));
    assert!(e.contains("instance cycle"), "{e}");
    assert!(e.contains("base mesh 9 does not exist"), "{e}");
}

#[test]
fn bad_references_name_what_exists() {
    let e = errors(&format!(
        "{TRANSFORMS}, \"Objects\": {{ \"Mesh\": {{\"_id\": \"1\", \"Material\": \"1\", \"Transformations\": \"t7\", \"Faces\": {{\"_data\": \"1 2 4\"}}}}, \"Sphere\": {{\"_id\": \"1\", \"Material\": \"3\", \"Center\": \"1\", \"Radius\": \"1\"}} }}"
    ));
    assert!(e.contains("Objects.Sphere.Material: unknown material id \"3\""), "{e}");
    assert!(e.contains("defined material ids: 1, 2"), "{e}");
    // One error per mesh: the first problem found there (the faces), with the vertex count.
    assert!(e.contains("face 1 uses vertex 4, which does not exist"), "{e}");
    assert!(e.contains("VertexData has 3 vertices"), "{e}");
    let e = errors(&format!(
        "{TRANSFORMS}, \"Objects\": {{ \"Mesh\": {{\"_id\": \"1\", \"Material\": \"1\", \"Transformations\": \"t7\", \"Faces\": {{\"_data\": \"1 2 3\"}}}} }}"
    ));
    assert!(
        e.contains("refers to Translation 7, which is not defined") && e.contains("defined Translation ids: 1, 2"),
        "{e}"
    );
}

#[test]
fn numbers_are_checked() {
    let e = errors(r#""VertexData": {"_data": "0 0 nan 1 0 0 0 1 0"}"#);
    assert!(e.contains("only finite numbers"), "{e}");
    let e = errors(r#""BackgroundColor": "1 2", "VertexData": {"_data": "0 0 x"}"#);
    assert!(e.contains("Scene.BackgroundColor: expected 3 numbers, found 2"), "{e}");
    assert!(e.contains("\"x\" (item 3) is not a number"), "{e}");
}

#[test]
fn look_at_camera_and_vertex_layouts() {
    let text = r#"{"Scene": {"Cameras": {"Camera": {"_id": "1", "_type": "lookAt", "Position": "0 0 5",
        "GazePoint": "0 0 0", "Up": "0 1 0", "FovY": "90", "NearDistance": "1", "ImageResolution": "20 10",
        "ImageName": "a.png"}}, "VertexData": {"_data": "1 2 3", "_type": "xzy"},
        "Materials": {"Material": {"_id": "1"}},
        "Objects": {"Sphere": {"_id": "1", "Material": "1", "Center": "1", "Radius": "1"}}}}"#;
    let d = load_tree(&json::parse(text).unwrap(), Path::new("t.json")).unwrap();
    let c = &d.cameras[0];
    assert!((c.w - Vec3::Z).length() < 1e-6);
    assert!((c.near_plane[3] - 1.0).abs() < 1e-6 && (c.near_plane[1] - 2.0).abs() < 1e-6);
    assert_eq!(d.spheres[0].center, Vec3::new(1.0, 3.0, 2.0));
    assert_eq!(d.settings.max_recursion_depth, DEFAULT_MAX_RECURSION_DEPTH);
}

#[test]
fn unknown_keys_warn_and_missing_cameras_fail() {
    let d = scene(r#""Fog": "1", "VertexData": {"_data": "0 0 0"}"#).unwrap();
    assert!(d.warnings.iter().any(|w| w.path == "Scene.Fog" && w.message.contains("unknown key")));
    let e = load_tree(&json::parse(r#"{"Scene": {}}"#).unwrap(), Path::new("t.json")).unwrap_err().to_string();
    assert!(e.contains("no cameras"), "{e}");
    let e = load_tree(&json::parse(r#"{"scene": {}}"#).unwrap(), Path::new("t.json")).unwrap_err().to_string();
    assert!(e.contains("no \"Scene\" object"), "{e}");
}

#[test]
fn sections_of_the_wrong_kind_are_errors() {
    let e = errors(r#""Objects": [], "Transformations": "t1", "VertexData": ["1 2 3"]"#);
    assert!(e.contains("Scene.Objects: expected an object, found a list"), "{e}");
    assert!(e.contains("Scene.Transformations: expected an object, found a string"), "{e}");
    assert!(e.contains("Scene.VertexData: expected an object or a string, found a list"), "{e}");
    let text = r#"{"Scene": {"Cameras": "none"}}"#;
    let e = load_tree(&json::parse(text).unwrap(), Path::new("t.json")).unwrap_err().to_string();
    assert!(e.contains("Scene.Cameras: expected an object, found a string") && !e.contains("no cameras"), "{e}");
}

#[test]
fn vertex_references_explain_coordinates_and_ranges() {
    let e = errors(
        r#""VertexData": "0 0 0", "Objects": {"Sphere": [{"_id": "1", "Material": "1", "Center": "0 0 -5", "Radius": "1"},
        {"_id": "2", "Material": "1", "Center": "99999999999999999999", "Radius": "1"}]}"#,
    );
    assert!(e.contains("Objects.Sphere[1].Center: expected a vertex number, found \"0 0 -5\""), "{e}");
    assert!(e.contains("Center is the number of a vertex, not coordinates; VertexData has 1 vertices"), "{e}");
    assert!(e.contains("Objects.Sphere[2].Center: expected a vertex number"), "{e}");
    let e = errors(
        r#""VertexData": "0 0 0", "Objects": {"Mesh": {"_id": "1", "Material": "1", "Faces": {"_data": "9223372036854775807 1 1", "_vertexOffset": "1"}}}"#,
    );
    assert!(e.contains("face 1 uses vertex 9223372036854775807 (with _vertexOffset 1), which does not exist"), "{e}");
}

#[test]
fn transformations_must_stay_invertible() {
    let e = errors(
        r#""Transformations": {"Scaling": [{"_id": "1", "_data": "0 1 1"}, {"_id": "2", "_data": "1e-20 1e-20 1e-20"}],
            "Composite": {"_id": "1", "_data": "1 0 0 0  0 1 0 0  0 0 1 0  1 0 0 1"}},
           "VertexData": "0 0 0", "Objects": {"Sphere": {"_id": "1", "Material": "1", "Center": "1", "Radius": "1", "Transformations": "s2 s2"}}"#,
    );
    assert!(e.contains("Scene.Transformations.Scaling[1]._data: the transformation is singular"), "{e}");
    assert!(e.contains("= help: scaling factors must be non-zero"), "{e}");
    assert!(e.contains("Composite._data: the transformation is projective"), "{e}");
    assert!(e.contains("Scaling[2]._data: the transformation is singular or too close to singular"), "{e}");
}

#[test]
fn suspicious_values_are_warned_with_what_is_done() {
    let text = format!(
        r#"{{"Scene": {{ {CAMERA}, "MaxRecursionDepth": "12",
           "Materials": {{"Material": [{{"_id": "1"}}, {{"_id": "2", "_type": "dielectric"}}, {{"_id": "2"}}]}},
           "Lights": {{"PointLight": {{"_id": "1", "Position": "0 0 0", "Intensity": "-5 1 1"}}}},
           "Transformations": {{"Translation": [{{"_id": "1", "_data": "1 0 0"}}, {{"_id": "1", "_data": "2 0 0"}}]}},
           "VertexData": "0 0 0", "VertexData": "1 1 1"}}}}"#
    );
    let d = load_tree(&json::parse(&text).unwrap(), Path::new("t.json")).unwrap();
    let w = d.warnings.iter().map(|d| d.to_string()).collect::<Vec<_>>().join("\n");
    assert!(w.contains("Scene.MaxRecursionDepth: MaxRecursionDepth 12 with dielectric materials"), "{w}");
    assert!(w.contains("material id 2 is defined twice; the first one is used"), "{w}");
    assert!(w.contains("Translation id 1 is defined twice; the first one is used"), "{w}");
    assert!(w.contains("Lights.PointLight.Intensity: negative intensity"), "{w}");
    assert!(w.contains("Scene.VertexData: key given twice; the first one (at 6:26) is used"), "{w}");
    assert!(w.contains("Scene: the scene has no Objects; the image will show only the background"), "{w}");
    assert_eq!(d.settings.max_recursion_depth, 12);
}

#[test]
fn cameras_warn_about_handedness_names_and_mirroring() {
    let text = r#"{"Scene": {"Cameras": {"Camera": [
        {"_id": "1", "Position": "0 0 0", "Gaze": "0 0 -1", "Up": "0 1 0", "NearPlane": "1 -1 -1 1", "ImageResolution": "4 4", "ImageName": "a.png", "_handedness": "sideways"},
        {"_id": "2", "Position": "0 0 0", "Gaze": "0 0 -1", "Up": "0 1 0", "NearPlane": "-1 1 -1 1", "ImageResolution": "4 4", "ImageName": "x/a.png"}]}}}"#;
    let d = load_tree(&json::parse(text).unwrap(), Path::new("t.json")).unwrap();
    let w = d.warnings.iter().map(|d| d.to_string()).collect::<Vec<_>>().join("\n");
    assert!(
        w.contains("Cameras.Camera[1]._handedness: unknown handedness \"sideways\"; the camera is right-handed"),
        "{w}"
    );
    assert!(w.contains("Cameras.Camera[1].NearPlane: left is greater than right; the image is mirrored"), "{w}");
    assert!(w.contains("Cameras.Camera[2].ImageName: a.png is also written by Cameras.Camera[1]"), "{w}");
    assert!(w.contains("ImageName \"x/a.png\" has directory parts"), "{w}");
}

#[test]
fn films_too_large_for_memory_are_refused_with_their_size() {
    assert_eq!(film_bytes(1000, 1000), 48_000_000);
    assert_eq!(format_bytes(512), "512 B");
    assert_eq!(format_bytes(3 << 29), "1.5 GiB");
    let text = CAMERA.replace("\"4 4\"", "\"65536 65536\"");
    let e = load_tree(&json::parse(&format!("{{\"Scene\": {{ {text} }}}}")).unwrap(), Path::new("t.json"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(
            "a 65536 x 65536 image needs 192.0 GiB of memory for its buffers; glint refuses renders over 16.0 GiB"
        ),
        "{e}"
    );
}

#[test]
fn locate_finds_the_place_of_a_scene_path() {
    let dir = std::env::temp_dir().join(format!("glint-locate-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("s.json");
    std::fs::write(&file, "{\"Scene\": {\"Objects\": {\"Mesh\": [{},\n {\"Faces\": {\"_plyFile\": \"a.ply\"}}]}}}")
        .unwrap();
    assert_eq!(locate(&file, "Objects.Mesh[2].Faces._plyFile"), Some(SourceLoc { line: 2, col: 25 }));
    assert_eq!(locate(&file, "Scene.Objects.Mesh[1]"), Some(SourceLoc { line: 1, col: 33 }));
    assert_eq!(locate(&file, "Objects.Mesh[3]"), None);
    assert_eq!(locate(&dir.join("missing.json"), "Objects"), None);
}

#[test]
fn tolerances_and_magnitudes_are_bounded() {
    let e = errors(r#""ShadowRayEpsilon": "-1", "IntersectionTestEpsilon": "-0.5", "BackgroundColor": "0 2e18 0""#);
    assert!(e.contains("Scene.ShadowRayEpsilon: ShadowRayEpsilon must be 0 or more, found -1"), "{e}");
    assert!(e.contains("Scene.IntersectionTestEpsilon: IntersectionTestEpsilon must be 0 or more"), "{e}");
    assert!(e.contains("Scene.BackgroundColor: number 2 is \"2e18\", too large"), "{e}");
    assert!(e.contains("= help: numbers up to 1e18 in size are accepted"), "{e}");
}

#[test]
fn empty_and_degenerate_geometry_is_warned_and_skipped() {
    let d = scene(
        r#""VertexData": "0 0 0  1 0 0  0 1 0  2 0 0", "Objects": {
            "Mesh": [{"_id": "1", "Material": "1", "Faces": {"_data": "1 2 3  1 2 4  3 3 3"}}, {"_id": "2", "Material": "1", "Faces": {"_data": ""}}],
            "Triangle": [{"_id": "1", "Material": "1", "Indices": "1 2 4"}, {"_id": "2", "Material": "1", "Indices": "1 2 3"}]}"#,
    )
    .unwrap();
    let w = d.warnings.iter().map(|d| d.to_string()).collect::<Vec<_>>().join("\n");
    assert!(
        w.contains("Objects.Mesh[1].Faces._data: 2 zero-area face(s) skipped (the first is face 2, vertices 1 2 4)"),
        "{w}"
    );
    assert!(w.contains("Objects.Mesh[2].Faces._data: the mesh has no faces; it shows nothing"), "{w}");
    assert!(w.contains("Objects.Triangle[1].Indices: zero-area triangle skipped"), "{w}");
    let triangles: Vec<usize> = (d.geometries.iter())
        .map(|g| match &g.source {
            GeometrySource::Inline { triangles, .. } => triangles.len(),
            GeometrySource::Ply(_) => 0,
        })
        .collect();
    assert_eq!(triangles, [1, 0, 1]);
}

#[test]
fn older_spellings_load_with_a_warning() {
    // NearPlane with a fifth number, a lookAt camera with Gaze, an area light's Intensity.
    let text = r#"{"Scene": {"Cameras": {"Camera": [
        {"_id": "1", "Position": "0 0 0", "Gaze": "0 0 -1", "Up": "0 1 0", "NearPlane": "-1 1 -1 1 1", "ImageResolution": "4 4", "ImageName": "a.png"},
        {"_id": "2", "_type": "lookAt", "Position": "0 0 5", "Gaze": "0 0 -1", "Up": "0 1 0", "FovY": "90", "ImageResolution": "4 4", "ImageName": "b.png",
         "Renderer": "PathTracing", "RendererParams": "NextEventEstimation"}]},
        "Lights": {"AreaLight": {"_id": "1", "Position": "0 1 0", "Normal": "0 -1 0", "Size": "1", "Intensity": "5 5 5"}}}}"#;
    let d = load_tree(&json::parse(text).unwrap(), Path::new("t.json")).unwrap();
    let w = d.warnings.iter().map(|d| d.to_string()).collect::<Vec<_>>().join("\n");
    assert!(w.contains("Camera[1].NearPlane: NearPlane has a fifth number (1); it is ignored"), "{w}");
    assert_eq!(d.cameras[0].near_plane, [-1.0, 1.0, -1.0, 1.0]);
    assert!(w.contains("Camera[2].Gaze: a lookAt camera with Gaze and no GazePoint"), "{w}");
    assert!((d.cameras[1].w - Vec3::Z).length() < 1e-6);
    let nee = crate::integrator::PathParams { next_event: true, ..Default::default() };
    assert_eq!(d.cameras[1].integrator, crate::integrator::Integrator::Path(nee));
    assert!(matches!(d.lights[0], crate::light::Light::Area(l) if l.radiance == Vec3::splat(5.0)));
    let e = load_tree(&json::parse(&text.replace("-1 1 -1 1 1", "-1 1 -1")).unwrap(), Path::new("t.json"));
    assert!(e.unwrap_err().to_string().contains("expected 4 numbers, found 3"));
}

#[test]
fn a_unit_gaze_point_away_from_the_origin_is_looked_at_with_a_warning() {
    let camera = |id: u32, position: &str, gaze_point: &str| {
        format!(
            r#"{{"_id": "{id}", "_type": "lookAt", "Position": "{position}", "GazePoint": "{gaze_point}", "Up": "0 1 0", "FovY": "90", "ImageResolution": "4 4", "ImageName": "{id}.png"}}"#
        )
    };
    let cameras = [camera(1, "0 0 5", "0.6 0 -0.8"), camera(2, "0 0 0", "0 0 -1"), camera(3, "0 0 5", "0 0 -3")];
    let text = format!(r#"{{"Scene": {{"Cameras": {{"Camera": [{}]}}}}}}"#, cameras.join(","));
    let d = load_tree(&json::parse(&text).unwrap(), Path::new("t.json")).unwrap();
    let w = d.warnings.iter().map(|d| d.to_string()).collect::<Vec<_>>().join("\n");
    assert!(w.contains("Camera[1].GazePoint: GazePoint has unit length"), "{w}");
    assert!(w.contains("name it Gaze"), "{w}");
    assert_eq!(d.warnings.iter().filter(|d| d.message.contains("GazePoint")).count(), 1, "{w}");
    // Still looked at: towards (0.6, 0, -5.8).
    assert!((d.cameras[0].w + Vec3::new(0.6, 0.0, -5.8).normalize()).length() < 1e-6);
}

#[test]
fn zero_based_indexing_numbers_vertices_from_zero() {
    let body = r#""ZeroBasedIndexing": "true", "VertexData": "0 0 0  1 0 0  0 1 0", "Objects": {
        "Mesh": {"_id": "1", "Material": "1", "Faces": {"_data": "0 1 2"}},
        "Triangle": {"_id": "1", "Material": "1", "Indices": "0 1 2"},
        "Sphere": {"_id": "1", "Material": "1", "Center": "0", "Radius": "1"}}"#;
    let d = scene(body).unwrap();
    assert_eq!(d.spheres[0].center, Vec3::ZERO);
    assert_eq!(d.geometries.len(), 2);
    let e = errors(&body.replace("\"0 1 2\"}}", "\"1 2 3\"}}"));
    assert!(e.contains("face 1 uses vertex 3, which does not exist") && e.contains("numbered from 0"), "{e}");
}

#[test]
fn transparency_marks_a_dielectric_and_is_otherwise_named_unused() {
    let text = format!(
        r#"{{"Scene": {{ {CAMERA}, "Materials": {{"Material": [
            {{"_id": "1", "_type": "dielectric", "Transparency": "1 1 1", "RefractionIndex": "1.5"}},
            {{"_id": "2", "_type": "dielectric", "Transparency": "0.5 0.5 0.5", "RefractionIndex": "1.5"}},
            {{"_id": "3", "Transparency": "1 1 1"}}]}} }}}}"#
    );
    let d = load_tree(&json::parse(&text).unwrap(), Path::new("t.json")).unwrap();
    let w = d.warnings.iter().map(|d| d.to_string()).collect::<Vec<_>>().join("\n");
    assert!(!w.contains("Material[1].Transparency"), "{w}");
    assert!(w.contains("Material[2].Transparency: Transparency is not used; a dielectric transmits"), "{w}");
    assert!(w.contains("Material[3].Transparency: Transparency is not used; only dielectrics"), "{w}");
}

#[test]
fn directional_and_spot_lights_load_with_their_transformations() {
    let d = scene(
        r#""Transformations": {"Translation": {"_id": "1", "_data": "0 3 0"}, "Rotation": {"_id": "1", "_data": "90 0 0 1"}},
        "Lights": {"DirectionalLight": {"_id": "1", "Direction": "1 0 0", "Radiance": "2 2 2", "Transformations": "r1 t1"},
                   "SpotLight": {"_id": "1", "Position": "0 0 0", "Direction": "0 -1 0", "Intensity": "5 5 5",
                                 "CoverageAngle": "30", "FallOffAngle": "20", "Transformations": "t1"}}"#,
    )
    .unwrap();
    let crate::light::Light::Directional(dl) = d.lights[0] else { panic!("{:?}", d.lights[0]) };
    // The rotation turns +x to +y; the translation does nothing to a direction.
    assert!((dl.to_light + Vec3::Y).length() < 1e-6 && dl.radiance == Vec3::splat(2.0), "{dl:?}");
    let crate::light::Light::Spot(s) = d.lights[1] else { panic!("{:?}", d.lights[1]) };
    assert_eq!((s.position, s.axis, s.intensity), (Vec3::new(0.0, 3.0, 0.0), -Vec3::Y, Vec3::splat(5.0)));
    assert!((s.cos_coverage - 15f32.to_radians().cos()).abs() < 1e-6);
    assert!((s.cos_falloff - 10f32.to_radians().cos()).abs() < 1e-6);
    let e = errors(r#""Lights": {"DirectionalLight": {"_id": "1", "Direction": "0 0 0", "Radiance": "1 1 1"}}"#);
    assert!(e.contains("Lights.DirectionalLight.Direction: the light's direction is zero"), "{e}");
    let e = errors(
        r#""Lights": {"SpotLight": {"_id": "1", "Position": "0 0 0", "Direction": "0 -1 0", "Intensity": "1 1 1", "CoverageAngle": "0", "FalloffAngle": "0"}}"#,
    );
    assert!(
        e.contains("Lights.SpotLight.CoverageAngle: the angle (full apex angle in degrees) must be in (0, 360]"),
        "{e}"
    );
}

#[test]
fn tonemaps_are_read_per_camera() {
    let text = r#"{"Scene": {"Cameras": {"Camera": {"_id": "1", "Position": "0 0 0", "Gaze": "0 0 -1", "Up": "0 1 0",
        "NearPlane": "-1 1 -1 1", "ImageResolution": "4 4", "ImageName": "a.exr", "Tonemap": [
        {"TMO": "Photographic", "TMOOptions": "0.5 2", "Saturation": "0.8", "Gamma": "2.0", "Extension": "_phot.png"},
        {"TMO": "Photographic", "TMOOptions": "0.18"},
        {"TMO": "ACES", "TMOOptions": "0.18 1"}, {"TMO": "filmic", "Extension": "_filmic.png"},
        {"TMO": "Drago"}]}}}}"#;
    let d = load_tree(&json::parse(text).unwrap(), Path::new("t.json")).unwrap();
    use crate::develop::{Photographic, Tonemap};
    let t = &d.cameras[0].tonemaps;
    assert_eq!(t.len(), 4, "{t:?}");
    let p = Photographic { key: 0.5, burn: 2.0, saturation: 0.8, gamma: 2.0 };
    assert_eq!((t[0].tonemap, t[0].extension.as_deref()), (Tonemap::Photographic(p), Some("_phot.png")));
    let p = Photographic { key: 0.18, burn: 0.0, ..Default::default() };
    assert_eq!((t[1].tonemap, t[1].extension.as_deref()), (Tonemap::Photographic(p), None));
    let p = Photographic { key: 0.18, burn: 1.0, ..Default::default() };
    assert_eq!((t[2].tonemap, t[2].extension.as_deref()), (Tonemap::Aces(p), None));
    assert_eq!((t[3].tonemap, t[3].extension.as_deref()), (Tonemap::Filmic(p), Some("_filmic.png")));
    let w = d.warnings.iter().map(|d| d.to_string()).collect::<Vec<_>>().join("\n");
    assert!(w.contains("Cameras.Camera.Tonemap[5].TMO: the tone map \"Drago\" is not supported; ignored"), "{w}");
    let bad = text.replace("\"0.5 2\"", "\"0.5 200\"");
    let e = load_tree(&json::parse(&bad).unwrap(), Path::new("t.json")).unwrap_err().to_string();
    assert!(e.contains("the burn percentage must be in [0, 100], found 200"), "{e}");
}

#[test]
fn degamma_linearizes_the_reflectances() {
    let text = format!(
        r#"{{"Scene": {{ {CAMERA}, "Materials": {{"Material": [
        {{"_id": "1", "_degamma": "true", "AmbientReflectance": "0.5 1 0", "DiffuseReflectance": "0.2 0.2 0.2", "SpecularReflectance": "1 1 1", "MirrorReflectance": "0.5 0.5 0.5"}},
        {{"_id": "2", "_degamma": "false", "DiffuseReflectance": "0.2 0.2 0.2"}},
        {{"_id": "3", "_degamma": "maybe", "DiffuseReflectance": "0.2 0.2 0.2"}}]}} }}}}"#
    );
    let d = load_tree(&json::parse(&text).unwrap(), Path::new("t.json")).unwrap();
    let m = &d.materials;
    assert!((m[0].ambient - Vec3::new(0.5f32.powf(2.2), 1.0, 0.0)).abs().max_element() < 1e-6);
    assert!((m[0].diffuse - Vec3::splat(0.2f32.powf(2.2))).abs().max_element() < 1e-6);
    assert_eq!((m[0].specular, m[0].mirror), (Vec3::ONE, Vec3::splat(0.5)));
    assert_eq!((m[1].diffuse, m[2].diffuse), (Vec3::splat(0.2), Vec3::splat(0.2)));
    let w = d.warnings.iter().map(|d| d.to_string()).collect::<Vec<_>>().join("\n");
    assert!(w.contains("Materials.Material[3]._degamma: \"maybe\" is not true or false"), "{w}");
}

#[test]
fn textures_bind_to_objects_and_bad_input_is_named() {
    let dir = std::env::temp_dir().join(format!("glint-tex-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("a.png"), b"not really a png").unwrap();
    let file = dir.join("t.json");
    let load = |textures: &str, objects: &str| {
        let text = format!(
            r#"{{"Scene": {{ {CAMERA}, "Materials": {{"Material": [{{"_id": "1"}}, {{"_id": "2"}}]}},
            "VertexData": {{"_data": "0 0 0  1 0 0  0 1 0"}}, "TexCoordData": {{"_data": "0 0  1 0  0 1"}},
            "Textures": {textures}, "Objects": {{ {objects} }} }}}}"#
        );
        load_tree(&json::parse(&text).expect("test JSON"), &file)
    };
    let maps = r#"{"Images": {"Image": [{"_id": "1", "_data": "a.png"}, {"_id": "2", "_data": "missing.jpg"}]},
        "TextureMap": [{"_id": "1", "_type": "image", "ImageId": "1", "DecalMode": "replace_kd"},
                       {"_id": "2", "_type": "image", "ImageId": "2", "DecalMode": "replace_kd"},
                       {"_id": "3", "_type": "perlin", "DecalMode": "paint_it"},
                       {"_id": "4", "_type": "checkerboard", "DecalMode": "blend_kd", "Scale": "2"}]}"#;
    let d = load(
        maps,
        r#""Mesh": {"_id": "1", "Material": "1", "Textures": "1 4", "Faces": {"_data": "1 2 3"}},
           "Sphere": [{"_id": "1", "Material": "1", "Center": "1", "Radius": "1", "Textures": "4 1"},
                      {"_id": "2", "Material": "1", "Center": "1", "Radius": "1", "Textures": "2 3"},
                      {"_id": "3", "Material": "2", "Center": "1", "Radius": "1"}]"#,
    )
    .unwrap();
    // Maps 2 (its image is missing) and 3 (an unknown decal mode) are left out with warnings.
    let warnings: Vec<String> = d.warnings.iter().map(|w| w.to_string()).collect();
    assert!(warnings.iter().any(|w| w.contains("\"missing.jpg\" cannot be opened") && w.contains("left out")));
    assert!(warnings.iter().any(|w| w.contains("unknown decal mode \"paint_it\"; the texture map is left out")));
    assert_eq!(d.textures.len(), 2);
    // The mesh and the first sphere get textured materials of their own (the list in file order);
    // the sphere whose maps were all left out keeps its material, as does the untextured one.
    assert_eq!(d.materials.len(), 4);
    assert_eq!(d.texture_sets, vec![vec![0, 1], vec![1, 0]]);
    assert_eq!(d.meshes[0].material, 2);
    assert_eq!(d.materials[2].textures, Some(0));
    assert_eq!(d.spheres.iter().map(|s| s.material).collect::<Vec<_>>(), [3, 0, 1]);
    assert_eq!(d.geometries[0].uvs.as_deref().map(<[_]>::len), Some(3));
    // A map id that does not exist is an error that names the ones that do.
    let e =
        match load(maps, r#""Sphere": {"_id": "1", "Material": "1", "Center": "1", "Radius": "1", "Textures": "9"}"#) {
            Err(Error::Scene(d)) => d.iter().map(|d| d.to_string()).collect::<Vec<_>>().join("\n"),
            other => panic!("expected an error, got {:?}", other.map(|d| d.textures.len())),
        };
    assert!(e.contains("Objects.Sphere.Textures: texture map 9 does not exist"), "{e}");
    assert!(e.contains("defined texture map ids: 1, 4"), "{e}");
    // An image that cannot be decoded fails the build, pointing at its map.
    let desc = load(maps, r#""Sphere": {"_id": "1", "Material": "1", "Center": "1", "Radius": "1", "Textures": "1"}"#)
        .unwrap();
    let err = match crate::scene::build(&desc, &crate::scene::GeometryCache::new()) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("built with an unreadable image"),
    };
    assert!(
        err.contains("Textures.TextureMap[1].ImageId") && err.contains("is not a readable PNG or JPEG image"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn renderers_and_their_options_per_camera() {
    use crate::integrator::Integrator;
    use crate::integrator::path::{Mis, PathParams};
    let cam = |id: u32, extra: &str| {
        format!(
            r#"{{"_id": "{id}", "Position": "0 0 0", "Gaze": "0 0 -1", "Up": "0 1 0", "NearPlane": "-1 1 -1 1",
            "ImageResolution": "4 4", "ImageName": "c{id}.exr" {extra}}}"#
        )
    };
    let cams = [
        cam(1, ""),
        cam(2, r#", "Renderer": "PathTracing""#),
        cam(
            3,
            r#", "Renderer": "PathTracing", "RendererParams": "russianroulette MIS_BALANCE NextEventEstimation sampleonelight ImportanceSampling Fast", "SplittingFactor": "5""#,
        ),
        cam(4, r#", "Renderer": "PathTracing", "MinRecursionDepth": "2""#),
        cam(5, r#", "Renderer": "Photon", "SplittingFactor": "5""#),
    ];
    let text = format!(r#"{{"Scene": {{"MinRecursionDepth": "3", "Cameras": {{"Camera": [{}]}}}}}}"#, cams.join(","));
    let d = load_tree(&json::parse(&text).unwrap(), Path::new("t.json")).unwrap();
    let all = |c: usize| d.cameras[c].integrator;
    assert_eq!(all(0), Integrator::Whitted);
    // The course's default, with the scene's MinRecursionDepth.
    assert_eq!(all(1), Integrator::Path(PathParams { min_depth: 3, ..Default::default() }));
    let full = PathParams {
        next_event: true,
        importance: true,
        russian_roulette: true,
        mis: Mis::Balance,
        splitting: 5,
        min_depth: 3,
        one_light: true,
    };
    assert_eq!(all(2), Integrator::Path(full));
    assert_eq!(all(3), Integrator::Path(PathParams { min_depth: 2, ..Default::default() }), "the camera's own wins");
    assert_eq!(all(4), Integrator::Whitted);
    let w = d.warnings.iter().map(|d| d.to_string()).collect::<Vec<_>>().join("\n");
    assert!(w.contains("Cameras.Camera[3].RendererParams: unknown path tracing option \"Fast\"; ignored"), "{w}");
    assert!(w.contains("Cameras.Camera[5].Renderer: unknown renderer \"Photon\"; the camera is ray traced"), "{w}");
    assert!(w.contains("Cameras.Camera[5].SplittingFactor: SplittingFactor is for path tracing"), "{w}");
    // The flags read back as they are written.
    let mut p = PathParams::default();
    assert!(p.parse_flags(&full.flags()).is_empty());
    assert_eq!(p, PathParams { splitting: 1, min_depth: 0, ..full });
}

#[test]
fn environment_lights_name_their_images_and_left_out_ones_are_warned() {
    let dir = std::env::temp_dir().join(format!("glint-env-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("sky.exr"), b"decoded by build, not by load").unwrap();
    let file = dir.join("e.json");
    let load = |lights: &str| {
        let text = format!(
            r#"{{"Scene": {{ {CAMERA}, "Textures": {{"Images": {{"Image": [{{"_id": "1", "_data": "sky.exr"}},
                {{"_id": "2", "_data": "missing.exr"}}]}}}}, "Lights": {{"SphericalDirectionalLight": {lights}}} }}}}"#
        );
        load_tree(&json::parse(&text).expect("test JSON"), &file)
    };
    use crate::light::{EnvMapping, EnvSampling};
    let d = load(
        r#"[{"_id": "1", "ImageId": "1"}, {"_id": "2", "_type": "probe", "ImageId": "1", "Sampler": "cosine"},
            {"_id": "3", "_type": "cube", "ImageId": "1", "Sampler": "stratified"}, {"_id": "4", "ImageId": "2"}]"#,
    )
    .unwrap();
    let e = &d.environments;
    assert_eq!(e.len(), 3, "{e:?}");
    assert_eq!((e[0].mapping, e[0].sampling), (EnvMapping::LatLong, EnvSampling::Importance));
    assert_eq!((e[1].mapping, e[1].sampling), (EnvMapping::Probe, EnvSampling::Cosine));
    assert_eq!((e[2].mapping, e[2].sampling), (EnvMapping::LatLong, EnvSampling::Importance));
    assert_eq!(e[0].path, dir.join("sky.exr"));
    assert_eq!(e[1].origin, "Lights.SphericalDirectionalLight[2]");
    let w = d.warnings.iter().map(|d| d.to_string()).collect::<Vec<_>>().join("\n");
    assert!(w.contains("[3]._type: unknown environment mapping \"cube\"; latlong is used"), "{w}");
    assert!(w.contains("[3].Sampler: unknown environment sampler \"stratified\""), "{w}");
    assert!(w.contains("[4].ImageId: the image file of image 2 is missing; the environment light is left out"), "{w}");
    assert!(!w.contains("not supported"), "{w}");
    // An image id that is not defined is an error naming those that are.
    let Err(Error::Scene(errs)) = load(r#"{"_id": "1", "ImageId": "9"}"#) else { panic!("loaded") };
    let msg = errs.iter().map(|d| d.to_string()).collect::<Vec<_>>().join("\n");
    assert!(msg.contains("SphericalDirectionalLight.ImageId: image 9 does not exist"), "{msg}");
    std::fs::remove_dir_all(&dir).ok();
}
