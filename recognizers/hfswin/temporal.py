"""The temporal head's side of things: frame features once per frame, resampling in time,
and phase 2 of training (the temporal head on the frozen network's feature sequences).

The head works at the model's fps (``config.fps``). A recording at another rate (or one
recognized with ``--fps``) has its feature sequence resampled to that rate by linear
interpolation, and the head's scores are interpolated back to the recording's frames.
"""

from __future__ import annotations

import numpy as np

from .config import HFSwinConfig


def resample_positions(n: int, fps_src: float, fps_dst: float, speed: float = 1.0) -> np.ndarray:
    """Positions (in source frames) of a sequence of ``n`` frames at ``fps_src`` sampled at
    ``fps_dst`` (``speed`` > 1 plays it faster)."""
    step = fps_src / fps_dst * speed
    count = max(1, int(np.floor((n - 1) / step)) + 1)
    return np.arange(count) * step


def interpolate_rows(x, positions: np.ndarray):
    """Rows of ``x`` (T, F) at fractional ``positions`` (linear interpolation)."""
    import torch

    pos = torch.as_tensor(positions, dtype=x.dtype, device=x.device).clamp(0, x.shape[0] - 1)
    lo = pos.floor().long()
    hi = (lo + 1).clamp(max=x.shape[0] - 1)
    w = (pos - lo.to(pos.dtype))[:, None]
    return x[lo] * (1 - w) + x[hi] * w


def temporal_scores(model, features, times: np.ndarray):
    """(T, A) action logits at the frames of ``features`` (T, F) taken at ``times`` seconds:
    resampled to the model's fps, through the temporal head, back to ``times``."""
    import torch

    cfg = model.config
    if model.temporal_head is None:
        return model.frame_head(features)
    t0, t1 = float(times[0]), float(times[-1])
    grid_times = np.arange(0.0, t1 - t0 + 1e-9, 1.0 / cfg.fps) + t0
    if len(grid_times) < 2:
        grid_times = np.array([t0, t0 + 1.0 / cfg.fps])
    # positions of the grid in the (possibly irregular) sampled frames, and back
    src_pos = np.interp(grid_times, times, np.arange(len(times)))
    grid = interpolate_rows(features, src_pos)
    with torch.no_grad():
        logits = model.temporal_head(grid[None])[0]
    back = np.interp(times, grid_times, np.arange(len(grid_times)))
    return interpolate_rows(logits, back)


def extract_features(model, rgb: np.ndarray, device: str, batch: int = 32):
    """(N, F) frame features and (N, A) single-frame logits of uint8 frames (N, h, w, 3)."""
    import torch

    from .model import normalise

    feats, logits = [], []
    model.eval()
    with torch.no_grad():
        for i in range(0, len(rgb), batch):
            x = torch.from_numpy(rgb[i : i + batch]).to(device).permute(0, 3, 1, 2).float() / 255
            maps = model.stage_maps(normalise(x))
            f = model.features_from(maps[-1])
            feats.append(f)
            logits.append(model.frame_head(f))
    return torch.cat(feats), torch.cat(logits)


def train_temporal(model, store, val_store, cfg: HFSwinConfig, seed: int, device: str) -> dict:
    """Phase 2: train the temporal head on frame features; figures for the summary."""
    import torch
    import torch.nn.functional as F

    from foonkit.io.ikea_asm import ACTION_CLASSES

    from .data import class_weights

    def features_of(s):
        """Per recording: features, single-frame logits, labels and the rate they are at
        (every n-th frame when the recording's rate is a multiple of the model's)."""
        out = []
        for r in range(len(s)):
            rec = s.recording(r)
            step = max(1, int(rec.fps // cfg.fps))
            f, lg = extract_features(model, rec.rgb[::step], device)
            labels = torch.from_numpy(rec.actions[::step]).to(device)
            out.append((f, lg, labels, rec.fps / step))
        return out

    train_seqs = features_of(store)
    val_seqs = features_of(val_store) if len(val_store) else []
    result = {}
    if val_seqs:
        correct = sum(int((lg.argmax(1) == y).sum()) for _, lg, y, _ in val_seqs)
        result["val_frame_top1"] = round(100 * correct / sum(len(y) for *_, y, _ in val_seqs), 2)
    if model.temporal_head is None:
        return result
    head = model.temporal_head
    head.requires_grad_(True)
    counts = np.zeros(len(ACTION_CLASSES))
    for _, _, y, _ in train_seqs:
        counts += np.bincount(y.cpu().numpy(), minlength=len(ACTION_CLASSES))
    weight = torch.tensor(class_weights(counts), dtype=torch.float32, device=device)
    opt = torch.optim.AdamW(head.parameters(), lr=cfg.temporal_lr, weight_decay=0.01)
    rng = np.random.default_rng(np.random.SeedSequence([seed, 4242]))
    torch.manual_seed(seed + 4242)
    crop, batch = max(64, 2 * cfg.temporal_window), 8  # a crop holds the window twice
    iters = max(1, cfg.temporal_epochs * len(train_seqs) // batch)
    head.train()
    for it in range(iters):
        xs, ys = [], []
        for _ in range(batch):
            f, _, y, fps = train_seqs[int(rng.integers(len(train_seqs)))]
            pos = resample_positions(len(f), fps, cfg.fps, float(rng.uniform(0.8, 1.25)))
            if len(pos) > crop:
                start = int(rng.integers(len(pos) - crop + 1))
                pos = pos[start : start + crop]
            else:
                pos = np.concatenate([pos, np.full(crop - len(pos), pos[-1])])
            x = interpolate_rows(f, pos)
            x = x + 0.1 * x.std() * torch.randn_like(x)
            xs.append(x)
            ys.append(y[torch.as_tensor(np.round(pos).astype(np.int64), device=y.device)])
        for group in opt.param_groups:
            group["lr"] = cfg.temporal_lr * 0.5 * (1 + np.cos(np.pi * it / iters))
        logits = head(torch.stack(xs))
        loss = F.cross_entropy(
            logits.reshape(-1, logits.shape[-1]), torch.stack(ys).reshape(-1), weight=weight
        )
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
    head.eval()
    result["temporal_loss"] = round(float(loss.item()), 4)
    if val_seqs:
        correct = total = 0
        for f, _, y, fps in val_seqs:
            times = np.arange(len(f)) / fps
            pred = temporal_scores(model, f, times).argmax(1)
            correct += int((pred == y).sum())
            total += len(y)
        result["val_temporal_top1"] = round(100 * correct / total, 2)
    return result
