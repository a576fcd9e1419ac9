"""Degrading a recognizer's runs the way weak recognizers fail, for stress tests of the builds.

Each function takes a run-form ``Track`` (runs with mean class probabilities, as IKEA ASM's
released predictions are) and returns a new one; a *fraction* of the action runs (those whose
most probable label is not background) is changed, chosen with the given random generator:

* ``replace_with_background``: the run's evidence is gone: its distribution becomes the
  recording's mean distribution over its background runs (weak recognizers miss steps this
  way: they call 26-41 % of the frames background);
* ``confuse_within_part``: the run's label becomes another action on the same part (``spin
  leg`` for ``align leg screw with table thread``): the two probabilities swap;
* ``split_runs``: the run's middle third becomes background (as above), so one step reads as
  two pieces with a gap.

The background distribution of a recording without background runs is background alone.

``degrade(track, domain, kind, fraction, rng)`` dispatches on ``kind`` (``KINDS``).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError, UnknownName
from ..schema.domain import Domain
from ..schema.track import Track

KINDS = ("background", "confusion", "split")


def _action_runs(track: Track, background: set[str]) -> np.ndarray:
    top = np.argmax(track.probs, axis=1)
    return np.flatnonzero([track.labels[int(c)] not in background for c in top])


def _pick(runs: np.ndarray, fraction: float, rng: np.random.Generator) -> np.ndarray:
    if not 0.0 <= fraction <= 1.0:
        raise InputError(f"the degraded fraction must be in [0, 1], found {fraction}")
    k = int(round(fraction * len(runs)))
    return np.sort(rng.choice(runs, size=k, replace=False)) if k else runs[:0]


def _swap(probs: np.ndarray, row: int, a: int, b: int) -> None:
    probs[row, a], probs[row, b] = probs[row, b], probs[row, a]


def _copy(track: Track, starts, ends, probs) -> Track:
    return Track(
        video=track.video,
        labels=track.labels,
        starts=np.asarray(starts, dtype=np.int64),
        ends=np.asarray(ends, dtype=np.int64),
        label_idx=np.argmax(probs, axis=1),
        probs=probs,
        fps=track.fps,
        n_frames=track.n_frames,
        source=track.source,
        domain=track.domain,
    )


def _background_column(track: Track, domain: Domain) -> int:
    for label in domain.background:
        if label in track.labels:
            return track.labels.index(label)
    raise InputError(
        f"the labels name none of the domain's background labels {domain.background}",
        where=track.video,
    )


def background_distribution(track: Track, domain: Domain) -> np.ndarray:
    """The mean class distribution over the recording's background runs (frame-weighted)."""
    top = np.argmax(track.probs, axis=1)
    rows = np.flatnonzero([track.labels[int(c)] in domain.background for c in top])
    if len(rows) == 0:
        out = np.zeros(len(track.labels))
        out[_background_column(track, domain)] = 1.0
        return out
    n = (track.ends - track.starts + 1)[rows].astype(np.float64)
    return (track.probs[rows] * n[:, None]).sum(axis=0) / n.sum()


def replace_with_background(
    track: Track, domain: Domain, fraction: float, rng: np.random.Generator
) -> Track:
    nothing = background_distribution(track, domain)
    probs = track.probs.copy()
    probs[_pick(_action_runs(track, set(domain.background)), fraction, rng)] = nothing
    return _copy(track, track.starts, track.ends, probs)


def confuse_within_part(
    track: Track, domain: Domain, fraction: float, rng: np.random.Generator
) -> Track:
    part_of = {label: m.roles.get("part") for label, m in domain.labels.items()}
    column = {label: i for i, label in enumerate(track.labels)}
    probs = track.probs.copy()
    for r in _pick(_action_runs(track, set(domain.background)), fraction, rng):
        own = track.labels[int(np.argmax(probs[r]))]
        part = part_of.get(own)
        others = [
            column[label]
            for label, p in part_of.items()
            if p == part and label != own and label in column
        ]
        if part is not None and others:
            _swap(probs, r, column[own], int(rng.choice(others)))
    return _copy(track, track.starts, track.ends, probs)


def split_runs(track: Track, domain: Domain, fraction: float, rng: np.random.Generator) -> Track:
    gap = background_distribution(track, domain)
    chosen = set(_pick(_action_runs(track, set(domain.background)), fraction, rng).tolist())
    pieces = []  # (first frame, last frame, distribution)
    for r, (s, e) in enumerate(zip(track.starts.tolist(), track.ends.tolist(), strict=True)):
        n = e - s + 1
        if r not in chosen or n < 3:
            pieces.append((s, e, track.probs[r]))
            continue
        a, b = s + n // 3, s + 2 * n // 3  # the middle third [a, b) becomes background
        pieces += [(s, a - 1, track.probs[r]), (a, b - 1, gap), (b, e, track.probs[r])]
    starts, ends, rows = zip(*pieces, strict=True)
    return _copy(track, starts, ends, np.array(rows))


def degrade(
    track: Track, domain: Domain, kind: str, fraction: float, rng: np.random.Generator
) -> Track:
    """``track`` with ``fraction`` of its action runs degraded the ``kind`` way (see module)."""
    if track.probs is None:
        raise InputError(
            "degrading needs runs with class probabilities (the segment form)", where=track.video
        )
    if kind == "background":
        return replace_with_background(track, domain, fraction, rng)
    if kind == "confusion":
        return confuse_within_part(track, domain, fraction, rng)
    if kind == "split":
        return split_runs(track, domain, fraction, rng)
    raise UnknownName("degradation", kind, KINDS)
