"""Tiny synthetic recordings shared by the synth tests (rendered once per session)."""

from __future__ import annotations

import pytest

pytest.importorskip("pybullet", reason="foonkit synth needs the 'sim' extra (pybullet)")

TINY = {"size": (96, 72), "fps": 3.0, "duration_scale": 0.5}


@pytest.fixture(scope="session")
def tiny_recording(tmp_path_factory):
    from foonkit.synth.generate import synthesize

    out = tmp_path_factory.mktemp("synth") / "side"
    summary = synthesize(out, "side_table", seed=5, **TINY)
    return out, summary


@pytest.fixture(scope="session")
def tiny_coffee(tmp_path_factory):
    from foonkit.synth.generate import synthesize

    out = tmp_path_factory.mktemp("synth") / "coffee"
    synthesize(out, "coffee_table", seed=2, size=(96, 72), fps=2.0, duration_scale=0.5)
    return out


@pytest.fixture(scope="session")
def tiny_options():
    return dict(TINY)
