"""Phase 3 of training: the segmentation refiner on the frozen network's coarse logits.

The network's part masks come from its input size (128 x 96 for ``small``), in 4 x 4 blocks
of it (the head's last Patch Expanding). The refiner (:class:`~.model.SegmentationRefiner`)
sees those logits upsampled to ``refine_scale`` x the input size beside the frame at that
size and learns to move the outlines onto the parts' edges. It is trained after the rest,
with everything else frozen: each training frame's coarse logits are computed once, then
the refiner alone is trained on them (flips and colour jitter on the frame; the coarse logits
are flipped with it), so phase 1 and 2 are unchanged by it.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from foonkit.io.recording import Recording

from .data import check_frame_size, class_lut, resize_mask, resize_rgb

#: the refiner's peak learning rate (AdamW, warm-up then cosine)
LR = 2e-3


class RefineSet:
    """Every ``stride``-th frame of the recordings: the frame at the model's input size and at
    the refiner's size, and the true part classes at the refiner's size."""

    def __init__(self, paths: list[Path], config, stride: int) -> None:
        lut = class_lut(config.parts)
        small, fine = tuple(config.input_size), tuple(config.refine_size)
        inputs, frames, truth = [], [], []
        for path in paths:
            rec = Recording(path)
            first = None
            for i in range(0, len(rec), stride):
                rgb = rec.rgb(i)
                first = first or (rgb.shape[1], rgb.shape[0])
                check_frame_size(rgb, first, i, str(path))
                inputs.append(resize_rgb(rgb, small))
                frames.append(resize_rgb(rgb, fine))
                truth.append(resize_mask(lut[rec.mask(i)], fine))
        self.inputs = np.stack(inputs) if inputs else np.zeros((0, small[1], small[0], 3), np.uint8)
        self.frames = np.stack(frames) if frames else np.zeros((0, fine[1], fine[0], 3), np.uint8)
        self.truth = np.stack(truth) if truth else np.zeros((0, fine[1], fine[0]), np.uint8)

    def __len__(self) -> int:
        return len(self.frames)


def coarse_logits(model, inputs: np.ndarray, device: str, batch: int = 32):
    """(N, K, h, w) float16 logits of the segmentation head at the input size."""
    import torch

    from .infer import as_batch
    from .model import normalise

    out = []
    model.eval()
    with torch.no_grad():
        for lo in range(0, len(inputs), batch):
            x = as_batch(list(inputs[lo : lo + batch]), device)
            out.append(model.segment(model.stage_maps(normalise(x)), x.shape[-2:]).half().cpu())
    return torch.cat(out)


def jitter(frames, generator):
    """Brightness, contrast and per-channel gain on (B, 3, H, W) frames in [0, 1]."""
    import torch

    B = frames.shape[0]

    def u(lo, hi, *shape):
        return lo + (hi - lo) * torch.rand(*shape, generator=generator).to(frames.device)

    mean = frames.mean(dim=(1, 2, 3), keepdim=True)
    frames = mean + (frames - mean) * u(0.8, 1.2, B, 1, 1, 1)
    frames = frames * u(0.8, 1.2, B, 1, 1, 1) * u(0.93, 1.07, B, 3, 1, 1)
    return frames.clamp(0.0, 1.0)


def train_refiner(
    model, train: RefineSet, cfg, seed: int, device: str, *, epochs=None, progress=None
) -> dict:
    """Train ``model.seg_refine`` on ``train``; figures for the training summary."""
    import torch
    import torch.nn.functional as F

    from .infer import as_batch
    from .model import normalise
    from .schedule import lr_at

    refiner = model.seg_refine
    epochs = cfg.refine_epochs if epochs is None else epochs
    started = time.perf_counter()
    coarse = coarse_logits(model, train.inputs, device)
    refiner.requires_grad_(True)
    refiner.train()
    opt = torch.optim.AdamW(refiner.parameters(), lr=LR, weight_decay=0.01)
    batch = 8
    steps_per_epoch = max(1, len(train) // batch)
    total = steps_per_epoch * epochs
    gen = torch.Generator().manual_seed(seed * 7_177 + 313)
    loss = torch.zeros(())
    for epoch in range(epochs):
        order = torch.randperm(len(train), generator=gen)
        for step in range(steps_per_epoch):
            idx = order[step * batch : (step + 1) * batch].numpy()
            fine = jitter(as_batch(train.frames[idx], device), gen)
            target = torch.from_numpy(train.truth[idx]).to(device).long()
            logits = coarse[idx].to(device).float()
            flip = torch.rand(len(idx), generator=gen) < 0.5
            if flip.any():
                f = flip.to(device)
                fine[f] = fine[f].flip(-1)
                target[f] = target[f].flip(-1)
                logits[f] = logits[f].flip(-1)
            for group in opt.param_groups:
                group["lr"] = lr_at(epoch * steps_per_epoch + step, total, LR, 0.05)
            up = F.interpolate(logits, size=fine.shape[-2:], mode="bilinear", align_corners=False)
            loss = F.cross_entropy(refiner(up, normalise(fine)), target)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            if progress is not None:
                progress(epoch * steps_per_epoch + step + 1, total, {"refine": float(loss.item())})
    refiner.eval()
    return {
        "refine_frames": len(train),
        "refine_epochs": epochs,
        "refine_loss": round(float(loss.item()), 4),
        "refine_seconds": round(time.perf_counter() - started, 1),
    }
