"""``foonkit build`` and ``foonkit eval`` end to end, and their failure paths."""

from __future__ import annotations

import json

from tests.support import shared_path


def detections(tmp_path, labels):
    classes = [
        "NA",
        "pick up leg",
        "align leg screw with table thread",
        "spin leg",
        "flip table top",
    ]
    frames, i = [], 0
    for label, n in labels:
        for _ in range(n):
            frames.append(
                {
                    "index": i,
                    "actions": [
                        {"label": c, "score": 0.8 if c == label else 0.05} for c in classes
                    ],
                }
            )
            i += 1
    path = tmp_path / "demo.json"
    path.write_text(
        json.dumps(
            {
                "schema_version": "1.0",
                "kind": "detections",
                "video": "demo",
                "fps": 25,
                "classes": {"actions": classes},
                "frames": frames,
            }
        )
    )
    return path


def test_build_one_recording(cli, tmp_path):
    path = detections(
        tmp_path,
        [
            ("NA", 5),
            ("flip table top", 20),
            ("pick up leg", 20),
            ("align leg screw with table thread", 20),
            ("spin leg", 30),
        ],
    )
    out = tmp_path / "plan.json"
    res = cli("build", path, "-o", out, "--domain", "ikea_lack_side_table")
    assert res.code == 0, res
    plan = json.loads(out.read_text())
    assert [a["label"] for a in sorted(plan["actions"], key=lambda a: a["span"]["start"])] == [
        "flip_top",
        "pick_up",
        "align",
        "spin",
    ]
    assert plan["metadata"]["domain"] == "ikea_lack_side_table"
    res = cli(
        "build",
        path,
        "-o",
        tmp_path / "naive.json",
        "--domain",
        "ikea_lack_side_table",
        "--decode",
        "none",
    )
    assert res.code == 0, res


def test_build_errors(cli, tmp_path):
    path = detections(tmp_path, [("NA", 5), ("pick up leg", 20)])
    res = cli("build", path, "-o", tmp_path / "p.json", "--domain", "ikea_kallax_drawer_x")
    assert res.code == 2 and "ikea_kallax_drawer" in res.err
    res = cli("build", path, "-o", tmp_path / "p.json")  # no domain and none in the name
    assert res.code == 2 and "--domain" in res.err
    res = cli("build", tmp_path / "missing.json", "-o", tmp_path / "p.json")
    assert res.code == 2 and "no such file" in res.err
    res = cli(
        "build",
        path,
        "-o",
        tmp_path / "p.json",
        "--domain",
        "ikea_lack_side_table",
        "--decode",
        "beam",
    )
    assert res.code == 2 and "viterbi" in res.err
    assert not (tmp_path / "p.json").exists()


def test_unknown_label_names_the_domain_labels(cli, tmp_path):
    path = tmp_path / "d.json"
    path.write_text(
        json.dumps(
            {
                "schema_version": "1.0",
                "kind": "detections",
                "video": "v",
                "classes": {"actions": ["NA", "dance"]},
                "frames": [{"index": 0, "actions": [{"label": "dance", "score": 1.0}]}],
            }
        )
    )
    res = cli("build", path, "-o", tmp_path / "p.json", "--domain", "ikea_lack_side_table")
    assert res.code == 2
    assert "'dance'" in res.err and "'pick up leg'" in res.err and "ikea_lack_side_table" in res.err


def test_build_ground_truth_folder_and_eval_plans(cli, tmp_path):
    gt = shared_path("ikea_asm", "gt_segments_test_derived.json")
    out = tmp_path / "gt"
    res = cli("build", gt, "-o", out)
    assert res.code == 0, res
    files = sorted(out.rglob("*.json"))
    assert len(files) == 117
    assert (out / "Lack_Side_Table").is_dir()
    res = cli(
        "eval", "plans", "--ref", out, "--pred", out, "--format", "json", "--ged-max-nodes", "0"
    )
    assert res.code == 0, res
    data = json.loads(res.out)
    assert data["unit_f1"] == 1.0 and data["edit_score"] == 1.0 and len(data["plans"]) == 117
    assert {"unit_f1", "edit_score", "ged", "plans"} <= set(data)


