"""foonkit on the real FOON corpora (../shared/data/foon) and the bundled FOON example."""

import json

from foonkit.check.load import load_document
from foonkit.check.plan import check_plan
from tests.support import REPO, shared_path


def test_foon_111_distinct_units_at_level_3(cli):
    folder = shared_path("foon", "davidpaulius-foon_api", "FOON-111")
    res = cli("info", "--format", "json", folder)
    assert res.code == 0, res
    info = json.loads(res.out)
    assert info["files"] == 111
    # 2,337 units are written in the 111 files; the unit without outputs (0018) is kept and
    # flagged FK013 on reading and FK104 by validation.
    # REFERENCES.md: an independent parser counted 2,212 distinct units at level 3 (foon_api of
    # January 2024 loads 2,211; its 2025 branch 1,906 because of a regression). foonkit finds the
    # same 2,212: identity = multiset of input objects (label, states with related object and
    # contents), the motion label, and the multiset of output objects; motion flags and times
    # are not part of identity.
    assert info["units"] == 2337
    assert info["levels"]["3"]["units"] == 2212
    levels = info["levels"]
    assert levels["1"]["units"] <= levels["2"]["units"] <= levels["3"]["units"]
    assert levels["1"]["objects"] <= levels["2"]["objects"] <= levels["3"]["objects"]


def test_every_malformed_line_in_foon_111_is_reported_with_file_and_line(cli):
    folder = shared_path("foon", "davidpaulius-foon_api", "FOON-111")
    res = cli("validate", "--format", "json", folder)
    assert res.code == 1, res
    report = json.loads(res.out)
    errors = {
        (f["path"].rsplit("/", 1)[-1], d["code"])
        for f in report["files"]
        for d in f["diagnostics"]
        if d["severity"] == "error"
    }
    assert ("0018-barbecue-style_country_ribs.txt", "FK013") in errors
    for f in report["files"]:
        for d in f["diagnostics"]:
            if d["code"].startswith("FK01"):
                assert d["line"] is not None and d["line"] > 0, (f["path"], d)


def test_demo_runs_on_the_bundled_example(tmp_path):
    from foonkit.pipeline import run_foon_demo

    assert len(list((REPO / "examples" / "foon" / "subgraphs").glob("*.txt"))) == 111
    result = run_foon_demo(tmp_path)
    assert result["files"] == 111 and result["tree_units"] > 0
    tree = load_document(tmp_path / "whipped_cream_tree.json", "plan")
    assert [d for d in check_plan(tree) if d.is_error] == []
    assert (tmp_path / "whipped_cream_tree.mmd").read_text().startswith("flowchart LR")


def test_demo_without_the_bundled_examples_fails_cleanly(cli, tmp_path, monkeypatch):
    import foonkit.pipeline

    monkeypatch.setattr(foonkit.pipeline, "examples_dir", lambda: tmp_path / "nowhere")
    res = cli("demo", "-o", tmp_path / "out")
    assert res.code == 2 and "expected the bundled IKEA demonstration" in res.err, res
    assert "Traceback" not in res.err
