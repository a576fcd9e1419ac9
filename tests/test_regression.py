"""Outputs foonkit made before a change, made again byte for byte.

The manifests in ``tests/data/regression/`` hold the sha256 of every file written by:

* ``foonkit build`` on the 117 IKEA ASM test videos: the ground truth, and the released P3D and
  C3D predictions with ``--decode none`` and ``--decode viterbi`` (``<set>.sha256``);
* ``foonkit synth --furniture coffee_table --seed 3 --size 96x72 --fps 6 --duration-scale 0.5``
  (``coffee.sha256``; the instance masks were added later, every other file kept its bytes)
  and the bundled demo's command (``demo_rec.sha256``, slow).

A change that alters any of these bytes must say why and regenerate the manifest on purpose.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import pytest

from foonkit.check.load import load_tracks
from foonkit.decode.build import build_plans
from foonkit.io.plan_json import plan_file_name, plan_to_json
from tests.support import REPO, TEST_DATA, shared_path

MANIFESTS = TEST_DATA / "regression"
SETS = {
    "gt": ("gt_segments_test_derived.json", None),
    "p3d_none": ("predictions/p3d_rgb_top__segments_pred.csv.gz", "none"),
    "p3d_viterbi": ("predictions/p3d_rgb_top__segments_pred.csv.gz", "viterbi"),
    "c3d_none": ("predictions/c3d_rgb_top__segments_pred.csv.gz", "none"),
    "c3d_viterbi": ("predictions/c3d_rgb_top__segments_pred.csv.gz", "viterbi"),
}


def manifest(name: str) -> dict[str, str]:
    lines = (MANIFESTS / f"{name}.sha256").read_text().splitlines()
    return {path.removeprefix("./"): digest for digest, path in (ln.split("  ", 1) for ln in lines)}


def sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


@pytest.mark.parametrize("name", sorted(SETS))
def test_plans_of_the_ikea_asm_test_videos_are_byte_identical(name, monkeypatch):
    source, decode = SETS[name]
    # the plans name their source as the manifests' command typed it, from the checkout
    monkeypatch.chdir(REPO)
    tracks = load_tracks(os.path.relpath(shared_path("ikea_asm", source), REPO))
    built = build_plans(tracks, decode_mode=decode)
    got = {str(plan_file_name(v)): sha(plan_to_json(r.plan).encode()) for v, r in built}
    want = manifest(name)
    assert len(want) == 117
    changed = sorted(k for k in want if got.get(k) != want[k])
    assert got.keys() == want.keys() and not changed, changed[:5]


def recording_hashes(folder: Path) -> dict[str, str]:
    return {
        str(p.relative_to(folder)): sha(p.read_bytes())
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def test_synth_makes_the_same_coffee_table_recording(cli, tmp_path):
    pytest.importorskip("pybullet", reason="foonkit synth needs the 'sim' extra (pybullet)")
    out = tmp_path / "coffee"
    args = ["--furniture", "coffee_table", "--seed", "3", "--size", "96x72", "--fps", "6"]
    res = cli("synth", "-o", out, *args, "--duration-scale", "0.5")
    assert res.code == 0, res
    got, want = recording_hashes(out), manifest("coffee")
    assert len(want) == 1101
    changed = sorted(k for k in want if got.get(k) != want[k])
    assert got.keys() == want.keys() and not changed, changed[:5]


@pytest.mark.slow
def test_synth_makes_the_same_demo_recording(cli, tmp_path):
    pytest.importorskip("pybullet", reason="foonkit synth needs the 'sim' extra (pybullet)")
    out = tmp_path / "demo_rec"
    res = cli("synth", "-o", out, "--seed", "0", "--size", "320x240", "--fps", "8",
              "--duration-scale", "0.6")  # fmt: skip
    assert res.code == 0, res
    assert recording_hashes(out) == manifest("demo_rec")
