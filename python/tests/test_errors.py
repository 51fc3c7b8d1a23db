"""Scene problems reach Python as one exception type, SceneError, located as the CLI locates them."""

from __future__ import annotations

import pytest
from conftest import SHOWCASE

import glint


def test_a_syntax_error_names_file_line_and_column(tmp_path):
    f = tmp_path / "broken.json"
    f.write_text('{"Scene": {\n  "Cameras": {\n    "Camera": [1, 2,,]\n  }\n}}\n')
    with pytest.raises(glint.SceneError) as e:
        glint.load(f)
    err = e.value
    assert err.file == str(f)
    assert err.line == 3 and err.column is not None
    assert err.message
    assert str(f) in str(err)
    assert err.errors[0]["line"] == 3


def test_a_broken_ply_file_is_raised_at_build_pointing_at_its_line(tmp_path):
    text = SHOWCASE.read_text()
    f = tmp_path / "ply.json"
    # The showcase's first mesh reads its faces from a PLY file that is not there.
    import json

    scene = json.loads(text)
    meshes = scene["Scene"]["Objects"].get("Mesh")
    if meshes is None:
        pytest.skip("the showcase scene has no mesh to point at a PLY file")
    mesh = meshes[0] if isinstance(meshes, list) else meshes
    mesh["Faces"] = {"_plyFile": "cut.ply"}
    f.write_text(json.dumps(scene, indent=1))
    # A PLY file whose header promises more than it holds: found when building, not loading.
    header = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
    faces = "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
    (tmp_path / "cut.ply").write_text(header + faces + "0 0 0\n")
    s = glint.load(f)
    with pytest.raises(glint.SceneError) as e:
        glint.render(s)
    assert "cut.ply" in e.value.message
    assert e.value.path.endswith("Faces._plyFile") and e.value.line is not None
    # The scene stays failed: the next render says the same.
    with pytest.raises(glint.SceneError):
        s.build()


def test_a_missing_file_and_unknown_values(tmp_path):
    with pytest.raises(glint.SceneError) as e:
        glint.load(tmp_path / "nothing.json")
    assert e.value.file.endswith("nothing.json") and e.value.line is None
    f = tmp_path / "bad.json"
    f.write_text(SHOWCASE.read_text().replace('"ImageResolution": "640 400"', '"ImageResolution": "640 -4"'))
    with pytest.raises(glint.SceneError) as e:
        glint.load(f)
    assert "ImageResolution" in e.value.path and e.value.line == 16


def test_strict_makes_warnings_errors(tmp_path):
    f = tmp_path / "warn.json"
    f.write_text(SHOWCASE.read_text().replace('"BackgroundColor"', '"Unheard": "1", "BackgroundColor"'))
    assert len(glint.load(f).warnings) == 1
    with pytest.raises(glint.SceneError, match="strict"):
        glint.load(f, strict=True)


def test_a_region_outside_the_image_is_a_scene_error():
    with pytest.raises(glint.SceneError, match="region"):
        glint.render(SHOWCASE, region=(0, 0, 641, 10))
