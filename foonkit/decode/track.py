"""A track's evidence projected onto a domain's label classes, for the decoder.

``project`` maps a :class:`~foonkit.schema.track.Track` onto a domain's label classes
(background = the sum of the background labels' probabilities; foreign labels dropped) and
compresses per-frame scores into runs over which the two best classes do not change, each with
its summed log-probability per class (the segment form keeps its runs): the decoder works on
runs, so its cost grows with the number of runs, not frames, and segment boundaries fall on run
boundaries.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..schema.track import Track
from .compiled import CompiledDomain

EPS = 1e-6


def label_columns(track: Track, cd: CompiledDomain) -> np.ndarray:
    """Domain class per dataset label: 0 background, c >= 1 mapped, -1 foreign."""
    out = np.empty(len(track.labels), dtype=np.int64)
    for i, label in enumerate(track.labels):
        c = cd.class_of(label, where=track.video)
        out[i] = -1 if c is None else c
    return out


def project(track: Track, cd: CompiledDomain) -> Runs:
    """Runs of constant domain argmax with summed log-probabilities (see module doc)."""
    if not track.has_scores:
        raise InputError(
            "the decoder needs class scores; this input has labels only", where=track.video
        )
    cols = label_columns(track, cd)
    C = cd.n_label_classes
    mix = np.zeros((len(track.labels), C))
    keep = cols >= 0
    mix[np.flatnonzero(keep), cols[keep]] = 1.0
    if track.frame_probs is not None:
        pd = track.frame_probs @ mix
        if pd.shape[1] >= 2:
            top2 = np.argpartition(-pd, 1, axis=1)[:, :2]
            first_c = np.argmax(pd, axis=1)
            second_c = np.where(top2[:, 0] == first_c, top2[:, 1], top2[:, 0])
            change = (np.diff(first_c) != 0) | (np.diff(second_c) != 0)
        else:
            change = np.zeros(len(pd) - 1, dtype=bool)
        cut = np.flatnonzero(change) + 1
        first = np.concatenate(([0], cut))
        last = np.concatenate((cut - 1, [len(pd) - 1]))
        logp = np.log(np.maximum(pd, EPS))
        E = np.add.reduceat(logp, first, axis=0)
        S = np.add.reduceat(pd, first, axis=0)
        n = (last - first + 1).astype(np.int64)
        return Runs(track.frame_index[first], track.frame_index[last], n, E, S / n[:, None])
    pd = track.probs @ mix
    n = (track.ends - track.starts + 1).astype(np.int64)
    E = n[:, None] * np.log(np.maximum(pd, EPS))
    return Runs(track.starts, track.ends, n, E, pd)


@dataclass
class Runs:
    """Runs over a domain's label classes: frames, lengths, log-scores, mean probabilities."""

    starts: np.ndarray
    ends: np.ndarray
    n: np.ndarray
    logp: np.ndarray  #: (K, C) summed log-probability per class
    meanp: np.ndarray  #: (K, C) mean probability per class
