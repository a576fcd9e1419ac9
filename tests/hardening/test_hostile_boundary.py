"""What input files may name: shipped domains only, files inside their own folder; outputs
only to regular files or new paths. A data file never makes foonkit read or show another file."""

from __future__ import annotations

import json
import os
import shutil

import pytest

from tests.hardening.hostile import (
    PLAN,
    SECRET,
    SIDE_TABLE,
    annotations,
    one_line_error,
    write_json,
)


@pytest.fixture
def secret_file(tmp_path):
    path = tmp_path / "secret.yaml"
    path.write_text(f"name: {SECRET}\n{SECRET}\n")
    return path


def test_a_domain_named_in_detections_must_be_shipped(cli, tmp_path, secret_file):
    doc = {**annotations(), "domain": str(secret_file)}
    res = cli("build", write_json(tmp_path / "det.json", doc), "-o", tmp_path / "plan.json")
    assert res.code == 2 and one_line_error(res.err), res
    assert "only a shipped domain" in res.err and SECRET not in res.err + res.out
    assert not (tmp_path / "plan.json").exists()


def test_a_domain_named_in_a_plan_must_be_shipped(cli, tmp_path, secret_file):
    plan = json.loads(PLAN.read_text())
    plan.setdefault("metadata", {})["domain"] = str(secret_file)
    res = cli("validate", "--domain", "auto", write_json(tmp_path / "plan.json", plan))
    assert res.code == 2 and SECRET not in res.err + res.out, res
    assert "only a shipped domain" in res.err


@pytest.fixture
def scene_folder(tmp_path):
    folder = tmp_path / "scene"
    shutil.copytree(SIDE_TABLE, folder)
    return folder


def _scene_naming(folder, parts_file):
    scene = json.loads((folder / "scene.json").read_text())
    scene["furniture"]["parts_file"] = parts_file
    return write_json(folder / "named.json", scene)


@pytest.mark.parametrize("how", ["absolute", "dotdot", "link"])
def test_a_scene_names_only_files_in_its_folder(cli, tmp_path, scene_folder, secret_file, how):
    outside = tmp_path / "outside.json"
    outside.write_text(json.dumps({"parts": [{"id": SECRET}], "models": {}}))
    name = {"absolute": str(outside), "dotdot": "../outside.json", "link": "link.json"}[how]
    if how == "link":
        os.symlink(outside, scene_folder / "link.json")
    scene = _scene_naming(scene_folder, name)
    res = cli("validate", scene)
    assert res.code == 1 and "FK511" in res.out and SECRET not in res.out + res.err, res
    res = cli("synth", "--scene", scene, "-o", tmp_path / "rec", "--size", "32x24")
    assert res.code == 1 and one_line_error(res.err) and "FK511" in res.err, res
    assert SECRET not in res.err and not (tmp_path / "rec").exists()


def test_a_furniture_file_names_meshes_and_urdfs_in_its_folder(cli, tmp_path, scene_folder):
    parts = json.loads((scene_folder / "parts.json").read_text())
    parts["models"]["leg"]["mesh"] = "/etc/hostname"
    write_json(scene_folder / "parts.json", parts)
    res = cli("validate", scene_folder / "scene.json")
    assert res.code == 1 and "FK511" in res.out and "mesh '/etc/hostname'" in res.out, res
    urdf = (
        (scene_folder / "leg.urdf").read_text().replace('filename="leg.obj"', 'filename="/etc/x"')
    )
    parts["models"]["leg"]["mesh"] = "leg.obj"
    write_json(scene_folder / "parts.json", parts)
    (scene_folder / "leg.urdf").write_text(urdf)
    res = cli(
        "synth", "--scene", scene_folder / "scene.json", "-o", tmp_path / "r", "--size", "32x24"
    )
    assert res.code == 1 and one_line_error(res.err) and "URDF mesh" in res.err, res


def test_outside_files_are_read_when_the_user_allows(cli, tmp_path, scene_folder):
    """With --allow-outside-files the same scene gets past the check (and fails later only
    for what the outside file is: here a mesh that is not a mesh, named without its text)."""
    (tmp_path / "garbage.obj").write_text(f"{SECRET}\n")
    parts = json.loads((scene_folder / "parts.json").read_text())
    parts["models"]["leg"]["mesh"] = str(tmp_path / "garbage.obj")
    write_json(scene_folder / "parts.json", parts)
    args = (
        "synth",
        "--scene",
        scene_folder / "scene.json",
        "-o",
        tmp_path / "r",
        "--size",
        "32x24",
    )
    assert "FK511" in cli(*args).err
    res = cli(*args, "--allow-outside-files")
    assert res.code == 2 and one_line_error(res.err) and "OBJ mesh" in res.err, res
    assert SECRET not in res.err and not (tmp_path / "r").exists()


@pytest.mark.parametrize("kind", ["device", "fifo", "symlink"])
def test_outputs_are_regular_files_or_new_paths(cli, tmp_path, kind):
    """-o /dev/null, a FIFO or a symlink at the output: refused before any work, untouched."""
    det = write_json(tmp_path / "det.json", annotations())
    if kind == "device":
        out = "/dev/null"
    elif kind == "fifo":
        out = tmp_path / "out.json"
        os.mkfifo(out)
    else:
        target = tmp_path / "precious.json"
        target.write_text("keep")
        out = tmp_path / "out.json"
        os.symlink(target, out)
    res = cli("build", det, "-o", out)
    assert res.code == 2 and one_line_error(res.err), res
    if kind == "fifo":
        assert os.path.exists(out) and not os.path.isfile(out)
        assert cli("build", det, "-o", out, "--overwrite").code == 2  # never replaced
    if kind == "symlink":
        assert os.path.islink(out) and (tmp_path / "precious.json").read_text() == "keep"
        assert cli("build", det, "-o", out, "--overwrite").code == 0  # the link itself
        assert not os.path.islink(out) and (tmp_path / "precious.json").read_text() == "keep"


def test_messages_never_quote_another_files_content(cli, tmp_path, scene_folder):
    """A furniture file that is not JSON: the message names the file, not its text."""
    (scene_folder / "parts.json").write_text(f"{SECRET} {{ not json")
    res = cli("synth", "--scene", scene_folder / "scene.json", "-o", tmp_path / "r")
    assert res.code == 1 and SECRET not in res.err and "parts.json" in res.err, res
