"""The plan commands end to end: success and bad input, exit codes, messages, atomic output."""

import json
from pathlib import Path

import networkx as nx

from foonkit.check.load import load_document
from foonkit.io.plan_json import plan_to_json, write_plan_json
from tests.plans import make_plan, obj, salad

FIXTURES = Path(__file__).parent / "fixtures"
POUR = FIXTURES / "valid" / "pour_water.json"


def write(tmp_path, name, plan):
    path = tmp_path / name
    write_plan_json(plan, path)
    return path


def test_help_lists_every_command(cli):
    res = cli("--help")
    assert res.code == 0
    for name in (
        "validate",
        "info",
        "convert",
        "merge",
        "diff",
        "retrieve",
        "schema",
        "build",
        "execute",
        "synth",
    ):
        assert name in res.out


def test_info_json_counts(cli, tmp_path):
    a = write(tmp_path, "a.json", salad())
    res = cli("info", "--format", "json", a, a)
    assert res.code == 0, res
    info = json.loads(res.out)
    assert info["units"] == 6 and info["objects"] == 14 and info["actions"] == 6
    assert info["levels"]["3"] == {"units": 3, "objects": 7}
    # level 1: onion, knife, tomato, bowl; the two chop units still differ (onion vs tomato)
    assert info["levels"]["1"] == {"units": 3, "objects": 4}


def test_info_text(cli):
    res = cli("info", POUR)
    assert res.code == 0 and "1 file(s): 2 units, 6 objects, 2 actions" in res.out
    assert [ln.split() for ln in res.out.splitlines()[-3:]] == [
        ["1", "2", "3"],
        ["2", "2", "6"],
        ["3", "2", "6"],
    ]


def test_convert_to_every_format(cli, tmp_path):
    for ext in ("json", "dot", "mmd", "graphml"):
        out = tmp_path / f"plan.{ext}"
        res = cli("convert", POUR, "-o", out)
        assert res.code == 0, res
        assert out.stat().st_size > 0
    assert load_document(tmp_path / "plan.json", "plan") == load_document(POUR, "plan")
    assert nx.parse_graphml((tmp_path / "plan.graphml").read_text()).number_of_nodes() == 8


def test_convert_is_deterministic(cli, tmp_path):
    cli("convert", POUR, "-o", tmp_path / "one.json")
    cli("convert", tmp_path / "one.json", "-o", tmp_path / "two.json")
    assert (tmp_path / "one.json").read_bytes() == (tmp_path / "two.json").read_bytes()
    assert (tmp_path / "one.json").read_text() == plan_to_json(load_document(POUR, "plan"))


def test_convert_unknown_extension_writes_nothing(cli, tmp_path):
    out = tmp_path / "plan.xlsx"
    res = cli("convert", POUR, "-o", out)
    assert res.code == 2 and "unknown output format '.xlsx'" in res.err
    assert list(tmp_path.iterdir()) == []


def test_convert_missing_input(cli, tmp_path):
    res = cli("convert", tmp_path / "missing.json", "-o", tmp_path / "out.json")
    assert res.code == 2 and "missing.json" in res.err and "no such file" in res.err
    assert not (tmp_path / "out.json").exists()


def test_convert_wrong_schema_input(cli, tmp_path):
    res = cli("convert", FIXTURES / "invalid" / "bad_kind.json", "-o", tmp_path / "out.json")
    assert res.code == 2 and "bad_kind.json:/kind" in res.err
    assert not (tmp_path / "out.json").exists()


