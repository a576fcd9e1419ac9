"""The paper's plan generation (RoMaViD section 3.1): per-frame argmax, a minimum-duration
filter, and merging of repeated outputs.

Runs of the per-frame argmax label shorter than ``min_frames`` are dropped; background (NA,
other) and labels of other furniture make no unit; consecutive runs of the same label, also
across background, become one step (the same action seen over many frames).
"""

from __future__ import annotations

import numpy as np

from ..schema.track import Track
from .assemble import Step
from .compiled import CompiledDomain
from .track import label_columns


def run_confidence(track: Track, starts: np.ndarray, lab: np.ndarray) -> np.ndarray | None:
    """Mean probability of each run's own label, or None without scores."""
    if track.frame_probs is not None:
        pos = np.searchsorted(track.frame_index, starts)
        sums = np.add.reduceat(track.frame_probs, pos, axis=0)
        n = np.diff(np.concatenate((pos, [len(track.frame_index)])))
        return sums[np.arange(len(pos)), lab] / n
    if track.probs is not None:
        return track.probs[np.arange(len(lab)), lab]
    return None


def naive_steps(track: Track, cd: CompiledDomain, min_frames: int = 1) -> list[Step]:
    starts, ends, lab = track.runs()
    if len(starts) == 0:
        return []
    cls = label_columns(track, cd)[lab]
    n = ends - starts + 1
    conf = run_confidence(track, starts, lab)
    keep = np.flatnonzero((cls >= 1) & (n >= min_frames))
    steps: list[Step] = []
    weights: list[float] = []
    for i in keep:
        c = int(cls[i])
        w = float(n[i])
        p = None if conf is None else float(conf[i])
        if steps and steps[-1].cls == c:
            last = steps[-1]
            last.end = int(ends[i])
            if p is not None:
                total = weights[-1] + w
                last.confidence = (last.confidence * weights[-1] + p * w) / total
                weights[-1] = total
            continue
        steps.append(Step(cls=c, start=int(starts[i]), end=int(ends[i]), confidence=p))
        weights.append(w)
    return steps
