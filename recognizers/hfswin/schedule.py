"""The learning-rate schedule of every hfswin training phase that uses one."""

from __future__ import annotations

import math


def lr_at(step: int, total: int, base: float, warmup_fraction: float) -> float:
    """Linear warm-up, then cosine decay to 0."""
    warm = max(1, int(round(warmup_fraction * total)))
    if step < warm:
        return base * (step + 1) / warm
    progress = (step - warm) / max(1, total - warm)
    return base * 0.5 * (1 + math.cos(math.pi * min(1.0, progress)))
