"""Fine-tuning a trained model's segmentation on another camera's labelled frames."""

from __future__ import annotations

import json

import pytest
from foonkit.recognizers.hfswin.finetune import finetune_segmentation, segmentation_scores
from foonkit.recognizers.hfswin.weights import load_model, read_weights

from foonkit.errors import InputError


def test_finetuning_improves_the_masks_of_the_frames_it_learns_on(
    tiny_dataset, tiny_weights, tmp_path
):
    out = tmp_path / "cell.safetensors"
    before = segmentation_scores(tiny_weights, tiny_dataset, "train")
    summary = finetune_segmentation(
        tiny_dataset, tiny_weights, out, steps=40, batch_size=4, lr=3e-3, note="test"
    )
    after = segmentation_scores(out, tiny_dataset, "train")
    assert summary["steps"] == 40 and summary["segmentation_only"]
    assert after["miou"] > before["miou"] + 0.02, (before, after)
    model, meta = load_model(out)
    assert model.config.input_size == (64, 48)
    training = json.loads(meta["training"])
    assert training["finetuned_from"] == tiny_weights.name and training["note"] == "test"
    # the action heads are the base model's, untouched
    _, base, _ = read_weights(tiny_weights)
    _, tuned, _ = read_weights(out)
    for key in base:
        if key.startswith(("frame_head.", "frame_feature.", "temporal_head.")):
            assert (base[key].half() == tuned[key].half()).all(), key
    assert any(
        not (base[k].float() == tuned[k].float()).all() for k in base if k.startswith("seg_head.")
    )


def test_finetuning_at_a_larger_input_size(tiny_dataset, tiny_weights, tmp_path):
    out = tmp_path / "big.safetensors"
    finetune_segmentation(tiny_dataset, tiny_weights, out, steps=2, input_size=(96, 64))
    model, _ = load_model(out)
    assert model.config.input_size == (96, 64) and model.config.name == "tiny-96x64"
    scores = segmentation_scores(out, tiny_dataset, "val")
    assert set(scores["iou"]) >= {"background", "table_top", "leg"}
    assert 0.0 <= scores["miou"] <= 1.0


def test_finetuning_stops_at_its_cpu_budget(tiny_dataset, tiny_weights, tmp_path):
    summary = finetune_segmentation(
        tiny_dataset, tiny_weights, tmp_path / "m.safetensors", steps=10_000, max_cpu_seconds=0.0
    )
    assert summary["steps"] == 0


def test_finetuning_failures(tiny_dataset, tiny_weights, tmp_path):
    with pytest.raises(InputError, match="at least one step"):
        finetune_segmentation(tiny_dataset, tiny_weights, tmp_path / "m.safetensors", steps=0)
    with pytest.raises(InputError, match="output folder does not exist"):
        finetune_segmentation(
            tiny_dataset, tiny_weights, tmp_path / "no" / "m.safetensors", steps=1
        )
    with pytest.raises(InputError, match="no such weights file"):
        finetune_segmentation(tiny_dataset, tmp_path / "none.safetensors", tmp_path / "m", steps=1)
    with pytest.raises(InputError, match="splits.json"):
        finetune_segmentation(tmp_path, tiny_weights, tmp_path / "m.safetensors", steps=1)
