"""The FOON text reader's shortcut for units whose sides it has read before gives exactly what
reading every line gives: the same plan (nodes, units, action origins) and the same
diagnostics at the same lines."""

from __future__ import annotations

import pytest

from foonkit.io import foon_text
from foonkit.io.foon_text import made_unit, parse_foon_text
from foonkit.resources import examples_dir
from foonkit.schema.plan import FunctionalUnit, UnitObject
from tests.support import shared_path

TRICKY = "\n".join(
    [
        "# Source:\thttps://example.org/recipe",
        "O1\tbowl\t0",
        "S1\tempty",
        "M1\tpick-and-place\t0:01\t0:02",
        "O1\tbowl\t1",
        "S2\ton\t[table]",
        "//",
        "O1\tbowl\t0",
        "S1\tempty",
        "M1\tpick-and-place\t0:03\t0:04",
        "O1\tbowl\t1",
        "S2\ton\t[table]",
        "//",
        "// a comment after the separator",
        "O1\tbowl\t0",
        "S1\tempty",
        "M1\tpick-and-place\tsoon\t0:05",  # an FK011 time in a unit made from known sides
        "O1\tbowl\t1",
        "S2\ton\t[table]",
        "//",
        "O1\tbowl\t0\t!",  # a goal: read line by line
        "S1\tempty",
        "M1\tpour\t0:06\t0:07",
        "O1\tbowl\t1",
        "S2\ton\t[table]",
        "//",
        "//",
        "O7\tcup\t0",
        "S1\tempty",
        "M1\tpick-and-place\t0:08\t0:09",
        "M2\tpour\t0:10\t0:11",  # a second motion line
        "O7\tcup\t1",
        "//",
        "O1\twhisk\t0",  # O1 named bowl before: FK016 once
        "S1\tempty",
        "M1\tpick-and-place\t0:12\t0:13",
        "O1\tbowl\t1",
        "S2\ton\t[table]",
        "//",
        "O1\tbowl\t0",
        "S1\tempty",
        "M1\tpick-and-place\t0:14\t0:15",
        "O1\tbowl\t1",
        "S2\ton\t[table]",
    ]
)


def _line_by_line(monkeypatch, text: str, path: str):
    with monkeypatch.context() as patch:
        patch.setattr(foon_text._Reader, "known_unit", lambda self, block, first: False)
        return parse_foon_text(text, path)


def _same(monkeypatch, text: str, path: str) -> None:
    fast, fast_found = parse_foon_text(text, path)
    slow, slow_found = _line_by_line(monkeypatch, text, path)
    assert fast.model_dump() == slow.model_dump()
    assert [d.render() for d in fast_found] == [d.render() for d in slow_found]


def test_known_sides_read_as_every_line(monkeypatch):
    _same(monkeypatch, TRICKY, "tricky.txt")
    _same(monkeypatch, TRICKY.replace("\n", "\r\n"), "crlf.txt")
    plan, found = parse_foon_text(TRICKY, "tricky.txt")
    assert len(plan.units) == 8  # the second motion line begins a unit
    assert [a.origin for a in plan.actions][:3] == ["tricky.txt:2", "tricky.txt:8", "tricky.txt:15"]
    assert {d.code for d in found} >= {"FK011", "FK016", "FK010"}


def test_bundled_foon_files_read_as_every_line(monkeypatch):
    files = sorted((examples_dir() / "foon").rglob("*.txt"))
    assert files
    for path in files:
        _same(monkeypatch, path.read_text(encoding="utf-8"), str(path))


def test_the_mpii_network_reads_as_every_line(monkeypatch):
    mpii = shared_path("foon", "davidpaulius-foon_api-java-prototype")
    path = mpii / "max_planck_revised-3.1.2017.txt"
    if not path.is_file():
        pytest.skip(f"needs {path}")
    _same(monkeypatch, path.read_text(encoding="utf-8"), str(path))


def test_a_made_unit_is_the_constructed_model():
    sides = [UnitObject(object="o1"), UnitObject(object="o2", moving=True)]
    made = made_unit("u1", sides[:1], "a1", sides[1:])
    built = FunctionalUnit.model_construct(
        {"id", "inputs", "action", "outputs"},
        id="u1",
        inputs=sides[:1],
        action="a1",
        outputs=sides[1:],
    )
    assert made == built and made.model_dump() == built.model_dump()
    assert made.model_fields_set == built.model_fields_set
    assert made.model_dump_json() == built.model_dump_json()
