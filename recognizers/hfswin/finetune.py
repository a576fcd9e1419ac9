"""Fine-tuning the segmentation of a trained model on frames of one camera's view.

A bundled model learned part masks on ``foonkit synth`` renders from the demonstration
camera. Another camera sees the parts otherwise (the robot's setup camera: another colour
of wood, no floor, the robot in view); :func:`finetune_segmentation` starts from the
model's weights and trains the backbone, the fusion modules and the segmentation head on
that camera's labelled frames (recordings with ``masks/``; no action labels needed) for a
bounded number of steps or CPU time, optionally at a larger input size (thin parts a few
pixels wide at 128 x 96 get wider). The action heads are not trained: the result is a
separate model for that camera's masks, its metadata saying so; its action scores are
those of the frozen heads on a changed backbone and mean nothing.

:func:`segmentation_scores` measures a model's masks on labelled recordings (per-class IoU
at the recordings' resolution, the way recognition produces masks).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from foonkit.errors import InputError
from foonkit.io.dataset import dataset_recordings
from foonkit.io.recording import Recording

from .data import augment, class_lut, class_weights, resize_mask, resize_rgb
from .infer import domains_of, network_inputs
from .schedule import lr_at
from .weights import load_model, read_weights, save_weights, training_summary


def load_frames(paths: list[Path], size: tuple[int, int], parts) -> tuple[np.ndarray, np.ndarray]:
    """(rgb (N, h, w, 3) uint8, seg (N, h, w) uint8) of every frame of ``paths`` at ``size``."""
    lut = class_lut(parts)
    rgb, seg = [], []
    for path in paths:
        rec = Recording(path)
        if not rec.has_masks:
            raise InputError("fine-tuning needs masks/ in every recording", where=str(path))
        for i in range(len(rec)):
            rgb.append(resize_rgb(rec.rgb(i), size))
            seg.append(resize_mask(lut[rec.mask(i)], size))
    if not rgb:
        raise InputError("the recordings have no frames", where=str(paths[0] if paths else ""))
    return np.stack(rgb), np.stack(seg)


def finetune_segmentation(
    data: Path,
    weights: Path,
    out: Path,
    *,
    steps: int,
    max_cpu_seconds: float | None = None,
    input_size: tuple[int, int] | None = None,
    batch_size: int = 8,
    lr: float = 3e-4,
    seed: int = 0,
    threads: int = 1,
    note: str = "",
    progress=None,
) -> dict:
    """Fine-tune ``weights``' segmentation on the train split of ``data`` and write ``out``;
    stops after ``steps`` or ``max_cpu_seconds`` of this process's CPU time, whichever comes
    first (the learning rate's cosine runs over ``steps``). Returns a summary."""
    import torch
    import torch.nn.functional as F

    from .model import HFSwin

    out = Path(out)
    if not out.parent.is_dir():
        raise InputError("the output folder does not exist", where=str(out))
    if steps < 1:
        raise InputError(f"expected at least one step, found {steps}")
    cfg, tensors, metadata = read_weights(Path(weights))
    # read before the run, not after it: a malformed value fails now, in one line
    domains, training = domains_of(metadata), training_summary(metadata, Path(weights))
    if input_size is not None:
        cfg = cfg.replace(name=f"{cfg.name}-{input_size[0]}x{input_size[1]}", input_size=input_size)
    train_paths = dataset_recordings(data, "train")
    if not train_paths:
        raise InputError("the dataset's train split is empty", where=str(data))
    torch.set_num_threads(threads)
    torch.manual_seed(seed)
    rgb, seg = load_frames(train_paths, tuple(cfg.input_size), cfg.parts)
    model = HFSwin(cfg)
    model.load_state_dict(tensors, strict=True)
    for module in (model.backbone.norm, model.backbone.head, model.frame_feature):
        module.requires_grad_(False)
    model.frame_head.requires_grad_(False)
    for head in (model.temporal_head, model.seg_refine):
        if head is not None:
            head.requires_grad_(False)
    trained = [p for p in model.parameters() if p.requires_grad]
    decay = [p for p in trained if p.ndim >= 2]
    no_decay = [p for p in trained if p.ndim < 2]
    optimizer = torch.optim.AdamW(
        [
            {"params": decay, "weight_decay": cfg.weight_decay},
            {"params": no_decay, "weight_decay": 0.0},
        ],
        lr=lr,
    )
    counts = np.bincount(seg[:, ::4, ::4].ravel(), minlength=len(cfg.seg_classes))
    seg_w = torch.tensor(class_weights(counts), dtype=torch.float32)
    rng = np.random.default_rng(seed)
    started, wall = time.process_time(), time.perf_counter()
    model.train()
    losses: list[float] = []
    done = 0
    order = rng.permutation(len(rgb))
    cursor = 0
    for step in range(steps):
        if max_cpu_seconds is not None and time.process_time() - started > max_cpu_seconds:
            break
        if cursor + batch_size > len(order):
            order, cursor = rng.permutation(len(rgb)), 0
        batch = order[cursor : cursor + batch_size]
        cursor += batch_size
        gen = torch.Generator().manual_seed(seed * 1_000_003 + step)
        images = torch.from_numpy(rgb[batch]).permute(0, 3, 1, 2).float() / 255.0
        masks = torch.from_numpy(seg[batch]).long()
        images, masks = augment(images, masks, gen)
        for group in optimizer.param_groups:
            group["lr"] = lr_at(step, steps, lr, 0.05)
        logits, _, _ = model(images)
        loss = F.cross_entropy(logits, masks, weight=seg_w)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(trained, 5.0)
        optimizer.step()
        losses.append(float(loss.item()))
        done = step + 1
        if progress is not None:
            progress(done, steps, {"loss": float(np.mean(losses[-20:]))})
    cpu = time.process_time() - started
    summary = {
        "finetuned_from": Path(weights).name,
        "base_training": training,
        "segmentation_only": True,
        "note": note,
        "data": sorted({p.parent.name for p in train_paths}),
        "recordings": len(train_paths),
        "frames": len(rgb),
        "input_size": list(cfg.input_size),
        "steps": done,
        "planned_steps": steps,
        "batch_size": batch_size,
        "lr": lr,
        "seed": seed,
        "cpu_seconds": round(cpu, 1),
        "seconds": round(time.perf_counter() - wall, 1),
        "final_loss": round(float(np.mean(losses[-20:])), 4) if losses else math.nan,
    }
    state = {
        k: v.to(torch.float16) if v.is_floating_point() else v
        for k, v in model.state_dict().items()
    }
    save_weights(
        out,
        state,
        cfg,
        domains=domains,
        training=summary,
    )
    return summary


def segmentation_scores(weights: Path, data: Path, split: str = "val", threads: int = 1) -> dict:
    """Per-class IoU of ``weights``' masks on the recordings of ``split``, and their mean
    over background and the part classes the frames show: the network at its input size,
    logits resized to each frame's resolution, the class of highest probability per pixel
    (as recognition)."""
    import torch
    import torch.nn.functional as F

    from .model import normalise

    torch.set_num_threads(threads)
    model, _ = load_model(Path(weights))
    cfg = model.config
    lut = class_lut(cfg.parts)
    classes = list(cfg.seg_classes)
    inter = np.zeros(len(classes))
    union = np.zeros(len(classes))
    truth_pixels = np.zeros(len(classes))
    frames = 0
    with torch.no_grad():
        for path in dataset_recordings(data, split):
            rec = Recording(path)
            for i in range(len(rec)):
                frame = rec.rgb(i)
                truth = lut[rec.mask(i)]
                x, fine = network_inputs(model, [frame], "cpu")
                maps = model.stage_maps(normalise(x))
                logits = model.segment(maps, x.shape[-2:], fine)
                logits = F.interpolate(
                    logits, size=truth.shape, mode="bilinear", align_corners=False
                )
                pred = logits.argmax(1)[0].numpy()
                for k in range(len(classes)):
                    a, b = pred == k, truth == k
                    inter[k] += np.logical_and(a, b).sum()
                    union[k] += np.logical_or(a, b).sum()
                    truth_pixels[k] += b.sum()
                frames += 1
    present = truth_pixels > 0  # classes the frames show (a class never shown is left out)
    iou = {c: float(inter[k] / union[k]) for k, c in enumerate(classes) if present[k]}
    return {"frames": frames, "iou": iou, "miou": float(np.mean(list(iou.values())))}
