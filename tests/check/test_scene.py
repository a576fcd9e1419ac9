import copy
import json
from pathlib import Path

import pytest

from foonkit.check.load import document_from_data, load_document, read_document
from foonkit.errors import InputError, ValidationFailed
from foonkit.resources import examples_dir

EXAMPLES = examples_dir() / "ikea"


def validate_scene_data(data, path):
    return document_from_data(data, str(path), Path(path).parent).diagnostics


def load_scene(path):
    return load_document(path, "scene")


def codes(diagnostics):
    return sorted({d.code for d in diagnostics if d.is_error})


@pytest.mark.parametrize("name", ["side_table", "coffee_table"])
def test_bundled_scenes_validate(name):
    path = EXAMPLES / name / "scene.json"
    assert validate_scene_data(json.loads(path.read_text()), str(path)) == []
    scene = load_scene(path)
    assert scene.kind == "scene" and scene.furniture.name == name
    assert scene.robot is not None and scene.cameras[0].intrinsics.width == 640


@pytest.fixture
def side_scene():
    path = EXAMPLES / "side_table" / "scene.json"
    return json.loads(path.read_text()), str(path)


def test_schema_error_points_at_the_field(side_scene):
    data, path = side_scene
    data = copy.deepcopy(data)
    data["cameras"][0]["intrinsics"]["width"] = "wide"
    problems = validate_scene_data(data, path)
    assert codes(problems) == ["FK004"]
    assert problems[0].pointer == "/cameras/0/intrinsics/width"


def test_wrong_kind_and_unknown_key(side_scene):
    data, path = side_scene
    assert codes(validate_scene_data({**data, "kind": "plan"}, path)) == ["FK004"]
    assert codes(validate_scene_data({**data, "lights": {}}, path)) == ["FK004"]


def test_rule_violations(side_scene):
    data, path = side_scene
    data = copy.deepcopy(data)
    data["parts"][1]["id"] = "leg#9"
    data["parts"][2]["id"] = data["parts"][3]["id"]
    rng = data["parts"][0]["placement_range"]
    rng["position_min"][0], rng["position_max"][0] = 0.5, 0.1
    del data["parts"][4]["placement_range"]
    data["cameras"][0]["near"] = 5.0
    problems = validate_scene_data(data, path)
    assert codes(problems) == ["FK502", "FK503", "FK504", "FK505", "FK506"]
    by_code = {d.code: d for d in problems}
    assert by_code["FK502"].pointer == "/parts/1/id" and "leg#1" in by_code["FK502"].message
    assert by_code["FK504"].pointer == "/parts/0/placement_range/position_min/0"
    assert all(d.path == path for d in problems)


def test_missing_furniture_file(side_scene, tmp_path):
    data, _ = side_scene
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(data))
    doc = read_document(path)
    assert codes(doc.diagnostics) == ["FK501"]
    with pytest.raises(ValidationFailed, match="FK501"):
        load_scene(path)


def test_unreadable_scene(tmp_path):
    bad = tmp_path / "scene.json"
    bad.write_text("{not json")
    with pytest.raises(InputError, match="FK003"):
        load_scene(bad)
    with pytest.raises(InputError, match="FK001"):
        load_scene(tmp_path / "missing.json")


def test_schema_file_is_current(cli):
    res = cli("schema", "--check")
    assert res.code == 0, res


def test_foonkit_validate_dispatches_scenes(cli, tmp_path):
    """``foonkit validate`` checks documents of kind 'scene' with the scene rules."""
    import shutil

    res = cli("validate", EXAMPLES / "side_table" / "scene.json")
    assert res.code == 0, res
    folder = tmp_path / "side_table"
    shutil.copytree(EXAMPLES / "side_table", folder)
    data = json.loads((folder / "scene.json").read_text())
    data["parts"][0]["id"] = "tabletop"
    (folder / "scene.json").write_text(json.dumps(data))
    res = cli("validate", folder / "scene.json")
    assert res.code == 1 and "FK502" in res.out + res.err, res
