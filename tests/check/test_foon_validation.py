"""Validation of real FOON files: located by line, one finding counted once, and no warnings
for what FOON allows (revisited states, several time intervals, 'assumed' in any case)."""

from __future__ import annotations

import json

from foonkit.resources import example

SUBGRAPHS = example("foon/subgraphs")


def report(cli, *args):
    res = cli("validate", "--format", "json", *args)
    return res, {f["path"]: f["diagnostics"] for f in json.loads(res.out)["files"]}


def test_the_bundled_recipes_warn_only_about_real_oddities(cli):
    res, files = report(cli, SUBGRAPHS)
    assert len(files) == 111 and res.code == 1  # two real errors: a unit without outputs, ...
    codes = [d["code"] for ds in files.values() for d in ds]
    assert "FK109" not in codes  # a bowl emptied again is a revisit, not a cycle
    assert "FK104" not in codes and "FK105" not in codes  # the reader's FK013/FK014 say it
    assert codes.count("FK013") == 1 and codes.count("FK014") == 1
    times = [d["message"] for ds in files.values() for d in ds if d["code"] == "FK011"]
    assert not any("1:04-1:07>" in m or "-0:48," in m for m in times), times
    for ds in files.values():
        for d in ds:
            assert d["line"] is not None and d["pointer"] == "", d  # lines, not JSON pointers
            assert "'u" not in d["message"] and "'o" not in d["message"], d  # no internal ids


def test_a_unit_finding_is_named_by_its_line(cli):
    path = SUBGRAPHS / "0032-cheeseburger.txt"
    res = cli("validate", path)
    assert f"{path}:87: FK111 warning: object 'patty (raw; " in res.out, res


def test_all_cycles_reports_revisited_states_too(cli):
    path = SUBGRAPHS / "0011-easy_tomato_soup.txt"
    assert "FK109" not in cli("validate", path).out
    res = cli("validate", "--all-cycles", path)
    assert res.code == 0 and "FK109 warning: units form a cycle" in res.out, res


def test_a_merged_network_still_reports_a_cycle_of_made_states(cli, tmp_path):
    net = tmp_path / "net.json"
    assert cli("merge", SUBGRAPHS, "-o", net).code == 0
    _, files = report(cli, net)
    cycles = [d for d in files[str(net)] if d["code"] == "FK109"]
    assert len(cycles) == 1  # only one cycle is left once the recipes' starting items are at hand
