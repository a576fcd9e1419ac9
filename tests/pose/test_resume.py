"""Resuming pose training from a checkpoint that is not one: a clear error, never a traceback."""

from __future__ import annotations

import pytest
import torch
from foonkit.recognizers.pose.config import get_config
from foonkit.recognizers.pose.network import PoseNet
from foonkit.recognizers.pose.train import _load_checkpoint, _save_checkpoint

from foonkit.errors import InputError

META = {
    "config": "densefusion",
    "seed": 0,
    "epochs": 2,
    "items": 4,
    "objects": ["leg"],
    "stride": 1,
}


def model_and_optimizer(config: str = "densefusion"):
    model = PoseNet(get_config(config), 1)
    return model, torch.optim.Adam(model.parameters(), lr=1e-3)


def saved_checkpoint(folder, model=None, optimizer=None):
    """A checkpoint of epoch 1 written by training's own writer, and its path."""
    if model is None:
        model, optimizer = model_and_optimizer()
    path = folder / "pose.ckpt.safetensors"
    _save_checkpoint(path, model, optimizer, 1, META)
    return path


def test_a_checkpoint_resumes_at_its_epoch(tmp_path):
    model, optimizer = model_and_optimizer()
    path = saved_checkpoint(tmp_path, model, optimizer)
    again, again_optimizer = model_and_optimizer()
    assert _load_checkpoint(path, again, again_optimizer, META) == 1
    for name, tensor in model.state_dict().items():
        assert torch.equal(tensor, again.state_dict()[name]), name


@pytest.mark.parametrize("content", [b"", b"garbage" * 3, b"\x08\x00\x00\x00\x00\x00\x00\x00{}"])
def test_a_corrupt_checkpoint_is_one_clear_error(tmp_path, content):
    path = tmp_path / "pose.ckpt.safetensors"
    path.write_bytes(content)
    with pytest.raises(InputError, match="cannot resume from the checkpoint"):
        _load_checkpoint(path, *model_and_optimizer(), META)


def test_a_truncated_checkpoint_is_one_clear_error(tmp_path):
    path = saved_checkpoint(tmp_path)
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with pytest.raises(InputError, match="cannot resume from the checkpoint"):
        _load_checkpoint(path, *model_and_optimizer(), META)


def test_a_checkpoint_of_other_settings_is_refused(tmp_path):
    path = saved_checkpoint(tmp_path)
    with pytest.raises(InputError, match="other settings"):
        _load_checkpoint(path, *model_and_optimizer(), {**META, "seed": 1})
