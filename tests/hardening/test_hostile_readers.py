"""The boundaries and bounds applied to the readers that came with the recognizers, the
executors and the motion record: weights files, datasets, instance masks, programs, duration
models, motion records, and the domains that plans and furniture files name. Each test fails
on the code before these readers were bounded (an internal error, a file read from outside
its folder) and passes now."""

from __future__ import annotations

import json
import shutil

import pytest

from foonkit.errors import FoonkitError, InputError
from foonkit.resources import example, furniture_dir, model_file
from tests.hardening.hostile import DEMO, SECRET, SIDE_TABLE, one_line_error

PLAN = example("ikea/demo") / "plan.json"
DEEP = "[" * 100_000 + "]" * 100_000


def _secret_file(folder):
    path = folder / "secret.json"
    path.write_text(json.dumps({"kind": "scene", "note": SECRET}))
    return path


# --------------------------------------------------------------------------- programs


def test_a_program_reads_only_its_own_or_a_bundled_scene(cli, tmp_path):
    """A program names its scene; executing it reads that scene only when it is bundled or
    inside the program's folder (a path from the command line is always read)."""
    program = tmp_path / "run" / "program.json"
    program.parent.mkdir()
    assert cli("compile", PLAN, "-o", program).code == 0
    data = json.loads(program.read_text())
    secret = _secret_file(tmp_path)
    for named in (str(secret), "../secret.json"):
        data["scene"] = named
        program.write_text(json.dumps(data))
        res = cli("execute", program, "--sim", "dryrun", "-o", tmp_path / "run" / "trace.json")
        assert res.code == 2 and one_line_error(res.err), res
        assert "--scene" in res.err and SECRET not in res.err, res.err
        assert not (tmp_path / "run" / "trace.json").exists()
    shutil.copytree(SIDE_TABLE, tmp_path / "run" / "cell")
    data["scene"] = "cell/scene.json"  # inside the program's folder
    program.write_text(json.dumps(data))
    res = cli("execute", program, "--sim", "dryrun", "-o", tmp_path / "run" / "trace.json")
    assert res.code == 0, res
    res = cli(
        "execute", program, "--sim", "dryrun", "--scene", furniture_dir("side_table") /
        "scene.json", "-o", tmp_path / "t2.json",
    )  # fmt: skip
    assert res.code == 0, res


def test_a_plan_or_furniture_may_name_only_a_shipped_domain_for_compile(cli, tmp_path):
    """compile takes the domain a plan names only when it is shipped (a path comes from
    --domain), and never reads the file a path names."""
    data = json.loads(PLAN.read_text())
    data["metadata"]["domain"] = str(_secret_file(tmp_path))
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps(data))
    res = cli("compile", plan, "-o", tmp_path / "program.json")
    assert res.code == 2 and one_line_error(res.err) and SECRET not in res.err, res
    assert "shipped domain" in res.err and not (tmp_path / "program.json").exists()


# --------------------------------------------------------------------------- motion records


def _record(folder, **change):
    from tests.test_viz import small_motion

    small_motion(folder, **change)
    return folder


def test_a_motion_record_reads_only_files_inside_its_folder(cli, tmp_path):
    """The robot URDF, its meshes, the snapshots and the furniture file a motion record names
    are read inside the record's folder (or the bundled furniture); anything else is one
    line, nothing is copied into the output, and --allow-outside-files reads it."""
    pytest.importorskip("rerun")
    secret = tmp_path / "secret.png"
    secret.write_bytes(SECRET.encode())
    out = tmp_path / "view.rrd"
    pose = {"position": [0, 0, 0], "quaternion": [0, 0, 0, 1]}
    camera = {
        "name": "setup",
        "intrinsics": {"width": 64, "height": 48, "fx": 50, "fy": 50, "cx": 32, "cy": 24},
        "T_world_camera": pose,
    }
    cases = {
        "urdf": {"robot": {"urdf": "../secret.png", "T_world_base": pose, "joints": ["j1"]}},
        "snapshot": {"camera": camera, "start_snapshot": str(secret)},
        "furniture": {"furniture": {"name": "side_table", "parts_file": str(tmp_path / "f")}},
    }
    shutil.copytree(SIDE_TABLE, tmp_path / "f")
    cases["furniture"]["furniture"]["parts_file"] = str(tmp_path / "f" / "parts.json")
    for name, change in cases.items():
        record = _record(tmp_path / name, **change)
        res = cli("view", record, "-o", out)
        assert res.code == 2 and one_line_error(res.err), (name, res)
        assert "--allow-outside-files" in res.err and SECRET not in res.err, (name, res.err)
        assert not out.exists(), name
    res = cli("view", tmp_path / "furniture", "-o", out, "--allow-outside-files")
    assert res.code == 0, res
    bundled = {"name": "side_table", "parts_file": str(furniture_dir("side_table") / "parts.json")}
    res = cli("view", _record(tmp_path / "bundled", furniture=bundled), "-o", out, "--overwrite")
    assert res.code == 0, res


