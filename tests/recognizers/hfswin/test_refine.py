"""The segmentation refiner: its start, what it learns, save/load, and training the heads
of a trained model again."""

from __future__ import annotations

import numpy as np
import pytest
import torch
import torch.nn.functional as F
from foonkit.recognizers.hfswin.config import get_config
from foonkit.recognizers.hfswin.heads import main as heads_main
from foonkit.recognizers.hfswin.heads import phase1_differences, retrain_heads
from foonkit.recognizers.hfswin.model import HFSwin, normalise
from foonkit.recognizers.hfswin.refine import train_refiner
from foonkit.recognizers.hfswin.weights import load_model, read_weights, save_weights

from foonkit.errors import InputError


def _maps(model, x):
    return model.stage_maps(normalise(x))


def test_an_untrained_refiner_gives_the_heads_own_masks():
    torch.manual_seed(0)
    cfg = get_config("tiny").replace(refine_scale=2)
    assert cfg.refine_size == (128, 96)
    model = HFSwin(cfg).eval()
    x = torch.rand(2, 3, 48, 64)
    fine = F.interpolate(x, size=(96, 128), mode="bilinear", align_corners=False)
    with torch.no_grad():
        maps = _maps(model, x)
        head = model.segment(maps, x.shape[-2:])
        refined = model.segment(maps, x.shape[-2:], fine)
    assert head.shape == (2, 4, 48, 64) and refined.shape == (2, 4, 96, 128)
    up = F.interpolate(head, size=(96, 128), mode="bilinear", align_corners=False)
    assert torch.equal(refined, up)
    assert get_config("t").refine_size is None  # the paper's network has no refiner


class _Frames:
    """What :class:`RefineSet` holds, made by hand: a square of one colour on grey."""

    def __init__(self, n: int, rng) -> None:
        self.frames = np.full((n, 48, 64, 3), 120, np.uint8)
        self.truth = np.zeros((n, 48, 64), np.uint8)
        for i in range(n):
            y, x = rng.integers(4, 30), rng.integers(4, 44)
            h, w = rng.integers(6, 14, size=2)
            self.frames[i, y : y + h, x : x + w] = (200, 60, 40)
            self.truth[i, y : y + h, x : x + w] = 2
        self.inputs = self.frames

    def __len__(self) -> int:
        return len(self.frames)


def _iou(model, data, cls: int) -> float:
    x = torch.from_numpy(data.inputs).permute(0, 3, 1, 2).float() / 255
    with torch.no_grad():
        pred = model.segment(_maps(model, x), x.shape[-2:], x).argmax(1).numpy()
    a, b = pred == cls, data.truth == cls
    return float((a & b).sum() / max(1, (a | b).sum()))


def test_the_refiner_learns_where_the_parts_are_from_the_frame():
    torch.manual_seed(0)
    cfg = get_config("tiny")
    model = HFSwin(cfg)  # an untrained network: its masks say nothing
    data = _Frames(16, np.random.default_rng(0))
    before = _iou(model, data, 2)
    summary = train_refiner(model, data, cfg, 0, "cpu", epochs=120)
    after = _iou(model, data, 2)
    assert summary["refine_frames"] == 16 and summary["refine_epochs"] == 120
    assert before < 0.3 and after > 0.9, (before, after)


def test_save_load_keeps_the_refined_masks(tmp_path):
    torch.manual_seed(1)
    cfg = get_config("tiny")
    model = HFSwin(cfg).eval()
    torch.nn.init.normal_(model.seg_refine.out.weight)
    path = tmp_path / "m.safetensors"
    save_weights(path, model.state_dict(), cfg)
    loaded, _ = load_model(path)
    x = torch.rand(1, 3, 48, 64)
    with torch.no_grad():
        a = model.segment(_maps(model, x), x.shape[-2:], x)
        b = loaded.segment(_maps(loaded, x), x.shape[-2:], x)
    assert torch.equal(a, b)
    # a file of the config without the refiner does not load as one with it
    plain = cfg.replace(refine_dim=0)
    save_weights(path, HFSwin(plain).state_dict(), cfg)
    with pytest.raises(InputError, match="seg_refine"):
        read_weights(path)


def test_training_the_heads_again_keeps_phase_one(tiny_dataset, tiny_weights, tmp_path):
    out = tmp_path / "heads.safetensors"
    summary = retrain_heads(tiny_weights, tiny_dataset, out, config="tiny", seed=5)
    assert summary["heads_from"] == tiny_weights.name and "refine_loss" in summary
    _, before, _ = read_weights(tiny_weights)
    _, after, _ = read_weights(out)
    assert before.keys() == after.keys()
    heads = ("temporal_head.", "seg_refine.")
    for key in before:
        if not key.startswith(heads):
            assert torch.equal(before[key], after[key]), key
    assert any(not torch.equal(before[k], after[k]) for k in before if k.startswith(heads))


def test_training_the_heads_refuses_another_network(tiny_dataset, tiny_weights, tmp_path, capsys):
    assert phase1_differences(get_config("small"), get_config("small-plain")) == ["fusion"]
    assert phase1_differences(get_config("small"), get_config("small").replace(refine_dim=0)) == []
    out = tmp_path / "x.safetensors"
    with pytest.raises(InputError, match="differs from the model's .* in more than its heads"):
        retrain_heads(tiny_weights, tiny_dataset, out, config="small")
    assert not out.exists()
    code = heads_main(
        [str(tiny_weights), "--data", str(tiny_dataset), "--config", "small", "-o", str(out)]
    )
    assert code == 2 and "embed_dim" in capsys.readouterr().err
    assert not out.exists()


def test_training_the_heads_refuses_a_malformed_training_summary(
    tiny_dataset, tiny_weights, tmp_path
):
    from safetensors import safe_open
    from safetensors.torch import save_file

    with safe_open(str(tiny_weights), framework="pt") as f:
        tensors = {k: f.get_tensor(k) for k in f.keys()}
        metadata = {**f.metadata(), "training": "[1, 2]"}
    bad = tmp_path / "bad.safetensors"
    save_file(tensors, str(bad), metadata=metadata)
    out = tmp_path / "x.safetensors"
    with pytest.raises(InputError, match="'training' is not a JSON object"):
        retrain_heads(bad, tiny_dataset, out, config="tiny")
    assert not out.exists()
