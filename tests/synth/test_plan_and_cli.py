"""The true plan, determinism, datasets and the failure paths of ``foonkit synth``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from foonkit.check.domain import check_plan_against_domain
from foonkit.check.load import document_from_data, load_document
from foonkit.check.plan import check_plan
from foonkit.domains import load_domain
from foonkit.io.furniture import load_furniture
from foonkit.io.plan_json import plan_to_json
from foonkit.resources import examples_dir
from foonkit.synth.generate import default_scene_path

EXAMPLES = examples_dir() / "ikea"


def domain_errors(plan) -> list[str]:
    """Errors of the domain check of ``plan`` against the domain it names."""
    found = check_plan_against_domain(plan, load_domain(plan.metadata.domain))
    return [d.render() for d in found if d.is_error]


def test_true_plan(tiny_recording):
    folder, _ = tiny_recording
    data = json.loads((folder / "plan.json").read_text())
    assert document_from_data(data, "plan.json").diagnostics == []
    plan = load_document(folder / "plan.json", "plan")
    assert plan.metadata.domain == "ikea_lack_side_table"
    labels = [a.label for a in sorted(plan.actions, key=lambda a: a.span.start)]
    text = " ".join(labels).replace("pick_up lay_down ", "")
    assert text.split() == ["flip_top"] + ["pick_up", "align", "spin", "tighten"] * 4 + [
        "flip_table"
    ]
    assert check_plan(plan) == [] and domain_errors(plan) == []
    furniture = load_furniture(default_scene_path("side_table").parent)
    objects = {o.id: o for o in plan.objects}
    annotations = json.loads((folder / "annotations.json").read_text())
    per_frame = [f["actions"][0]["label"] for f in annotations["frames"]]
    for action in plan.actions:
        assert action.confidence == 1.0
        assert set(per_frame[action.span.start : action.span.end + 1]) != {"NA"}
        if action.label == "tighten":
            unit = next(u for u in plan.units if u.action == action.id)
            out = objects[unit.outputs[0].object]
            assert out.states[0].label == "attached" and out.states[0].related == "table_top"
            assert out.pose.frame == "object:table_top"
            assert action.params["target_pose"] == out.pose.model_dump(mode="json")
            assert np.allclose(
                out.pose.position, furniture.part(out.name).T_top_part[:3, 3], atol=1e-6
            )
    # written canonically
    assert (folder / "plan.json").read_text() == plan_to_json(plan)


def test_lay_down_and_pick_up_again():
    """With lay_down_probability 1 every first pick-up is followed by a lay-down (then the
    probability is checked again); the plan stays valid."""
    from foonkit.synth.generate import load_scene, sample_variant
    from foonkit.synth.script import run_script
    from foonkit.synth.truth import true_plan

    scene, furniture = load_scene(default_scene_path("side_table"))
    rng = np.random.default_rng(3)
    v = sample_variant(scene, furniture, (32, 24), rng)
    demo = run_script(
        furniture, v.T_world_init, v.T_world_hand_rest, 2.0, rng, 0.3, lay_down_probability=0.6
    )
    plan = true_plan(demo)
    labels = [a.label for a in sorted(plan.actions, key=lambda a: a.span.start)]
    assert labels.count("lay_down") >= 1
    assert labels.count("pick_up") == 4 + labels.count("lay_down")
    assert check_plan(plan) == [] and domain_errors(plan) == []
    for seg in demo.segments:
        if seg.label == "lay down leg":  # back on the bench, lying
            T = demo.frames[seg.end].T_world[seg.part]
            assert np.isclose(T[2, 3], 0.02) and abs(T[2, 2]) < 1e-9


def test_coffee_table_has_the_shelf(tiny_coffee):
    plan = load_document(tiny_coffee / "plan.json", "plan")
    assert plan.metadata.domain == "ikea_lack_coffee_table"
    labels = [a.label for a in sorted(plan.actions, key=lambda a: a.span.start)]
    assert labels[-3:] == ["pick_up", "attach_shelf", "flip_table"]
    assert check_plan(plan) == [] and domain_errors(plan) == []
    masks = json.loads((tiny_coffee / "synth.json").read_text())["mask_classes"]
    assert masks["3"] == "shelf"


def _files(folder: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()
    }


def test_same_seed_same_bytes(tmp_path, tiny_recording, tiny_options):
    from foonkit.synth.generate import synthesize

    again = tmp_path / "side"
    synthesize(again, "side_table", seed=5, **tiny_options)
    first, second = _files(tiny_recording[0]), _files(again)
    assert first.keys() == second.keys() and len(first) > 100
    assert [k for k in first if first[k] != second[k]] == []
    other = tmp_path / "other"
    synthesize(other, "side_table", seed=6, **tiny_options)
    assert _files(other)["camera.json"] != first["camera.json"]


def test_cli_single_recording(cli, tmp_path):
    out = tmp_path / "rec"
    res = cli(
        "synth",
        "-o",
        out,
        "--seed",
        "1",
        "--size",
        "48x36",
        "--fps",
        "2",
        "--duration-scale",
        "0.4",
    )
    assert res.code == 0, res
    assert "frames at 48x36" in res.out
    assert {p.name for p in out.iterdir()} == {
        "camera.json",
        "rgb",
        "depth",
        "masks",
        "instances",
        "instances.json",
        "annotations.json",
        "plan.json",
        "synth.json",
    }
    camera = json.loads((out / "camera.json").read_text())
    assert camera["width"] == 48 and camera["depth_scale"] == 0.001 and camera["fps"] == 2.0


def test_cli_dataset_is_deterministic(cli, tmp_path):
    args = [
        "--count",
        "3",
        "--seed",
        "4",
        "--size",
        "32x24",
        "--fps",
        "2",
        "--duration-scale",
        "0.3",
    ]
    assert cli("synth", "-o", tmp_path / "a", *args).code == 0
    res = cli("synth", "-o", tmp_path / "b", *args)
    assert res.code == 0 and "3 recordings" in res.out
    splits = json.loads((tmp_path / "a" / "splits.json").read_text())
    assert sorted(splits["train"] + splits["val"] + splits["test"]) == [
        "rec_0000",
        "rec_0001",
        "rec_0002",
    ]
    assert _files(tmp_path / "a") == _files(tmp_path / "b")
    plans = {(tmp_path / "a" / r / "plan.json").read_text() for r in ("rec_0000", "rec_0001")}
    assert len(plans) == 2  # recordings differ from each other


def test_unknown_furniture_lists_the_known_ones(cli, tmp_path):
    res = cli("synth", "-o", tmp_path / "x", "--furniture", "side_tabel")
    assert (
        res.code == 2 and "unknown furniture 'side_tabel'" in res.err and "'side_table'" in res.err
    )
    res = cli("synth", "-o", tmp_path / "x", "--furniture", "sofa")
    assert res.code == 2 and "'coffee_table'" in res.err and "'side_table'" in res.err
    assert not (tmp_path / "x").exists()


def test_unwritable_output(cli, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    res = cli("synth", "-o", blocker / "rec", "--size", "32x24")
    assert res.code == 2 and "is a file, not a folder" in res.err  # checked before any work
    res = cli("synth", "-o", blocker, "--size", "32x24")
    assert res.code == 2 and "not a folder" in res.err
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "keep.txt").write_text("mine")
    res = cli("synth", "-o", tmp_path / "full", "--size", "32x24")
    assert res.code == 2 and "--overwrite" in res.err
    assert [p.name for p in (tmp_path / "full").iterdir()] == ["keep.txt"]


@pytest.mark.parametrize(
    "args, message",
    [
        (["--count", "-1"], "expected --count in [1, 10000], found -1"),
        (["--count", "0"], "expected --count in [1, 10000], found 0"),
        (["--size", "320by240"], "expected --size WIDTHxHEIGHT"),
        (["--fps", "0"], "expected --fps"),
        (["--min-action-frames", "1"], "expected --min-action-frames in [2, 1000], found 1"),
    ],
)
def test_bad_options(cli, tmp_path, args, message):
    res = cli("synth", "-o", tmp_path / "x", *args)
    assert res.code == 2 and message in res.err, res
    assert not (tmp_path / "x").exists()


def test_invalid_scene_file(cli, tmp_path):
    import shutil

    folder = tmp_path / "furniture"
    shutil.copytree(EXAMPLES / "side_table", folder)
    scene = json.loads((folder / "scene.json").read_text())
    scene["parts"][0]["id"] = "tabletop"
    path = folder / "bad_scene.json"
    path.write_text(json.dumps(scene))
    out = tmp_path / "x"
    res = cli("synth", "-o", out, "--scene", path, "--size", "32x24")
    assert res.code == 1 and "FK502" in res.err and "tabletop" in res.err, res
    path.write_text("{")
    res = cli("synth", "-o", out, "--scene", path, "--size", "32x24")
    assert res.code == 2 and "FK003" in res.err
    res = cli("synth", "-o", out, "--scene", tmp_path / "none.json")
    assert res.code == 2 and "FK001" in res.err
    assert not out.exists()
