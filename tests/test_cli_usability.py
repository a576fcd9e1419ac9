"""The command line as a user meets it: versions, help with examples and choices, one overwrite
policy, refused write-only inputs, swapped evaluation inputs, readable diffs."""

from __future__ import annotations

import json
import os
import re

import pytest

from foonkit import __version__
from foonkit.resources import example
from tests.support import REPO, shared_path

DEMO = example("ikea/demo")
POUR = REPO / "tests" / "fixtures" / "valid" / "pour_water.json"


def test_version(cli):
    res = cli("--version")
    assert res.code == 0 and res.out.strip() == f"foonkit {__version__}"


def test_every_command_has_examples_in_its_help(cli):
    names = re.findall(r"^  (\w+)\s{2,}", cli("--help").out.split("Commands:", 1)[1], flags=re.M)
    for name in names:
        res = cli(name, "--help")
        assert res.code == 0 and "Examples:" in res.out and "<list[" not in res.out, name
    for sub in ("actions", "plans", "pose", "recognizer"):
        assert "Examples:" in cli("eval", sub, "--help").out


def test_help_lists_the_choices(cli):
    assert "ikea_lack_side_table" in cli("build", "--help").out
    assert "viterbi|none" in cli("build", "--help").out
    listed = cli("domains", "--format", "json")
    assert {d["name"] for d in json.loads(listed.out)} >= {"ikea_lack_side_table"}


def test_one_overwrite_policy(cli, tmp_path):
    out = tmp_path / "p.json"
    assert cli("convert", POUR, "-o", out).code == 0
    res = cli("convert", POUR, "-o", out)
    assert res.code == 2 and "pass --overwrite" in res.err
    assert cli("convert", POUR, "-o", out, "--overwrite").code == 0
    folder = tmp_path / "plans"
    gt = shared_path("ikea_asm", "gt_segments_test_derived.json")
    assert cli("build", gt, "-o", folder).code == 0
    res = cli("build", gt, "-o", folder)
    assert res.code == 2 and "pass --overwrite" in res.err
    assert cli("build", gt, "-o", folder, "--overwrite").code == 0
    assert len(list(folder.rglob("*.json"))) == 117


def test_outputs_that_are_not_plain_files_are_refused(cli, tmp_path):
    fifo = tmp_path / "pipe.json"
    os.mkfifo(fifo)
    res = cli("convert", POUR, "-o", fifo, "--overwrite")
    assert res.code == 2 and "not a regular file" in res.err
    link = tmp_path / "link.json"
    target = tmp_path / "elsewhere.json"
    target.write_text("keep me")
    link.symlink_to(target)
    res = cli("convert", POUR, "-o", link)
    assert res.code == 2 and "symbolic link" in res.err and target.read_text() == "keep me"
    blocker = tmp_path / "file"
    blocker.write_text("x")
    res = cli("convert", POUR, "-o", blocker / "p.json")
    assert res.code == 2 and "is a file, not a folder" in res.err
    assert cli("convert", POUR, "-o", tmp_path / "new" / "deep" / "p.json").code == 0


@pytest.mark.parametrize("suffix", [".graphml", ".mmd", ".dot", ".rrd"])
def test_write_only_formats_are_refused_as_input(cli, tmp_path, suffix):
    out = tmp_path / f"plan{suffix}"
    assert cli("convert", POUR, "-o", out).code == 0
    res = cli("diff", POUR, out)
    assert res.code == 2 and f"foonkit writes {suffix} files but does not read them" in res.err


def test_unknown_output_format_fails_before_reading(cli, tmp_path):
    res = cli("convert", tmp_path / "missing.json", "-o", tmp_path / "x.pdf")
    assert res.code == 2 and "unknown output format '.pdf'" in res.err


def test_swapped_evaluation_inputs_are_named(cli, tmp_path):
    gt = shared_path("ikea_asm", "gt_segments_test_derived.json")
    pred = shared_path("ikea_asm", "predictions", "p3d_rgb_top__segments_pred.csv.gz")
    res = cli("eval", "actions", "--gt", pred, "--pred", gt)
    assert res.code == 2 and "swapped" in res.err
    built = tmp_path / "built.json"
    assert cli("build", DEMO, "-o", built).code == 0
    res = cli("eval", "plans", "--ref", built, "--pred", DEMO / "plan.json")
    assert res.code == 2 and "swapped" in res.err
    res = cli("eval", "plans", "--ref", DEMO / "plan.json", "--pred", built)
    assert res.code == 0 and re.search(r"unit F1.*\n\s*1\s+1\.000", res.out), res.out


def test_build_takes_a_recording_folder(cli, tmp_path):
    res = cli("build", DEMO, "-o", tmp_path / "plan.json")
    assert res.code == 0 and "the recording's ground truth" in res.err
    empty = tmp_path / "rec"
    empty.mkdir()
    res = cli("build", empty, "-o", tmp_path / "p2.json")
    assert res.code == 2 and "foonkit recognize" in res.err


def test_diff_structure_and_readable_spans(cli, tmp_path):
    built = tmp_path / "built.json"
    assert cli("build", DEMO, "-o", built).code == 0
    plan = json.loads(built.read_text())
    plan["actions"][0]["span"] = {"start": 0, "end": 3}
    for node in plan["objects"]:
        if "pose" in node:
            node["pose"]["position"][0] += 0.01
    built.write_text(json.dumps(plan))
    full = cli("diff", DEMO / "plan.json", built)
    assert full.code == 1 and "-> frames 0-3" in full.out and "{'start'" not in full.out, full
    assert "m, q (" in full.out  # poses read as position and quaternion
    same = cli("diff", "--structure", DEMO / "plan.json", built)
    assert same.code == 0 and same.out.strip() == "No changes.", same


def test_first_compile_of_the_decoder_is_announced(monkeypatch, tmp_path):
    from foonkit.decode import viterbi

    said = []
    if viterbi.kernel.numba is None:
        pytest.skip("numba (the fast extra) is not installed: nothing is compiled")
    cache_file = viterbi.kernel.forward._cache._cache_file
    monkeypatch.setattr(cache_file, "_index_path", str(tmp_path / "forward.nbi"))
    viterbi.announce_compilation(said.append)
    assert said and "compiling" in said[0]
    monkeypatch.undo()
    if not viterbi._kernel_index(viterbi.kernel.forward).is_file():
        pytest.skip("the kernels were never compiled on this machine")
    said.clear()
    if viterbi._kernel_index(viterbi.kernel.backward).is_file():
        viterbi.announce_compilation(said.append)
        assert not said, "a cached kernel is announced as compiling"