def test_eval_actions_json(cli):
    gt = shared_path("ikea_asm", "gt_segments_test_derived.json")
    pred = shared_path("ikea_asm", "predictions", "c3d_rgb_top__segments_pred.csv.gz")
    res = cli("eval", "actions", "--gt", gt, "--pred", pred, "--format", "json")
    assert res.code == 0, res
    data = json.loads(res.out)
    assert {"top1", "top3", "macro_recall", "mAP", "videos"} <= set(data)
    assert abs(data["top1"] - 45.73) < 0.5  # published C3D top-1
    plain = json.loads(
        cli("eval", "actions", "--gt", gt, "--pred", pred, "--format", "json", "--plain").out
    )
    assert plain["official"] is False and plain["top1"] != data["top1"]


def test_eval_errors(cli, tmp_path):
    res = cli("eval", "plans", "--ref", tmp_path / "nope", "--pred", tmp_path)
    assert res.code == 2 and "no such file" in res.err
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    res = cli("eval", "plans", "--ref", tmp_path / "a", "--pred", tmp_path / "b")
    assert res.code == 2 and "no plans matched" in res.err


def test_eval_actions_on_detections_files(cli, tmp_path):
    classes = ["NA", "pick up leg", "spin leg"]

    def seg_file(name, segs):
        path = tmp_path / name
        path.write_text(
            json.dumps(
                {
                    "schema_version": "1.0",
                    "kind": "detections",
                    "video": "v",
                    "classes": {"actions": classes},
                    "segments": segs,
                }
            )
        )
        return path

    gt = seg_file(
        "gt.json",
        [
            {"start": 0, "end": 9, "label": "pick up leg"},
            {"start": 10, "end": 19, "label": "spin leg"},
        ],
    )
    pred = seg_file(
        "pred.json",
        [
            {"start": 0, "end": 14, "probs": [0.1, 0.8, 0.1]},
            {"start": 15, "end": 19, "probs": [0.1, 0.2, 0.7]},
        ],
    )
    data = json.loads(
        cli("eval", "actions", "--gt", gt, "--pred", pred, "--format", "json", "--plain").out
    )
    assert data["top1"] == 75.0  # frames 10-14 wrong
    assert data["macro_recall"] == 75.0  # pick up 10/10, spin 5/10
    assert data["top3"] == 100.0


def test_beam_option(cli, tmp_path):
    path = detections(tmp_path, [("NA", 5), ("pick up leg", 20)])
    res = cli(
        "build", path, "-o", tmp_path / "p.json", "--domain", "ikea_lack_side_table", "--beam", "0"
    )
    assert res.code == 2 and "--beam" in res.err
    res = cli(
        "build",
        path,
        "-o",
        tmp_path / "p.json",
        "--domain",
        "ikea_lack_side_table",
        "--beam",
        "400",
    )
    assert res.code == 0, res


def test_bad_detections_leave_no_output(cli, tmp_path):
    out = tmp_path / "p.json"
    empty = tmp_path / "empty.json"
    empty.write_text(json.dumps({"schema_version": "1.0", "kind": "detections", "frames": []}))
    res = cli("build", empty, "-o", out, "--domain", "ikea_lack_side_table")
    assert res.code == 1 and "FK416" in res.err and "empty" in res.err
    disorder = tmp_path / "disorder.json"
    disorder.write_text(
        json.dumps(
            {
                "schema_version": "1.0",
                "kind": "detections",
                "classes": {"actions": ["NA"]},
                "frames": [{"index": 3, "actions": []}, {"index": 1, "actions": []}],
            }
        )
    )
    res = cli("build", disorder, "-o", out, "--domain", "ikea_lack_side_table")
    assert res.code == 1 and "FK411" in res.err
    assert not out.exists()


def test_many_recordings_write_a_folder(cli, tmp_path):
    classes = ["NA", "pick up leg"]
    rec = lambda name: {  # noqa: E731
        "video": f"Lack_Side_Table/{name}",
        "classes": {"actions": classes},
        "segments": [
            {"start": 0, "end": 9, "probs": [0.9, 0.1]},
            {"start": 10, "end": 39, "probs": [0.1, 0.9]},
        ],
    }
    path = tmp_path / "many.json"
    path.write_text(
        json.dumps(
            {"schema_version": "1.0", "kind": "detections", "recordings": [rec("a"), rec("b")]}
        )
    )
    res = cli("build", path, "-o", tmp_path / "out")
    assert res.code == 0, res
    assert sorted(p.name for p in (tmp_path / "out" / "Lack_Side_Table").iterdir()) == [
        "a.json",
        "b.json",
    ]
    res = cli("build", path, "-o", tmp_path / "x.json")
    assert res.code == 2 and "folder" in res.err
