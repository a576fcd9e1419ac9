"""Duration models per action, learned from ground-truth segments.

Each dataset label gets a *shifted geometric* duration model: a step lasts at least
``min_frames`` (a low quantile of the ground-truth lengths), and every frame beyond that ends
the step with probability q = 1 / (mean - min_frames + 1), so the mean length is the
ground-truth mean. In the decoder this is exact and cheap: the minimum bounds a new unit's
first piece (instead of the domain's single ``min_frames``), every frame inside a unit adds
log(1 - q) and every new unit log q - min_frames * log(1 - q) (``viterbi``).

``fit_durations(tracks)`` learns the table from ground-truth tracks (labels per run, e.g.
IKEA ASM's ``gt_segments``); labels seen fewer than ``min_count`` times keep the domain's
``min_frames`` and get the mean of all steps. The table is plain data (``to_json`` /
``from_json``), recorded in each plan it decodes. Fit it on other videos than the ones you
score: ``folds_by_video`` splits videos for cross-validation.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..io.jsonfile import load_json_file
from ..io.quote import found_text

DURATIONS_VERSION = "1.0"


@dataclass(frozen=True)
class Duration:
    min_frames: int
    mean_frames: float


@dataclass(frozen=True)
class DurationModel:
    """Per dataset label: the shortest plausible step and the mean step length (frames)."""

    labels: tuple[tuple[str, Duration], ...]
    quantile: float
    videos: int  #: how many ground-truth videos it was fitted on

    def get(self, label: str) -> Duration | None:
        for name, d in self.labels:
            if name == label:
                return d
        return None

    def to_json(self) -> dict:
        return {
            "version": DURATIONS_VERSION,
            "kind": "durations",
            "quantile": self.quantile,
            "videos": self.videos,
            "labels": {
                name: {"min_frames": d.min_frames, "mean_frames": round(d.mean_frames, 3)}
                for name, d in self.labels
            },
        }

    @classmethod
    def from_json(cls, data: object, where: str = "") -> DurationModel:
        if not isinstance(data, dict) or data.get("kind") != "durations":
            raise InputError(
                'expected a durations file ({"kind": "durations", "labels": {...}})',
                where=where or None,
            )
        labels = data.get("labels")
        if not isinstance(labels, dict):
            raise InputError("durations: 'labels' must map labels to durations", where=where)
        rows = []
        for name, d in labels.items():
            try:
                lo, mean = int(d["min_frames"]), float(d["mean_frames"])
            except (TypeError, KeyError, ValueError, OverflowError):
                raise InputError(
                    f"durations: label {found_text(name)} needs integer min_frames and number "
                    "mean_frames",
                    where=where,
                ) from None
            if lo < 1 or not np.isfinite(mean) or mean < lo:
                raise InputError(
                    f"durations: label {found_text(name)} needs 1 <= min_frames <= mean_frames, "
                    f"found {lo} and {mean}",
                    where=where,
                )
            rows.append((str(name), Duration(lo, mean)))
        try:
            quantile, videos = float(data.get("quantile", 0.0)), int(data.get("videos", 0))
        except (TypeError, ValueError, OverflowError):
            raise InputError(
                "durations: 'quantile' and 'videos' must be numbers", where=where
            ) from None
        return cls(tuple(rows), quantile, videos)


def read_durations(path: str | Path) -> DurationModel:
    path = Path(path)
    if not path.exists():
        raise InputError("no such durations file", where=str(path))
    data = load_json_file(path, "cannot read the durations file")  # bounded: size, nesting
    return DurationModel.from_json(data, str(path))


def segment_lengths(tracks) -> dict[str, list[int]]:
    """Lengths (frames) of every run per label over ground-truth tracks."""
    out: dict[str, list[int]] = {}
    for track in tracks:
        starts, ends, lab = track.runs()
        for s, e, c in zip(starts.tolist(), ends.tolist(), lab.tolist(), strict=True):
            out.setdefault(track.labels[c], []).append(e - s + 1)
    return out


def fit_durations(
    tracks, *, quantile: float = 0.02, min_count: int = 5, background=("NA", "other")
) -> DurationModel:
    """A duration model from ground-truth tracks (see module doc); background labels skipped."""
    tracks = list(tracks)
    if not 0.0 <= quantile < 1.0:
        raise InputError(f"duration quantile must be in [0, 1), found {quantile}")
    lengths = segment_lengths(tracks)
    rows = []
    for name in sorted(lengths):
        x = np.asarray(lengths[name], dtype=np.float64)
        if name in background or len(x) < min_count:
            continue
        lo = max(1, int(np.floor(np.quantile(x, quantile))))
        rows.append((name, Duration(lo, max(float(lo), float(x.mean())))))
    return DurationModel(tuple(rows), quantile, len(tracks))


def folds_by_video(videos, k: int, seed: int = 0) -> list[list[str]]:
    """``videos`` split into ``k`` folds (a seeded shuffle), for fitting on the others."""
    names = sorted(videos)
    order = np.random.default_rng(seed).permutation(len(names))
    return [[names[i] for i in order[f::k]] for f in range(k)]
