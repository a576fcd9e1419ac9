"""Training: learning on a handful of frames, save/load, resume, determinism, torchrun DDP."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
import torch.nn.functional as F
from foonkit.recognizers.hfswin.config import get_config
from foonkit.recognizers.hfswin.data import FrameStore, class_weights, dataset_recordings
from foonkit.recognizers.hfswin.model import HFSwin
from foonkit.recognizers.hfswin.schedule import lr_at
from foonkit.recognizers.hfswin.train import checkpoint_path, train
from foonkit.recognizers.hfswin.weights import load_model, read_weights, save_weights

REPO = Path(__file__).resolve().parents[3]


def test_small_model_overfits_a_handful_of_frames(tiny_dataset):
    torch.manual_seed(0)
    cfg = get_config("tiny")
    store = FrameStore(dataset_recordings(tiny_dataset, "train"), cfg)
    rec = store.recording(0)
    pick = np.linspace(0, len(rec.actions) - 1, 6).astype(int)
    images = torch.from_numpy(rec.rgb[pick]).permute(0, 3, 1, 2).float() / 255
    masks = torch.from_numpy(rec.seg[pick]).long()
    labels = torch.from_numpy(rec.actions[pick])
    model = HFSwin(cfg)
    opt = torch.optim.AdamW(model.parameters(), lr=3e-3)

    def loss_now():
        seg, _, act = model(images)
        return F.cross_entropy(seg, masks) + F.cross_entropy(act, labels)

    first = float(loss_now().detach())
    for _ in range(60):
        loss = loss_now()
        opt.zero_grad()
        loss.backward()
        opt.step()
    last = float(loss_now().detach())
    assert last < first / 5, (first, last)
    model.eval()
    with torch.no_grad():
        seg, _, act = model(images)
    assert (act.argmax(1) == labels).float().mean() == 1.0
    assert (seg.argmax(1) == masks).float().mean() > 0.9


def test_save_load_gives_identical_outputs(tmp_path):
    torch.manual_seed(3)
    cfg = get_config("tiny")
    model = HFSwin(cfg).eval()
    path = tmp_path / "m.safetensors"
    save_weights(path, model.state_dict(), cfg, domains={"d": ["leg"]}, training={"x": 1})
    loaded, meta = load_model(path)
    x = torch.rand(2, 3, 48, 64)
    with torch.no_grad():
        for a, b in zip(model(x), loaded(x), strict=True):
            assert torch.equal(a, b)
    config, _, _ = read_weights(path)
    assert config == cfg
    assert meta["format"] == "foonkit.hfswin/1"


def test_schedule_and_class_weights():
    lrs = [lr_at(s, 100, 1.0, 0.1) for s in range(100)]
    assert lrs[0] == pytest.approx(0.1) and lrs[9] == pytest.approx(1.0)
    assert lrs[-1] < 0.01 and all(a >= b for a, b in zip(lrs[9:], lrs[10:], strict=False))
    w = class_weights(np.array([100, 25, 0, 4]))
    assert w[2] == 0 and w[3] > w[1] > w[0]
    assert np.mean(w[[0, 1, 3]]) == pytest.approx(1.0)


def test_train_is_deterministic_and_resumes(tiny_dataset, tmp_path):
    a = tmp_path / "a.safetensors"
    train(tiny_dataset, a, config="tiny", epochs=2, seed=7)
    b = tmp_path / "b.safetensors"

    class Stop(Exception):
        pass

    def stop_in_epoch_two(step, total, figures):
        if figures["epoch"] == 2:
            raise Stop

    with pytest.raises(Stop):
        train(tiny_dataset, b, config="tiny", epochs=2, seed=7, progress=stop_in_epoch_two)
    assert not b.exists() and checkpoint_path(b).exists()
    summary = train(tiny_dataset, b, config="tiny", epochs=2, seed=7, resume=True)
    assert summary["epochs"] == 2
    _, ta, _ = read_weights(a)
    _, tb, _ = read_weights(b)
    for key in ta:
        assert torch.equal(ta[key], tb[key]), key
    meta = read_weights(a)[2]
    assert "ikea_lack_side_table" in meta["domains"]


def test_resume_refuses_another_run(tiny_dataset, tmp_path, cli):
    out = tmp_path / "m.safetensors"
    train(tiny_dataset, out, config="tiny", epochs=1, seed=1)
    r = cli(
        "train",
        "hfswin",
        "--data",
        tiny_dataset,
        "--config",
        "tiny",
        "--epochs",
        "2",
        "--seed",
        "1",
        "--resume",
        "-o",
        out,
    )
    assert r.code == 2 and "epochs 1" in r.err and "Traceback" not in r.err
    r = cli(
        "train",
        "hfswin",
        "--data",
        tiny_dataset,
        "--config",
        "small",
        "--epochs",
        "1",
        "--seed",
        "1",
        "--resume",
        "-o",
        out,
    )
    assert r.code == 2 and "config 'tiny'" in r.err


def test_train_cli_progress_and_summary(tiny_dataset, tmp_path, cli):
    out = tmp_path / "cli.safetensors"
    r = cli(
        "train", "hfswin", "--data", tiny_dataset, "--config", "tiny", "--epochs", "1", "-o", out
    )
    assert r.code == 0, r
    assert out.is_file() and "frames" in r.out
    r = cli(
        "train", "hfswin", "--data", tmp_path, "--config", "tiny", "-o", tmp_path / "x.safetensors"
    )
    assert r.code == 2 and "splits.json" in r.err
    assert not (tmp_path / "x.safetensors").exists()


def test_torchrun_two_gloo_processes(tiny_dataset, tmp_path):
    torchrun = Path(sys.executable).with_name("torchrun")
    if not torchrun.exists():
        pytest.skip("torchrun is not installed beside this Python")
    out = tmp_path / "ddp.safetensors"
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    cmd = [
        str(torchrun),
        "--standalone",
        "--nproc_per_node",
        "2",
        "-m",
        "foonkit",
        "train",
        "hfswin",
        "--data",
        str(tiny_dataset),
        "--config",
        "tiny",
        "--epochs",
        "1",
        "-o",
        str(out),
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    config, _, meta = read_weights(out)
    assert config.name == "tiny"
    import json

    assert json.loads(meta["training"])["world_size"] == 2
    # only rank 0 wrote: one model, one checkpoint pair, nothing else
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "ddp.ckpt.safetensors",
        "ddp.opt.safetensors",
        "ddp.safetensors",
    ]
