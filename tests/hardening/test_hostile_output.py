"""Strict JSON out (never NaN or Infinity), keys given twice warned, merge byte-identical in
any input order, and the exit codes of the wrong-output cases."""

from __future__ import annotations

import json
import random
from pathlib import Path

import pytest

from tests.hardening.hostile import PLAN, SIDE_TABLE_RUN, one_line_error, write_json
from tests.support import REPO, TEST_DATA

WEIGHTED = TEST_DATA / "foon" / "weighted.txt"


@pytest.mark.parametrize("rate", ["inf", "nan", "1e999", "-inf"])
def test_foon_success_rates_that_are_not_finite_are_not_kept(cli, tmp_path, rate):
    text = WEIGHTED.read_text().replace("robot\t0.85", f"robot\t{rate}")
    assert rate in text
    path = tmp_path / "w.txt"
    path.write_text(text)
    res = cli("validate", path)
    assert res.code == 1 and "FK010" in res.out and "FK205" not in res.out, res
    assert cli("convert", path, "-o", tmp_path / "w.json").code == 0
    written = (tmp_path / "w.json").read_text()
    assert "Infinity" not in written and "NaN" not in written
    assert json.loads(written, parse_constant=lambda c: pytest.fail(f"{c} written"))


@pytest.mark.parametrize("value", [float("nan"), float("inf")])
def test_a_plan_with_a_non_finite_number_is_never_written_as_json(cli, tmp_path, value):
    plan = json.loads(PLAN.read_text())
    plan["actions"][0]["confidence"] = value
    path = write_json(tmp_path / "p.json", plan)  # Python writes NaN, and reads it back
    assert "FK205" in cli("validate", path).out
    res = cli("convert", path, "-o", tmp_path / "out.json")
    assert res.code == 2 and one_line_error(res.err) and "/actions/0/confidence" in res.err, res
    assert not (tmp_path / "out.json").exists()


def test_keys_given_twice_are_warned(cli, tmp_path):
    text = PLAN.read_text().replace('"kind": "plan"', '"kind": "plan", "kind": "plan"', 1)
    assert text.count('"kind"') >= 2
    path = tmp_path / "p.json"
    path.write_text(text)
    res = cli("validate", path)
    assert res.code == 0 and "FK020 warning: key 'kind' is given twice" in res.out, res
    assert "p.json:1:" in res.out or "p.json:" in res.out


def test_usage_errors_exit_2(cli, tmp_path):
    out = tmp_path / "t.json"
    assert cli("retrieve", PLAN, "--goal", ":", "-o", out).code == 2
    assert cli("diff", "--tolerance", "-1", PLAN, PLAN).code == 2
    pred = tmp_path / "p.csv"
    probs = '"{""pick up leg"": 1.0}"'
    pred.write_text(f"case_name,start_timestamp,end_timestamp,pred_label_name,avg_probs_json\n"
                    f"Lack_Side_Table/1,-3,10,pick up leg,{probs}\n")  # fmt: skip
    res = cli("build", pred, "-o", out)
    assert res.code == 2 and "start_timestamp" in res.err and not out.exists(), res


def _subgraphs() -> list[Path]:
    files = sorted((REPO / "examples" / "foon" / "subgraphs").glob("*.txt"))
    assert len(files) == 111
    return files


@pytest.mark.parametrize("level", [1, 2, 3])
def test_merge_gives_the_same_bytes_in_any_order(cli, tmp_path, level):
    """Merging the same files in another order: byte-identical (the kept node's attributes,
    the order of its states and the provenance do not depend on the order)."""
    files = _subgraphs()[:40]
    shuffled = list(files)
    random.Random(level).shuffle(shuffled)
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    assert cli("merge", *files, "--level", level, "-o", a).code == 0
    assert cli("merge", *shuffled, "--level", level, "-o", b).code == 0
    assert a.read_bytes() == b.read_bytes()


def test_merge_order_with_states_listed_differently(tmp_path):
    """Two plans with the same node, its states listed in another order and another pose:
    one of them is kept, the same one whatever the order of the inputs."""
    from foonkit.graph.merge import merge_plans
    from foonkit.io.plan_json import plan_to_json
    from tests.plans import make_plan, obj

    a = make_plan([obj("o1", "bowl", "clean", "empty"), obj("o2", "bowl", "full")],
                  [(["o1"], "fill", ["o2"])], name="a")  # fmt: skip
    b = make_plan([obj("o1", "bowl", "empty", "clean"), obj("o2", "bowl", "full")],
                  [(["o1"], "fill", ["o2"])], name="b")  # fmt: skip
    for level in (1, 2, 3):
        assert plan_to_json(merge_plans([a, b], level)) == plan_to_json(merge_plans([b, a], level))


def test_detections_and_domains_are_written_strict():
    from foonkit.errors import InputError
    from foonkit.io.strict import non_finite_pointer, strict_json

    assert non_finite_pointer({"a": [1, {"b": float("nan")}]}) == "/a/1/b"
    with pytest.raises(InputError, match="no NaN or infinity"):
        strict_json({"a": [1, {"b": float("inf")}]})
    assert strict_json({"b": 1, "a": "é"}) == '{\n  "a": "é",\n  "b": 1\n}\n'


def test_a_build_writes_plain_json(cli, tmp_path):
    from tests.hardening.hostile import gt_segments

    gt = write_json(tmp_path / "gt.json", gt_segments({"Lack_Side_Table/1": SIDE_TABLE_RUN}))
    assert cli("build", gt, "-o", tmp_path / "p.json").code == 0
    json.loads((tmp_path / "p.json").read_text(), parse_constant=lambda c: pytest.fail(c))
