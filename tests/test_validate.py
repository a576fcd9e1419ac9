"""Semantic validation rules and the validate command's contract."""

import json
from pathlib import Path

import pytest

from foonkit.check.load import read_document
from foonkit.check.plan import check_plan, normalised

FIXTURES = Path(__file__).parent / "fixtures"

EXPECTED = {
    "unit_without_outputs": ("FK104", "/units/1/outputs"),
    "dangling_id": ("FK102", "/units/0/inputs/1"),
    "bad_quaternion": ("FK203", "/objects/0/pose/quaternion"),
    "nan_pose": ("FK201", "/objects/0/pose"),
    "duplicate_id": ("FK101", "/objects/2/id"),
    "span_out_of_order": ("FK204", "/actions/1/span"),
    "cycle_in_plan": ("FK108", "/units/0"),
    "state_not_available": ("FK301", "/units/0/inputs/0"),
}


def codes(plan_path):
    plan = read_document(plan_path).plan
    return {(d.code, d.pointer) for d in check_plan(plan)}


@pytest.mark.parametrize("valid", sorted((FIXTURES / "valid").glob("*.json")), ids=lambda p: p.stem)
def test_valid_fixtures_have_no_diagnostics(valid):
    assert codes(valid) == set()


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_semantic_rule(name, cli):
    path = FIXTURES / "semantic" / f"{name}.json"
    code, pointer = EXPECTED[name]
    assert (code, pointer) in codes(path)
    res = cli("validate", path)
    assert res.code == 1, res
    assert f"{path}:{pointer}: {code} error:" in res.out


def test_cycle_is_only_a_warning_in_a_network(cli):
    path = FIXTURES / "semantic" / "cycle_in_network.json"
    res = cli("validate", path)
    assert res.code == 0, res
    assert "FK109 warning" in res.out and "u1 -> u2 -> u1" in res.out


def test_near_unit_quaternion_is_normalised_with_a_warning(cli):
    path = FIXTURES / "semantic" / "near_unit_quaternion.json"
    res = cli("validate", path)
    assert res.code == 0 and "FK202 warning" in res.out and "normalised" in res.out
    plan = normalised(read_document(path).plan)
    q = plan.objects[1].pose.quaternion
    assert abs(sum(v * v for v in q) - 1) < 1e-12


def test_json_format(cli):
    path = FIXTURES / "semantic" / "dangling_id.json"
    res = cli("validate", "--format", "json", path, FIXTURES / "valid" / "pour_water.json")
    assert res.code == 1
    report = json.loads(res.out)
    first, second = report["files"]
    assert first["path"] == str(path) and first["valid"] is False
    d = next(d for d in first["diagnostics"] if d["code"] == "FK102")
    assert set(d) == {"code", "severity", "pointer", "line", "message"}
    assert d["severity"] == "error" and d["pointer"] == "/units/0/inputs/1"
    assert second["valid"] is True and second["diagnostics"] == []


def test_missing_file_exits_2(cli, tmp_path):
    res = cli("validate", tmp_path / "nope.json")
    assert res.code == 2
    assert f"{tmp_path / 'nope.json'}: FK001 error: no such file" in res.out


def test_not_json_exits_2_with_line(cli, tmp_path):
    path = tmp_path / "broken.json"
    path.write_text('{"kind": "plan",\n "units": [}\n')
    res = cli("validate", path)
    assert res.code == 2
    assert f"{path}:2: FK003 error: expected JSON" in res.out


def test_not_utf8_exits_2(cli, tmp_path):
    path = tmp_path / "latin1.json"
    path.write_bytes('{"label": "crème"}'.encode("latin-1"))
    res = cli("validate", path)
    assert res.code == 2
    assert "FK002 error: expected UTF-8 text, found byte 0xe8" in res.out


def test_unknown_document_kind_exits_2(cli, tmp_path):
    path = tmp_path / "other.json"
    path.write_text('{"hello": 1}')
    res = cli("validate", path)
    assert res.code == 2 and "FK006" in res.out and "kind plan, network" in res.out


def test_one_unreadable_file_among_good_ones_exits_2(cli, tmp_path):
    res = cli("validate", FIXTURES / "valid" / "pour_water.json", tmp_path / "missing.json")
    assert res.code == 2


def test_folder_is_expanded(cli):
    res = cli("validate", FIXTURES / "valid")
    assert res.code == 0 and "2 files checked: 0 error(s)" in res.err + res.out


def test_empty_folder_is_an_error(cli, tmp_path):
    res = cli("validate", tmp_path)
    assert res.code == 2 and "holds no .json or FOON .txt files" in res.err


def test_every_code_is_documented():
    from foonkit.diagnostics import CODES, Diagnostic, Severity

    with pytest.raises(ValueError):
        Diagnostic(code="FK999", severity=Severity.ERROR, message="x")
    assert all(code.startswith("FK") and len(code) == 5 for code in CODES)


def test_readme_lists_every_diagnostic_code():
    from foonkit.diagnostics import codes_table

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    assert codes_table() in readme, "run: .venv/bin/python -m foonkit.diagnostics README.md"
