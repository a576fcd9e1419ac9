"""One recording's action evidence, as the stages after recognition use it.

A ``Track`` holds either per-frame class probabilities (``frame_probs``, T x L) or runs of
frames (``starts``/``ends`` inclusive) with a label per run and, optionally, the mean class
probabilities over each run (``probs``, K x L): the compact form real datasets ship (IKEA ASM's
released predictions). Readers (detections files, IKEA ASM files) make tracks; the decoder
(``foonkit.decode``) and the action metrics consume them. Plain data: nothing here knows about
domains.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from .detections import Recording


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


def track_from_recording(rec: Recording, name: str, source: str) -> Track:
    classes = list(rec.classes.actions)
    if rec.segments is not None:
        segs = rec.segments
        if not classes:
            classes = sorted({s.label for s in segs if s.label})
        index = {c: i for i, c in enumerate(classes)}
        starts = np.array([s.start for s in segs], dtype=np.int64)
        ends = np.array([s.end for s in segs], dtype=np.int64)
        probs = None
        if segs and all(s.probs is not None for s in segs):
            probs = np.array([s.probs for s in segs], dtype=float)
            lab = np.argmax(probs, axis=1)
        else:
            lab = np.array([index[s.label] for s in segs], dtype=np.int64)
        return Track(
            video=name,
            labels=classes,
            starts=starts,
            ends=ends,
            label_idx=lab,
            probs=probs,
            fps=rec.fps,
            n_frames=rec.n_frames,
            source=source,
            domain=rec.domain,
        )
    frames = rec.frames or []
    if not classes:
        seen = {}
        for f in frames:
            for a in f.actions:
                seen.setdefault(a.label, len(seen))
        classes = list(seen)
    index = {c: i for i, c in enumerate(classes)}
    P = np.zeros((len(frames), len(classes)))
    for t, f in enumerate(frames):
        for a in f.actions:
            P[t, index[a.label]] = a.score
    objects = [(f.index, o) for f in frames for o in f.objects if o.pose is not None]
    return Track(
        video=name,
        labels=classes,
        frame_index=np.array([f.index for f in frames], dtype=np.int64),
        frame_probs=P,
        fps=rec.fps,
        n_frames=rec.n_frames,
        source=source,
        objects=objects,
        domain=rec.domain,
    )
