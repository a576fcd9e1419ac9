"""Every plan-reading command on bad input: exit code and a message naming the file."""

from pathlib import Path

import pytest

FIXTURES = Path(__file__).parent / "fixtures"
GOOD = FIXTURES / "valid" / "pour_water.json"


def commands(bad, out):
    return {
        "info": ["info", bad],
        "convert": ["convert", bad, "-o", out],
        "merge": ["merge", GOOD, bad, "-o", out],
        "diff": ["diff", GOOD, bad],
        "retrieve": ["retrieve", bad, "--goal", "bowl", "-o", out],
    }


def make_bad(kind, tmp_path):
    path = tmp_path / f"{kind}.json"
    if kind == "missing":
        return path, "no such file"
    if kind == "not_json":
        path.write_text('{"kind": "plan", "units": [')
        return path, "expected JSON"
    if kind == "not_utf8":
        path.write_bytes(b'{"kind": "plan", "metadata": {"name": "caf\xe9"}}')
        return path, "expected UTF-8"
    if kind == "wrong_schema":
        path.write_text((FIXTURES / "invalid" / "unknown_key.json").read_text())
        return path, "Additional properties are not allowed"
    source = {"dangling_id": "dangling_id", "bad_quaternion": "bad_quaternion", "nan": "nan_pose"}[
        kind
    ]
    path.write_text((FIXTURES / "semantic" / f"{source}.json").read_text())
    return path, {"dangling_id": "FK102", "bad_quaternion": "FK203", "nan": "FK201"}[kind]


UNREADABLE = ["missing", "not_json", "not_utf8", "wrong_schema"]
BROKEN = ["dangling_id", "bad_quaternion", "nan"]


@pytest.mark.parametrize("command", ["info", "convert", "merge", "diff", "retrieve"])
@pytest.mark.parametrize("kind", UNREADABLE + BROKEN)
def test_bad_input(cli, tmp_path, command, kind):
    bad, message = make_bad(kind, tmp_path)
    out = tmp_path / "out" / "result.json"
    out.parent.mkdir()
    res = cli(*commands(bad, out)[command])
    assert res.code == (2 if kind in UNREADABLE else 1), res
    assert str(bad) in res.err and message in res.err, res
    assert res.err.count("\n") == 1 and "Traceback" not in res.err
    assert list(out.parent.iterdir()) == []


@pytest.mark.parametrize("name", ["unit_without_outputs", "cycle_in_plan", "state_not_available"])
def test_semantic_errors_are_noted_but_do_not_block_conversion(cli, tmp_path, name):
    out = tmp_path / "out.json"
    res = cli("convert", FIXTURES / "semantic" / f"{name}.json", "-o", out)
    assert res.code == 0, res
    assert "note: the input has" in res.err and out.exists()
