"""Fixtures of the hfswin tests: a tiny synthetic dataset and a tiny model trained on it."""

from __future__ import annotations

import pytest

pytest.importorskip("torch")
pytest.importorskip("safetensors")


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory):
    """Three side-table recordings at 64 x 48, 4 fps (train 1, val 1, test 1)."""
    from foonkit.synth.generate import synthesize_dataset

    out = tmp_path_factory.mktemp("hfswin") / "tiny"
    synthesize_dataset(out, 3, "side_table", None, 5, (64, 48), 4.0, 0.3, min_action_frames=2)
    return out


@pytest.fixture(scope="session")
def tiny_weights(tiny_dataset, tmp_path_factory):
    """The tiny config trained for one epoch on the tiny dataset."""
    from foonkit.recognizers.hfswin.train import train

    out = tmp_path_factory.mktemp("hfswin_model") / "tiny.safetensors"
    train(tiny_dataset, out, config="tiny", epochs=1, seed=0)
    return out