def test_convert_not_json_input(cli, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{nope")
    res = cli("convert", bad, "-o", tmp_path / "out.json")
    assert res.code == 2 and "expected JSON" in res.err and "Traceback" not in res.err


def test_convert_into_missing_folder_makes_it(cli, tmp_path):
    res = cli("convert", POUR, "-o", tmp_path / "no" / "such" / "out.json")
    assert res.code == 0 and (tmp_path / "no" / "such" / "out.json").is_file()


def test_failed_write_leaves_no_partial_file(cli, tmp_path, monkeypatch):
    import foonkit.io.atomic as atomic

    out = tmp_path / "out.json"

    def boom(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(atomic.os, "replace", boom)
    try:
        cli("convert", POUR, "-o", out)
    except OSError:
        pass
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_merge_dedupes_and_levels(cli, tmp_path):
    a = write(tmp_path, "a.json", salad())
    b = write(
        tmp_path,
        "b.json",
        make_plan(
            [obj("o1", "onion", "whole"), obj("o2", "knife"), obj("o3", "onion", "chopped")],
            [(["o1", "o2"], "chop", ["o3", "o2"])],
        ),
    )
    res = cli("merge", a, b, "-o", tmp_path / "m.json")
    assert res.code == 0, res
    merged = load_document(tmp_path / "m.json", "plan")
    assert merged.kind == "network" and len(merged.units) == 3
    assert merged.metadata.provenance == [str(a), str(b)]


def test_merge_bad_level(cli, tmp_path):
    res = cli("merge", POUR, POUR, "-o", tmp_path / "m.json", "--level", "5")
    assert res.code == 2 and "'--level'" in res.err and "less than or equal to 3" in res.err


def test_diff_same_and_different(cli, tmp_path):
    a = write(tmp_path, "a.json", salad())
    res = cli("diff", a, a)
    assert res.code == 0 and res.out.strip() == "No changes."
    changed = salad()
    changed.actions[0].confidence = 0.5
    changed.units = changed.units[:2] + [changed.units[2]]
    changed.objects.append(obj("o8", "onion", "fried"))
    changed.actions.append(
        changed.actions[0].model_copy(update={"id": "a4", "label": "fry", "confidence": None})
    )
    from tests.plans import unit

    changed.units.append(unit("u4", "a4", ["o3"], ["o8"]))
    changed.units = [u for u in changed.units if u.id != "u2"]
    changed.actions = [x for x in changed.actions if x.id != "a2"]
    b = write(tmp_path, "b.json", changed)
    res = cli("diff", a, b)
    assert res.code == 1, res
    lines = res.out.splitlines()
    assert "+ u4: fry: onion (chopped) -> onion (fried)" in lines
    assert any(line.startswith("- u2: chop: ") for line in lines)
    assert "~ u1: chop: onion (whole), knife -> onion (chopped), knife" in lines
    assert "    confidence: (none) -> 0.5" in lines
    assert lines[-1] == "1 added, 1 removed, 1 changed."
    data = json.loads(cli("diff", "--format", "json", a, b).out)
    assert data["format_version"] == 1
    assert [len(data[k]) for k in ("added", "removed", "changed")] == [1, 1, 1]
    assert data["changed"][0]["changes"] == [{"field": "confidence", "old": None, "new": 0.5}]


def test_diff_level_1_ignores_states(cli, tmp_path):
    a = write(
        tmp_path,
        "a.json",
        make_plan([obj("o1", "bowl", "empty"), obj("o2", "bowl", "x")], [(["o1"], "wash", ["o2"])]),
    )
    b = write(
        tmp_path,
        "b.json",
        make_plan([obj("o1", "bowl", "dirty"), obj("o2", "bowl", "x")], [(["o1"], "wash", ["o2"])]),
    )
    assert cli("diff", a, b).code == 1
    res = cli("diff", "--level", "1", a, b)
    assert res.code == 1 and "inputs: [bowl (empty)] -> [bowl (dirty)]" in res.out
    assert cli("diff", "--level", "1", a, a).code == 0


def test_diff_missing_file_is_exit_2(cli, tmp_path):
    res = cli("diff", POUR, tmp_path / "missing.json")
    assert res.code == 2 and "missing.json" in res.err


def test_retrieve_writes_a_tree(cli, tmp_path):
    a = write(tmp_path, "a.json", salad())
    out = tmp_path / "tree.json"
    res = cli("retrieve", a, "--goal", "bowl:contains", "-o", out)
    assert res.code == 0, res
    tree = load_document(out, "plan")
    assert [u.id for u in tree.units] == ["u1", "u2", "u3"]
    assert cli("validate", out).code == 0


def test_retrieve_with_kitchen_and_weights_files(cli, tmp_path):
    a = write(tmp_path, "a.json", salad())
    kitchen = tmp_path / "kitchen.txt"
    kitchen.write_text("onion:chopped\ntomato:chopped\nbowl:empty  # the bowl\n")
    weights = tmp_path / "motion.txt"
    weights.write_text("mix\t0.8\nchop\t0.5\n")
    out = tmp_path / "tree.mmd"
    res = cli(
        "retrieve", a, "--goal", "bowl", "--kitchen", kitchen, "--weights", weights, "-o", out
    )
    assert res.code == 0, res
    assert out.read_text().startswith("flowchart LR") and "mix" in out.read_text()


def test_retrieve_unknown_goal_names_closest_labels(cli, tmp_path):
    a = write(tmp_path, "a.json", salad())
    res = cli("retrieve", a, "--goal", "tomatoe", "-o", tmp_path / "t.json")
    assert res.code == 2 and "unknown goal object 'tomatoe'" in res.err and "'tomato'" in res.err
    assert not (tmp_path / "t.json").exists()


def test_retrieve_no_tree_exits_1(cli, tmp_path):
    a = write(tmp_path, "a.json", salad())
    kitchen = tmp_path / "k.json"
    kitchen.write_text(json.dumps([{"label": "knife", "states": []}]))
    res = cli("retrieve", a, "--goal", "bowl", "--kitchen", kitchen, "-o", tmp_path / "t.json")
    assert res.code == 1 and "no task tree" in res.err
    assert not (tmp_path / "t.json").exists()


def test_retrieve_bad_weights_file(cli, tmp_path):
    a = write(tmp_path, "a.json", salad())
    weights = tmp_path / "w.txt"
    weights.write_text("chop\tlots\n")
    res = cli("retrieve", a, "--goal", "bowl", "--weights", weights, "-o", tmp_path / "t.json")
    assert res.code == 2 and "w.txt:1" in res.err and "'lots'" in res.err


def test_debug_shows_traceback(tmp_path):
    import pytest

    from foonkit.cli import main
    from foonkit.errors import InputError

    with pytest.raises(InputError):
        main(["--debug", "convert", str(tmp_path / "missing.json"), "-o", str(tmp_path / "x.json")])


def test_convert_to_a_rerun_recording(cli, tmp_path):
    out = tmp_path / "plan.rrd"
    res = cli("convert", POUR, "-o", out)
    assert res.code == 0, res
    data = out.read_bytes()
    assert data[:4] == b"RRF2" and len(data) > 1000
    assert oct(out.stat().st_mode & 0o777) != oct(0o600)


def test_diff_compares_numbers_within_a_tolerance(tmp_path):
    from foonkit.graph.diff import diff_plans, same_value
    from foonkit.schema import Pose

    assert same_value(
        Pose(position=(0, 0, 0), quaternion=(0, 0, 0, 1)),
        Pose(position=(0, 0, 5e-5), quaternion=(0, 0, 0, -1)),
    )
    assert not same_value(
        Pose(position=(0, 0, 0), quaternion=(0, 0, 0, 1)),
        Pose(position=(0, 0, 2e-4), quaternion=(0, 0, 0, 1)),
    )
    assert not same_value({"a": 1}, {"a": 1, "b": 2}) and not same_value(True, 1)
    a = salad()
    b = salad()
    b.actions[0].confidence = 0.90001
    a.actions[0].confidence = 0.9
    assert diff_plans(a, b).same
    assert not diff_plans(a, b, tolerance=0).same


def test_validate_domain_auto_uses_the_domain_each_plan_names(cli, tmp_path):
    demo = Path(__file__).resolve().parents[1] / "examples" / "ikea" / "demo" / "plan.json"
    data = json.loads(demo.read_text())
    data["actions"][1]["label"] = "hammer"
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    assert cli("validate", bad).code == 0
    res = cli("validate", "--domain", "auto", bad, demo)
    assert res.code == 1 and "FK401" in res.out and "bad.json" in res.out, res
    assert str(demo) not in res.out
    res = cli("validate", "--domain", "ikea_lack_coffee_tabel", demo)
    assert res.code == 2 and "'ikea_lack_coffee_table'" in res.err


def test_convert_to_foon_text_says_what_it_drops(cli, tmp_path):
    demo = Path(__file__).resolve().parents[1] / "examples" / "ikea" / "demo" / "plan.json"
    res = cli("convert", demo, "-o", tmp_path / "demo.txt")
    assert res.code == 0 and "no place for the plan's poses, roles, frame spans" in res.err, res


def test_unwritable_label_names_the_output(cli, tmp_path):
    plan = salad()
    plan.objects[0].label = "on\tion"
    src = write(tmp_path, "a.json", plan)
    res = cli("convert", src, "-o", tmp_path / "a.txt")
    assert res.code == 2 and "(writing " in res.err and "a.txt" in res.err, res
    assert not (tmp_path / "a.txt").exists()
