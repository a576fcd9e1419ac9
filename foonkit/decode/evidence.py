"""The decoder's evidence: a recording's runs with calibrated background scores.

A recognizer's NA / other score is evidence that nothing happens, not proof: on the released
IKEA ASM predictions only 31-41 % of the frames predicted as background are background in the
ground truth. Two calibration parameters say how far a background frame may hide a step:

* ``background_weight`` b multiplies the background probability (b < 1: a background frame
  counts less against every action);
* ``hide_rate`` h lets each action class take that share of the background probability as its
  own: p'(c) = p(c) + h * p(background). A step the recognizer missed can then be placed on
  background frames at a cost of about log(b / h) per frame instead of log(p(bg) / p(c)),
  which is smallest where the evidence against the step is weakest.

Both apply per frame (per run for the segment form, whose runs carry mean probabilities)
before the log; the mean probabilities (confidences) stay as they are.

A decoded step spans whole runs, so one long run can hold one step at most. ``split_frames``
cuts every run longer than that into near-equal pieces of at most that many frames, so that
several steps the recognizer missed fit into one long background stretch (and a step can
start inside a long run of its neighbour).

With b = 1, h = 0 and no splitting the evidence is ``Track.project``'s, bit for bit.
"""

from __future__ import annotations

import numpy as np

from ..schema.track import Track
from .compiled import CompiledDomain
from .track import EPS, Runs, label_columns, project


def is_plain(background_weight: float, hide_rate: float, split_frames: int | None) -> bool:
    return background_weight == 1.0 and hide_rate == 0.0 and split_frames is None


def calibrate(pd: np.ndarray, background_weight: float, hide_rate: float) -> np.ndarray:
    """Calibrated scores of (n, C) domain probabilities (column 0 = background)."""
    q = np.empty_like(pd)
    q[:, 0] = background_weight * pd[:, 0]
    q[:, 1:] = pd[:, 1:] + hide_rate * pd[:, :1]
    return q


def decoder_runs(
    track: Track,
    cd: CompiledDomain,
    background_weight: float = 1.0,
    hide_rate: float = 0.0,
    split_frames: int | None = None,
) -> Runs:
    """``project(track, cd)`` with calibrated log-scores and split runs (see module doc)."""
    runs = project(track, cd)
    if is_plain(background_weight, hide_rate, split_frames):
        return runs
    offsets = np.concatenate(([0], np.cumsum(runs.n)[:-1]))  # first sample of each run
    first = _cuts(runs.n, split_frames)  # first sample of each piece
    n = np.diff(np.append(first, int(runs.n.sum())))
    if track.frame_probs is None:  # segment form: samples are the runs' frames
        owner = np.searchsorted(offsets, first, side="right") - 1
        starts = runs.starts[owner] + (first - offsets[owner])
        ends = starts + n - 1
        meanp = runs.meanp[owner]
        q = calibrate(meanp, background_weight, hide_rate)
        logp = n[:, None] * np.log(np.maximum(q, EPS))
    else:  # per-frame form: samples are the rows of frame_probs
        cols = label_columns(track, cd)
        mix = np.zeros((len(track.labels), cd.n_label_classes))
        keep = np.flatnonzero(cols >= 0)
        mix[keep, cols[keep]] = 1.0
        pd = track.frame_probs @ mix
        q = calibrate(pd, background_weight, hide_rate)
        logp = np.add.reduceat(np.log(np.maximum(q, EPS)), first, axis=0)
        meanp = np.add.reduceat(pd, first, axis=0) / n[:, None]
        starts = track.frame_index[first]
        ends = track.frame_index[first + n - 1]
    return Runs(starts, ends, n.astype(np.int64), logp, meanp)


def _cuts(n: np.ndarray, split_frames: int | None) -> np.ndarray:
    """First sample of every piece: each run of m samples becomes ceil(m / split_frames)
    near-equal pieces (one piece without ``split_frames``)."""
    offsets = np.concatenate(([0], np.cumsum(n)[:-1]))
    if split_frames is None:
        return offsets
    out = []
    for off, m in zip(offsets.tolist(), n.tolist(), strict=True):
        parts = -(-m // split_frames)
        out.extend(off + (m * i) // parts for i in range(parts))
    return np.asarray(out, dtype=np.int64)
