"""Training: ``foonkit train hfswin --data DIR --config NAME --epochs N -o model.safetensors``.

Phase 1 trains the backbone, the fusion modules, the segmentation head and the single-frame
action head on single frames (augmented: colour jitter, crops, flips), with AdamW, a linear
warm-up and a cosine schedule, a class-balanced action loss (inverse square-root class
frequency) and a pixel-weighted segmentation loss. Phase 2 computes every training frame's
feature once with the trained network and trains the temporal head on the feature sequences
(resampled to the model's fps, with random speed changes), which is what recognition does:
features per frame, the temporal head over a window of them. Phase 3 (configs with a
segmentation refiner) trains the refiner on the frozen network's masks (``refine.py``).

Runs on CPU or CUDA unchanged and under ``torchrun --nproc_per_node N`` (DDP; gloo on CPU,
NCCL on CUDA; each rank takes its share of every epoch; only rank 0 writes). A checkpoint
beside the output (``<out>.ckpt.safetensors``) is written after every epoch; ``--resume``
continues from it. Everything random is drawn from generators seeded by (seed, epoch, step,
rank), so a run, and a resumed run, give the same weights for the same seed.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np

from foonkit.errors import InputError
from foonkit.io.ikea_asm import ACTION_CLASSES

from .config import HFSwinConfig, get_config
from .data import FrameStore, augment, class_weights, dataset_recordings
from .schedule import lr_at
from .weights import read_weights, save_weights


def checkpoint_path(out: Path) -> Path:
    return out.with_name(out.stem + ".ckpt.safetensors")


class Distributed:
    """Rank and world size from torchrun's environment (a single process without it)."""

    def __init__(self, device: str) -> None:
        import torch
        import torch.distributed as dist

        self.world = int(os.environ.get("WORLD_SIZE", "1"))
        self.rank = int(os.environ.get("RANK", "0"))
        self.enabled = self.world > 1
        self.device = device
        if self.enabled and not dist.is_initialized():
            from datetime import timedelta

            backend = "nccl" if device.startswith("cuda") else "gloo"
            # the other ranks wait while rank 0 trains the temporal head: allow for it
            dist.init_process_group(backend, timeout=timedelta(hours=4))
        if self.enabled and device.startswith("cuda"):
            local = int(os.environ.get("LOCAL_RANK", "0"))
            torch.cuda.set_device(local)
            self.device = f"cuda:{local}"

    @property
    def main(self) -> bool:
        return self.rank == 0

    def barrier(self) -> None:
        if self.enabled:
            import torch.distributed as dist

            dist.barrier()

    def mean(self, value: float) -> float:
        if not self.enabled:
            return value
        import torch
        import torch.distributed as dist

        t = torch.tensor([value], dtype=torch.float64)
        dist.all_reduce(t)
        return float(t.item()) / self.world

    def close(self) -> None:
        if self.enabled:
            import torch.distributed as dist

            dist.destroy_process_group()


def _param_groups(model, weight_decay: float):
    decay, no_decay = [], []
    for name, p in model.named_parameters():
        if not p.requires_grad:
            continue
        if p.ndim < 2 or name.endswith("relative_position_bias_table"):
            no_decay.append(p)
        else:
            decay.append(p)
    return [
        {"params": decay, "weight_decay": weight_decay},
        {"params": no_decay, "weight_decay": 0.0},
    ]


def _freeze_unused(model) -> None:
    """Parameters phase 1 does not use get no gradient (DDP requires every trained one used)."""
    for module in (model.backbone.norm, model.backbone.head, model.temporal_head, model.seg_refine):
        if module is not None:
            module.requires_grad_(False)


def _optimizer_state(optimizer) -> dict:
    out = {}
    for gi, group in enumerate(optimizer.param_groups):
        for pi, p in enumerate(group["params"]):
            for key, value in optimizer.state.get(p, {}).items():
                out[f"opt.{gi}.{pi}.{key}"] = value.reshape(-1) if value.ndim == 0 else value
    return out


def _load_optimizer_state(optimizer, tensors: dict) -> None:
    for gi, group in enumerate(optimizer.param_groups):
        for pi, p in enumerate(group["params"]):
            state = {}
            for key in ("step", "exp_avg", "exp_avg_sq"):
                name = f"opt.{gi}.{pi}.{key}"
                if name in tensors:
                    v = tensors[name].to(p.device)
                    state[key] = v.reshape(()) if key == "step" else v
            if state:
                optimizer.state[p] = state


