"""``foonkit build`` with the decoder's priors, ``--fit-durations``, and ``eval plans`` goals."""

from __future__ import annotations

import json

from test_build_cli import detections

from tests.support import shared_path


def with_flip_table(tmp_path, labels):
    """``detections`` with 'flip table' among the classes too."""
    path = detections(tmp_path, labels)
    data = json.loads(path.read_text())
    data["classes"]["actions"].append("flip table")
    flips = {i for i, f in enumerate(data["frames"]) if all(a["score"] < 0.5 for a in f["actions"])}
    for i, frame in enumerate(data["frames"]):
        frame["actions"].append({"label": "flip table", "score": 0.8 if i in flips else 0.05})
    path.write_text(json.dumps(data))
    return path


SIDE = ["--domain", "ikea_lack_side_table"]
ONE_LEG = [
    ("NA", 5),
    ("flip table top", 20),
    ("pick up leg", 20),
    ("align leg screw with table thread", 20),
    ("spin leg", 30),
]


def test_priors_options_are_recorded_and_robust_sets_the_chosen_values(cli, tmp_path):
    path = detections(tmp_path, ONE_LEG)
    out = tmp_path / "plan.json"
    args = ["--goal", "soft", "--goal-weight", "40", "--background-weight", "0.1"]
    res = cli(
        "build",
        path,
        "-o",
        out,
        "--overwrite",
        *SIDE,
        *args,
        "--hide-rate",
        "0.05",
        "--split-frames",
        "10",
    )
    assert res.code == 0, res
    rec = json.loads(out.read_text())["metadata"]["extra"]["decode_params"]
    assert (rec["goal"], rec["goal_weight"], rec["background_weight"]) == ("soft", 40.0, 0.1)
    assert (rec["hide_rate"], rec["split_frames"]) == (0.05, 10)
    res = cli("build", path, "-o", out, "--overwrite", *SIDE)
    assert res.code == 0, res
    rec = json.loads(out.read_text())["metadata"]["extra"]["decode_params"]
    assert not {"goal", "goal_weight", "background_weight", "hide_rate", "split_frames"} & set(rec)
    assert (rec["switch_penalty"], rec["irregular_penalty"]) == (3.0, 100.0)
    res = cli("build", path, "-o", out, "--overwrite", *SIDE, "--robust", "--switch-penalty", "5")
    assert res.code == 0, res
    rec = json.loads(out.read_text())["metadata"]["extra"]["decode_params"]
    assert rec["switch_penalty"] == 5 and rec["irregular_penalty"] == 1000
    assert (rec["goal"], rec["background_weight"], rec["hide_rate"]) == ("soft", 0.01, 0.01)
    plan = json.loads(out.read_text())
    # one leg of four: the goal prior completes what fits, and says those steps are inferred
    inferred = [a for a in plan["actions"] if a["params"].get("inferred")]
    assert inferred and all(a["confidence"] < 0.1 for a in inferred)


def test_bad_prior_options_fail_with_one_line_and_no_output(cli, tmp_path):
    path = detections(tmp_path, ONE_LEG)
    out = tmp_path / "plan.json"
    for bad, needle in (
        (["--goal", "always"], "'always' is not one of 'off', 'soft', 'hard'"),
        (["--background-weight", "0"], "background_weight must be positive"),
        (["--hide-rate", "-1"], "hide_rate must be non-negative"),
        (["--split-frames", "0"], "'--split-frames': Input should be greater than or equal to 1"),
        (["--durations", tmp_path / "none.json"], "no such durations file"),
    ):
        res = cli("build", path, "-o", out, "--overwrite", *SIDE, *bad)
        assert res.code == 2 and needle in res.err, (bad, res)
        assert "Traceback" not in res.err
    assert not out.exists()


def test_fit_durations_from_ground_truth_then_decode_with_them(cli, tmp_path):
    gt = shared_path("ikea_asm", "gt_segments_test_derived.json")
    model = tmp_path / "durations.json"
    res = cli("build", gt, "-o", tmp_path / "gt", "--fit-durations", model)
    assert res.code == 0, res
    data = json.loads(model.read_text())
    assert data["kind"] == "durations" and data["videos"] == 117
    assert data["labels"]["spin leg"]["min_frames"] > 50  # spinning a leg in takes seconds
    path = detections(tmp_path, ONE_LEG)
    res = cli("build", path, "-o", tmp_path / "p.json", *SIDE, "--durations", model)
    assert res.code == 0, res
    rec = json.loads((tmp_path / "p.json").read_text())["metadata"]["extra"]["decode_params"]
    assert rec["durations"]["labels"]["spin leg"] == data["labels"]["spin leg"]


def test_eval_plans_reports_whether_each_plan_reaches_its_goal(cli, tmp_path):
    full = [("NA", 5), ("flip table top", 20)] + ONE_LEG[2:] * 4 + [("flip table", 20)]
    (tmp_path / "ref").mkdir()
    (tmp_path / "pred").mkdir()
    a = with_flip_table(tmp_path, full)
    assert cli("build", a, "-o", tmp_path / "ref" / "a.json", *SIDE).code == 0
    assert cli("build", a, "-o", tmp_path / "pred" / "a.json", *SIDE).code == 0
    b = detections(tmp_path, ONE_LEG)
    assert cli("build", b, "-o", tmp_path / "ref" / "b.json", *SIDE).code == 0
    assert cli("build", b, "-o", tmp_path / "pred" / "b.json", *SIDE).code == 0
    res = cli("eval", "plans", "--ref", tmp_path / "ref", "--pred", tmp_path / "pred")
    assert res.code == 0, res
    assert "goal: 1 of 2 built plan(s) reach their domain's goal" in res.out
    assert "  b: 0 of 1 table_top 'upright' (table_top is 'upside down'); 1 of 4 leg" in res.out
    res = cli(
        "eval", "plans", "--ref", tmp_path / "ref", "--pred", tmp_path / "pred", "--format", "json"
    )
    data = json.loads(res.out)
    assert data["reach_goal"] == 1 and data["goal_plans"] == 2
    rows = {r["name"]: r for r in data["plans"]}
    assert rows["a"]["reaches_goal"] is True and rows["a"]["goal_missing"] == []
    assert rows["b"]["reaches_goal"] is False
    assert "leg#4 is 'free'" in rows["b"]["goal_missing"][1]
