"""A small synthetic recording with instance masks and an untrained pose model file, made
once per session for the pose tests."""

from __future__ import annotations

import pytest

pytest.importorskip("torch", reason="the pose estimator needs the 'vision' extra (torch)")
pytest.importorskip("safetensors", reason="the pose estimator needs safetensors")


@pytest.fixture(scope="session")
def pose_recording(tmp_path_factory):
    pytest.importorskip("pybullet", reason="foonkit synth needs the 'sim' extra (pybullet)")
    from foonkit.synth.generate import synthesize

    out = tmp_path_factory.mktemp("pose") / "side"
    synthesize(
        out,
        "side_table",
        seed=11,
        size=(160, 120),
        fps=2.0,
        duration_scale=0.4,
        min_action_frames=2,
    )
    return out


@pytest.fixture(scope="session")
def untrained_model(tmp_path_factory):
    """A small-config model with its initial weights, saved as a pose model file."""
    import torch
    from foonkit.recognizers.pose.config import get_config
    from foonkit.recognizers.pose.network import PoseNet
    from foonkit.recognizers.pose.objects import all_models
    from foonkit.recognizers.pose.weights import save_model

    torch.manual_seed(0)
    objects = list(all_models())
    model = PoseNet(get_config("small"), len(objects))
    path = tmp_path_factory.mktemp("model") / "pose.safetensors"
    save_model(model, path, objects, {"note": "untrained, for tests"})
    return path


@pytest.fixture(autouse=True, scope="session")
def one_torch_thread():
    """One intra-op thread, as foonkit's pose code uses on CPU: on a shared 2-core machine
    two threads of these small kernels spin against each other (a step 10-100x slower)."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
