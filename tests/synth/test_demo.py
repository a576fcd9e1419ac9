"""The bundled demonstration (examples/ikea/demo) is complete, small and self-consistent."""

from pathlib import Path

import numpy as np
import pytest

from foonkit.check.load import load_document
from foonkit.io.recording import Recording

DEMO = Path(__file__).resolve().parents[2] / "examples" / "ikea" / "demo"
#: how the bundled demo was made (examples/ikea/README.md)
DEMO_ARGS = ["--seed", "0", "--size", "320x240", "--fps", "8", "--duration-scale", "0.6"]


def test_demo_is_small_and_complete():
    size = sum(p.stat().st_size for p in DEMO.rglob("*") if p.is_file())
    assert size < 10 * 2**20
    rec = Recording(DEMO)
    assert (rec.camera.width, rec.camera.height) == (320, 240)
    assert 100 < len(rec) < 400 and rec.has_depth and rec.has_masks
    ann = rec.annotations()
    assert len(ann["frames"]) == len(rec)
    assert rec.rgb(len(rec) - 1).shape == (240, 320, 3)
    depth = rec.depth(0)
    assert 0.5 < np.median(depth[depth > 0]) < 3.0
    plan = load_document(DEMO / "plan.json", "plan")
    assert plan.metadata.domain == "ikea_lack_side_table" and len(plan.units) == 18


def test_demo_camera_is_placed_like_the_paper():
    """About 1 m from the front-right corner of the workbench, facing it (paper section 4.3)."""
    T = Recording(DEMO).camera.T_world_camera
    corner = np.array([0.45, -0.30, 0.0])  # the side-table workbench is 0.9 x 0.6 m
    assert 0.85 < np.linalg.norm(T[:3, 3] - corner) < 1.2
    assert np.dot(T[:3, 2], corner - T[:3, 3]) > 0  # looking towards it


@pytest.mark.slow
def test_demo_regenerates_byte_for_byte(cli, tmp_path):
    res = cli("synth", "-o", tmp_path / "demo", *DEMO_ARGS)
    assert res.code == 0, res
    for p in sorted(DEMO.rglob("*")):
        if p.is_file():
            assert (tmp_path / "demo" / p.relative_to(DEMO)).read_bytes() == p.read_bytes(), p


def test_build_recovers_the_true_plan_from_the_demo_annotations():
    """The decoder turns the demo's ground-truth labels back into the true plan."""
    from foonkit.check.load import load_tracks
    from foonkit.decode.build import build_plan
    from foonkit.domains import load_domain

    true = load_document(DEMO / "plan.json", "plan")
    want = [
        (a.label, a.span.start, a.span.end)
        for a in sorted(true.actions, key=lambda a: a.span.start)
    ]
    (track,) = load_tracks(DEMO / "annotations.json").values()
    for mode in ("viterbi", "none"):
        plan = build_plan(track, load_domain(true.metadata.domain), decode_mode=mode).plan
        got = [
            (a.label, a.span.start, a.span.end)
            for a in sorted(plan.actions, key=lambda a: a.span.start)
        ]
        assert got == want, mode