def epoch_items(store: FrameStore, stride: int, seed: int, epoch: int) -> list[tuple[int, int]]:
    """(recording, frame) pairs of one epoch in its shuffled order (every ``stride``-th frame,
    with a random offset per recording)."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, epoch, 17]))
    items = []
    for r, n in enumerate(store.lengths):
        offset = int(rng.integers(stride))
        items += [(r, f) for f in range(offset, n, stride)]
    order = rng.permutation(len(items))
    return [items[i] for i in order]


def train(
    data: Path,
    out: Path,
    *,
    config: str,
    epochs: int | None = None,
    seed: int = 0,
    resume: bool = False,
    device: str = "cpu",
    progress=None,
) -> dict:
    import torch
    import torch.nn.functional as F

    from .model import HFSwin

    cfg: HFSwinConfig = get_config(config)
    epochs = epochs or cfg.epochs
    if device.startswith("cuda") and not torch.cuda.is_available():
        raise InputError(f"--device {device}: CUDA is not available here (use --device cpu)")
    if device not in ("cpu",) and not device.startswith("cuda"):
        raise InputError(f"expected --device cpu or cuda[:N], found {device!r}")
    out = Path(out)
    if not out.parent.is_dir():
        raise InputError("the output folder does not exist", where=str(out))
    train_paths = dataset_recordings(data, "train")
    val_paths = dataset_recordings(data, "val")
    if not train_paths:
        raise InputError("the dataset's train split is empty", where=str(data))
    dist = Distributed(device)
    device = dist.device
    started = time.perf_counter()
    torch.manual_seed(seed)
    store = FrameStore(train_paths, cfg)
    model = HFSwin(cfg).to(device)
    _freeze_unused(model)
    optimizer = torch.optim.AdamW(_param_groups(model, cfg.weight_decay), lr=cfg.lr)
    first_epoch = 0
    resumed_seconds, resumed_frames = 0.0, 0  # phase 1 of the run a checkpoint continues
    ckpt = checkpoint_path(out)
    if resume:
        if not ckpt.is_file():
            raise InputError("--resume: no checkpoint to resume from", where=str(ckpt))
        _, tensors, meta = read_weights(ckpt, expect_config=cfg.name)
        state = json.loads(meta.get("checkpoint", "{}"))
        if state.get("epochs") != epochs or state.get("seed") != seed:
            raise InputError(
                f"--resume: the checkpoint is of a run with epochs {state.get('epochs')} and "
                f"seed {state.get('seed')}, this one has epochs {epochs} and seed {seed}",
                where=str(ckpt),
            )
        model.load_state_dict({k: v for k, v in tensors.items() if not k.startswith("opt.")})
        opt_tensors = read_optimizer_tensors(ckpt)
        _load_optimizer_state(optimizer, opt_tensors)
        first_epoch = int(state["epoch"])
        resumed_seconds = float(state.get("phase1_seconds", 0.0))
        resumed_frames = int(state.get("frames", 0))
    net = model
    if dist.enabled:
        from torch.nn.parallel import DistributedDataParallel

        net = DistributedDataParallel(model, device_ids=None if device == "cpu" else [device])

    # class balance, from the training labels (the whole split, read once)
    act_counts = np.zeros(len(ACTION_CLASSES))
    seg_counts = np.zeros(len(cfg.seg_classes))
    for r in range(len(store)):
        rec = store.recording(r)
        act_counts += np.bincount(rec.actions, minlength=len(ACTION_CLASSES))
        seg_counts += np.bincount(rec.seg[::4].ravel(), minlength=len(cfg.seg_classes))
    act_w = torch.tensor(class_weights(act_counts), dtype=torch.float32, device=device)
    seg_w = torch.tensor(class_weights(seg_counts), dtype=torch.float32, device=device)

    per_epoch = len(epoch_items(store, cfg.frame_stride, seed, 0))
    steps_per_epoch = max(1, per_epoch // (cfg.batch_size * dist.world))
    total = steps_per_epoch * epochs
    figures: dict = {}
    frames_done = 0
    phase1_started = time.perf_counter()
    for epoch in range(first_epoch, epochs):
        model.train()
        items = epoch_items(store, cfg.frame_stride, seed, epoch)
        for step in range(steps_per_epoch):
            global_step = epoch * steps_per_epoch + step
            lo = (step * dist.world + dist.rank) * cfg.batch_size
            batch = items[lo : lo + cfg.batch_size]
            gen = torch.Generator().manual_seed(seed * 1_000_003 + global_step * 101 + dist.rank)
            torch.manual_seed(seed * 7_919 + global_step * 31 + dist.rank)
            rgb, seg, act = store.batch(batch)
            images = torch.from_numpy(rgb).to(device).permute(0, 3, 1, 2).float() / 255.0
            masks = torch.from_numpy(seg).to(device).long()
            images, masks = augment(images, masks, gen)
            target = torch.from_numpy(act).to(device)
            for group in optimizer.param_groups:
                group["lr"] = lr_at(global_step, total, cfg.lr, cfg.warmup_fraction)
            seg_logits, _, act_logits = net(images)
            seg_loss = F.cross_entropy(seg_logits, masks, weight=seg_w)
            act_loss = F.cross_entropy(act_logits, target, weight=act_w)
            loss = cfg.seg_weight * seg_loss + act_loss
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            torch.nn.utils.clip_grad_norm_(model.parameters(), 5.0)
            optimizer.step()
            frames_done += len(batch) * dist.world
            rate = frames_done / max(1e-9, time.perf_counter() - phase1_started)
            figures = {
                "epoch": epoch + 1,
                "loss": float(loss.item()),
                "seg": float(seg_loss.item()),
                "action": float(act_loss.item()),
                "frames/s": rate,
            }
            if progress is not None and dist.main:
                progress(global_step + 1, total, figures)
        if dist.main:
            done = {
                "epoch": epoch + 1,
                "epochs": epochs,
                "seed": seed,
                "phase1_seconds": resumed_seconds + time.perf_counter() - phase1_started,
                "frames": resumed_frames + frames_done,
            }
            meta = {"checkpoint": json.dumps(done)}
            state = {**model.state_dict(), **_optimizer_state(optimizer)}
            save_checkpoint(ckpt, state, cfg, meta)
        dist.barrier()
    phase1_seconds = resumed_seconds + time.perf_counter() - phase1_started
    frames_done += resumed_frames

    summary: dict = {}
    if dist.main:
        domains: dict[str, set] = {}
        for r in range(len(store)):
            rec = store.recording(r)
            if rec.domain:
                domains.setdefault(rec.domain, set()).update(rec.parts_seen)
        from .temporal import train_temporal

        temporal = train_temporal(model, store, FrameStore(val_paths, cfg), cfg, seed, device)
        if model.seg_refine is not None:
            from .refine import RefineSet, train_refiner

            refine_set = RefineSet(train_paths, cfg, cfg.frame_stride)
            temporal.update(train_refiner(model, refine_set, cfg, seed, device, progress=progress))
        seconds = time.perf_counter() - started
        summary = {
            "config": cfg.name,
            "epochs": epochs,
            "seed": seed,
            "recordings": len(train_paths),
            "frames": int(sum(store.lengths)),
            "seconds": round(seconds, 1),
            "phase1_seconds": round(phase1_seconds, 1),
            "train_frames_per_s": round(frames_done / max(phase1_seconds, 1e-9), 2),
            "final_loss": round(figures.get("loss", float("nan")), 4),
            **temporal,
        }
        training = {
            **summary,
            "datasets": sorted({p.parent.name for p in train_paths}),
            "world_size": dist.world,
            "device": device,
        }
        save_weights(
            out,
            model.state_dict(),
            cfg,
            domains={k: sorted(v) for k, v in sorted(domains.items())},
            training=training,
        )
    dist.barrier()
    dist.close()
    return summary


def save_checkpoint(path: Path, state: dict, cfg: HFSwinConfig, meta: dict) -> None:
    """Model and optimizer tensors in one safetensors file (the model part loads as weights)."""
    model_keys = {k for k in state if not k.startswith("opt.")}
    save_weights(path, {k: state[k] for k in model_keys}, cfg, extra=meta)
    from safetensors.torch import save_file

    from foonkit.io.atomic import atomic_path

    opt = {
        k: v.detach().cpu().contiguous().clone() for k, v in state.items() if k not in model_keys
    }
    with atomic_path(optimizer_path(path)) as tmp:
        save_file(opt, str(tmp), metadata={"format": "foonkit.hfswin.optimizer/1"})


def optimizer_path(ckpt: Path) -> Path:
    return ckpt.with_name(ckpt.name.replace(".ckpt.safetensors", ".opt.safetensors"))


def read_optimizer_tensors(ckpt: Path) -> dict:
    from safetensors import safe_open

    path = optimizer_path(ckpt)
    try:
        with safe_open(str(path), framework="pt") as f:
            return {k: f.get_tensor(k) for k in f.keys()}
    except Exception as exc:
        raise InputError(
            f"--resume: cannot read the optimizer state: {exc}", where=str(path)
        ) from None
