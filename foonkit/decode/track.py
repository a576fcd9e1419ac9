"""One recording's action evidence, in the form the builders use.

A ``Track`` holds either per-frame class probabilities (``frame_probs``, T x L) or runs of
frames (``starts``/``ends`` inclusive) with a label per run and, optionally, the mean class
probabilities over each run (``probs``, K x L) -- the compact form real datasets ship.
``project`` maps it onto a domain's label classes (background = the sum of the background
labels' probabilities; foreign labels dropped) and compresses per-frame scores into runs over
which the two best classes do not change, each with its summed log-probability per class (the
segment form keeps its runs): the decoder works on runs, so its cost grows with the number of
runs, not frames, and segment boundaries fall on run boundaries.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from .compiled import CompiledDomain

EPS = 1e-6


@dataclass
class Track:
    video: str
    labels: list[str]  #: dataset label vocabulary (columns of the probabilities)
    starts: np.ndarray | None = None  #: (K,) first frame of each run
    ends: np.ndarray | None = None  #: (K,) last frame of each run (inclusive)
    label_idx: np.ndarray | None = None  #: (K,) label index per run
    probs: np.ndarray | None = None  #: (K, L) mean probabilities per run
    frame_index: np.ndarray | None = None  #: (T,) frame numbers (per-frame form)
    frame_probs: np.ndarray | None = None  #: (T, L) per-frame probabilities
    fps: float | None = None
    n_frames: int | None = None
    source: str | None = None
    objects: list = field(default_factory=list)  #: (frame, ObjectDetection) pairs with poses
    domain: str | None = None  #: the domain the recording names, if it names one

    @property
    def has_scores(self) -> bool:
        return self.frame_probs is not None or self.probs is not None

    @property
    def frame_count(self) -> int:
        if self.frame_index is not None:
            return int(len(self.frame_index))
        if self.starts is None or len(self.starts) == 0:
            return 0
        return int(np.sum(self.ends - self.starts + 1))

    def runs(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Runs of the per-frame argmax over the dataset labels: (starts, ends, label index)."""
        if self.frame_probs is not None:
            arg = np.argmax(self.frame_probs, axis=1)
            cut = np.flatnonzero(np.diff(arg)) + 1
            first = np.concatenate(([0], cut))
            last = np.concatenate((cut - 1, [len(arg) - 1]))
            return self.frame_index[first], self.frame_index[last], arg[first]
        if self.label_idx is None:
            return np.zeros(0, int), np.zeros(0, int), np.zeros(0, int)
        return self.starts, self.ends, self.label_idx

    def label_columns(self, cd: CompiledDomain) -> np.ndarray:
        """Domain class per dataset label: 0 background, c >= 1 mapped, -1 foreign."""
        out = np.empty(len(self.labels), dtype=np.int64)
        for i, label in enumerate(self.labels):
            c = cd.class_of(label, where=self.video)
            out[i] = -1 if c is None else c
        return out

    def project(self, cd: CompiledDomain) -> Runs:
        """Runs of constant domain argmax with summed log-probabilities (see module doc)."""
        if not self.has_scores:
            raise InputError(
                "the decoder needs class scores; this input has labels only", where=self.video
            )
        cols = self.label_columns(cd)
        C = cd.n_label_classes
        mix = np.zeros((len(self.labels), C))
        keep = cols >= 0
        mix[np.flatnonzero(keep), cols[keep]] = 1.0
        if self.frame_probs is not None:
            pd = self.frame_probs @ mix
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
            return Runs(self.frame_index[first], self.frame_index[last], n, E, S / n[:, None])
        pd = self.probs @ mix
        n = (self.ends - self.starts + 1).astype(np.int64)
        E = n[:, None] * np.log(np.maximum(pd, EPS))
        return Runs(self.starts, self.ends, n, E, pd)


@dataclass
class Runs:
    """Runs over a domain's label classes: frames, lengths, log-scores, mean probabilities."""

    starts: np.ndarray
    ends: np.ndarray
    n: np.ndarray
    logp: np.ndarray  #: (K, C) summed log-probability per class
    meanp: np.ndarray  #: (K, C) mean probability per class


def check_probs(probs: np.ndarray, where: str) -> None:
    """InputError for NaN, infinite or negative scores, naming the first bad row."""
    bad = ~np.isfinite(probs) | (probs < 0)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise InputError(
            f"scores must be finite and non-negative; found {probs[row, col]!r} in row {row} "
            f"column {col}",
            where=where,
        )