def test_a_robot_urdf_mesh_stays_inside_its_folder_or_package(tmp_path):
    from foonkit.viz.rerun_motion import resolved_urdf

    urdf = tmp_path / "rec" / "robot.urdf"
    urdf.parent.mkdir()
    (tmp_path / "outside.obj").write_text("v 0 0 0\n")
    for name in ("../outside.obj", str(tmp_path / "outside.obj"), "package://json/../../x.obj"):
        urdf.write_text(
            f'<robot name="r"><link name="a"><visual><geometry><mesh filename="{name}"/>'
            "</geometry></visual></link></robot>"
        )
        with pytest.raises(InputError, match="only files inside"):
            resolved_urdf(urdf, tmp_path)
    urdf.write_text('<!DOCTYPE r [<!ENTITY a "aaaa">]><robot name="r"><link name="&a;"/></robot>')
    with pytest.raises(InputError, match="DOCTYPE"):
        resolved_urdf(urdf, tmp_path)


# --------------------------------------------------------------------------- datasets, recordings


def test_a_dataset_reads_only_its_own_recordings(tmp_path):
    from foonkit.io.dataset import dataset_recordings

    (tmp_path / "other").mkdir()
    data = tmp_path / "ds"
    (data / "rec0").mkdir(parents=True)
    for splits, message in (
        ({"train": ["../other"]}, "a path with '..'"),
        ({"train": [str(tmp_path / "other")]}, "an absolute path"),
        ({"train": "rec0"}, "a list of recording folder names"),
        ({"train": [0]}, "a list of recording folder names"),
        ([], "an object of split lists"),
    ):
        (data / "splits.json").write_text(json.dumps(splits))
        with pytest.raises(InputError, match=message):
            dataset_recordings(data, "train")
    (data / "splits.json").write_text('{"train": ' + DEEP + "}")
    with pytest.raises(InputError, match="nest"):
        dataset_recordings(data, "train")
    (data / "splits.json").write_text(json.dumps({"train": ["rec0"], "val": [], "test": []}))
    assert dataset_recordings(data, "all") == [data / "rec0"]


def test_instance_masks_are_checked_like_the_other_frames(tmp_path):
    from foonkit.io.recording import Recording

    rec = tmp_path / "rec"
    shutil.copytree(DEMO, rec)
    (rec / "instances.json").write_text('{"instances": ' + DEEP + "}")
    with pytest.raises(InputError) as caught:
        Recording(rec).instance_parts()
    assert "\n" not in str(caught.value)
    (rec / "instances" / "000004.png").unlink()
    with pytest.raises(InputError, match="frame 4 is missing"):
        Recording(rec)
    last = sorted((rec / "instances").iterdir())[-1]
    shutil.move(last, rec / "instances" / "000004.png")
    with pytest.raises(InputError, match="instances frames for"):
        Recording(rec)


# --------------------------------------------------------------------------- models and weights


def test_a_durations_file_of_infinite_frames_is_one_line(cli, tmp_path):
    bad = tmp_path / "durations.json"
    bad.write_text(
        '{"kind": "durations", "labels": {"spin leg": {"min_frames": Infinity, "mean_frames": 10}}}'
    )
    res = cli("build", DEMO / "annotations.json", "--durations", bad, "-o", tmp_path / "p.json")
    assert res.code == 2 and one_line_error(res.err) and "min_frames" in res.err, res
    bad.write_text('{"kind": "durations", "labels": {}, "quantile": [1]}')
    res = cli("build", DEMO / "annotations.json", "--durations", bad, "-o", tmp_path / "p.json")
    assert res.code == 2 and one_line_error(res.err) and "quantile" in res.err, res
    assert not (tmp_path / "p.json").exists()


def _weights_with(src, dst, **metadata):
    from safetensors import safe_open
    from safetensors.torch import save_file

    with safe_open(str(src), framework="pt") as f:
        meta = {**f.metadata(), **metadata}
        tensors = {k: f.get_tensor(k) for k in f.keys()}
    save_file(tensors, str(dst), metadata=meta)
    return dst


def test_hfswin_weights_metadata_and_size_are_bounded(tmp_path):
    pytest.importorskip("safetensors")
    from foonkit.recognizers.hfswin.infer import domains_of
    from foonkit.recognizers.hfswin.weights import read_weights

    bundled = model_file("hfswin.safetensors")
    for key in ("actions", "config"):
        bad = _weights_with(bundled, tmp_path / f"{key}.safetensors", **{key: DEEP})
        with pytest.raises(FoonkitError) as caught:
            read_weights(bad)
        assert "\n" not in str(caught.value) and len(str(caught.value)) < 400
    bad = _weights_with(bundled, tmp_path / "format.safetensors", format="x" * 100_000)
    with pytest.raises(InputError) as caught:
        read_weights(bad)
    assert len(str(caught.value)) < 400
    assert domains_of({"domains": DEEP}) == {} and domains_of({"domains": "[1]"}) == {}
    from foonkit.recognizers.hfswin.finetune import finetune_segmentation

    bad = _weights_with(bundled, tmp_path / "training.safetensors", training=DEEP)
    with pytest.raises(InputError, match="'training' is not a JSON object"):  # before any step
        finetune_segmentation(tmp_path / "no-data", bad, tmp_path / "out.safetensors", steps=1)
    from foonkit.io.limits import MAX_WEIGHTS_BYTES

    huge = tmp_path / "huge.safetensors"
    with open(huge, "wb") as handle:  # sparse: takes no disk space
        handle.truncate(MAX_WEIGHTS_BYTES + 1)
    with pytest.raises(InputError, match="larger than foonkit reads"):
        read_weights(huge)
