"""Semantic checks of detections files (``kind: detections``): frame order and range (FK411),
finite non-negative scores and finite numbers elsewhere (FK412: JSON has no NaN, but Python's
reader accepts ``NaN``), probability vectors that match the class list, on every segment or on
none (FK413), segment order and range (FK414), known labels (FK415), something to read at all
(FK416) and video names that are distinct and free of control characters (FK418)."""

from __future__ import annotations

import math
from pathlib import Path

from ..diagnostics import Diagnostic, diag
from ..io.limits import MAX_FRAME
from ..io.quote import found_text
from ..schema.detections import Detections, Recording


def check_detections(
    doc: Detections, *, path: str = "", folder: Path | None = None
) -> list[Diagnostic]:
    """Every semantic problem of a detections document (the detections checker of the kinds
    table)."""
    if doc.recordings is not None:
        if not doc.recordings:
            return [
                diag(
                    "FK416",
                    "empty detections: 'recordings' is empty",
                    pointer="/recordings",
                    path=path,
                )
            ]
        out = _video_names(doc.recordings, path)
        for i, rec in enumerate(doc.recordings):
            out += _recording_diagnostics(rec, f"/recordings/{i}", path)
        return out
    return _video_names([doc], path, single=True) + _recording_diagnostics(doc, "", path)


def _video_names(recordings: list[Recording], path: str, single: bool = False):
    """FK418: a video name repeated across recordings (one would hide the other) or holding a
    control character (names become file names)."""
    out = []
    seen: dict[str, int] = {}
    for i, rec in enumerate(recordings):
        pointer = "/video" if single else f"/recordings/{i}/video"
        if rec.video is None:
            continue
        bad = next((c for c in rec.video if ord(c) < 32 or ord(c) == 127), None)
        if bad is not None:
            out.append(
                diag(
                    "FK418",
                    f"video name {found_text(rec.video)} holds the control character {bad!r}",
                    pointer=pointer,
                    path=path,
                )
            )
        if rec.video in seen:
            out.append(
                diag(
                    "FK418",
                    f"video {found_text(rec.video)} is also recording {seen[rec.video]}; "
                    "each recording needs its own name",
                    pointer=pointer,
                    path=path,
                )
            )
        seen.setdefault(rec.video, i)
    return out


def _finite(x) -> bool:
    return x is None or math.isfinite(x)


def _value_diagnostics(rec: Recording, at: str, path: str) -> list[Diagnostic]:
    """FK412 for a non-finite number outside the scores (times, object scores, boxes,
    poses): JSON Schema cannot see NaN as an error, and Python's reader accepts it."""
    out = []

    def bad(pointer: str, value) -> None:
        if len(out) < 20:
            message = f"value {value!r} is not a finite number"
            out.append(diag("FK412", message, pointer=pointer, path=path))

    if not _finite(rec.fps):
        bad(f"{at}/fps", rec.fps)
    frames = rec.frames or ()
    times = [f.t for f in frames if f.t is not None]
    if all(map(math.isfinite, times)) and not any(f.objects for f in frames):
        return out  # the usual per-frame form: nothing more to look at
    for i, frame in enumerate(frames):
        if not _finite(frame.t):
            bad(f"{at}/frames/{i}/t", frame.t)
        for k, obj in enumerate(frame.objects):
            oat = f"{at}/frames/{i}/objects/{k}"
            if not math.isfinite(obj.score):
                bad(f"{oat}/score", obj.score)
            if obj.bbox is not None and not all(map(math.isfinite, obj.bbox)):
                bad(f"{oat}/bbox", list(obj.bbox))
            if obj.pose is not None and not obj.pose.is_finite():
                bad(f"{oat}/pose", list(obj.pose.position) + list(obj.pose.quaternion))
    return out


def _suspect_frames(frames, known: set[str]) -> list[int]:
    """Positions of the frames that may have a finding (out of order, beyond ``MAX_FRAME``, a
    bad score or an unknown label), found with array operations: a million frames are checked
    in a fraction of a second, and messages are made for these frames only."""
    import numpy as np

    if not frames:
        return []
    index = np.fromiter((f.index for f in frames), dtype=np.float64, count=len(frames))
    bad = index > MAX_FRAME
    bad[1:] |= index[1:] <= index[:-1]
    counts = np.fromiter((len(f.actions) for f in frames), dtype=np.int64, count=len(frames))
    scores = np.fromiter((a.score for f in frames for a in f.actions), dtype=np.float64)
    wrong = ~np.isfinite(scores) | (scores < 0)
    if known:
        labels = {a.label for f in frames for a in f.actions}
        if not labels <= known:
            unknown = labels - known
            wrong |= np.fromiter(
                (a.label in unknown for f in frames for a in f.actions), dtype=bool
            )
    if wrong.any():
        owner = np.repeat(np.arange(len(frames)), counts)
        bad[owner[wrong]] = True
    return np.flatnonzero(bad).tolist()


def _recording_diagnostics(rec: Recording, at: str, path: str) -> list[Diagnostic]:
    out = _value_diagnostics(rec, at, path)
    classes = rec.classes.actions
    known = set(classes)
    if rec.frames is None and rec.segments is None:
        return [
            diag("FK416", "expected 'frames' or 'segments'; found neither", pointer=at, path=path)
        ]
    if rec.frames is not None and rec.segments is not None:
        out.append(
            diag("FK416", "expected 'frames' or 'segments', not both", pointer=at, path=path)
        )
    if rec.frames is not None:
        if not rec.frames:
            out.append(
                diag(
                    "FK416",
                    "empty detections: 'frames' is empty",
                    pointer=f"{at}/frames",
                    path=path,
                )
            )
        last = None
        for i in _suspect_frames(rec.frames, known):
            frame = rec.frames[i]
            last = rec.frames[i - 1].index if i > 0 else None
            fat = f"{at}/frames/{i}"
            if last is not None and frame.index <= last:
                out.append(
                    diag(
                        "FK411",
                        f"frame index {frame.index} after {last}: frames must be in increasing "
                        "order",
                        pointer=f"{fat}/index",
                        path=path,
                    )
                )
            last = frame.index
            if frame.index > MAX_FRAME:
                out.append(
                    diag(
                        "FK411",
                        f"frame index {frame.index} is beyond the largest frame number foonkit "
                        f"reads ({MAX_FRAME})",
                        pointer=f"{fat}/index",
                        path=path,
                    )
                )
            for k, score in enumerate(frame.actions):
                if not math.isfinite(score.score) or score.score < 0:
                    out.append(
                        diag(
                            "FK412",
                            f"score {score.score!r} of {score.label!r} is not a finite "
                            "non-negative number",
                            pointer=f"{fat}/actions/{k}/score",
                            path=path,
                        )
                    )
                if known and score.label not in known:
                    out.append(
                        diag(
                            "FK415",
                            f"label {score.label!r} is not in classes.actions",
                            pointer=f"{fat}/actions/{k}/label",
                            path=path,
                        )
                    )
    if rec.segments is not None:
        if not rec.segments:
            out.append(
                diag(
                    "FK416",
                    "empty detections: 'segments' is empty",
                    pointer=f"{at}/segments",
                    path=path,
                )
            )
        last_end = None
        with_probs = sum(seg.probs is not None for seg in rec.segments)
        if 0 < with_probs < len(rec.segments):
            first = next(i for i, seg in enumerate(rec.segments) if seg.probs is None)
            out.append(
                diag(
                    "FK413",
                    f"{with_probs} of {len(rec.segments)} segments have 'probs': either every "
                    "segment has them or none does",
                    pointer=f"{at}/segments/{first}",
                    path=path,
                )
            )
        for i, seg in enumerate(rec.segments):
            sat = f"{at}/segments/{i}"
            if seg.end > MAX_FRAME:
                out.append(
                    diag(
                        "FK414",
                        f"segment end {seg.end} is beyond the largest frame number foonkit "
                        f"reads ({MAX_FRAME})",
                        pointer=f"{sat}/end",
                        path=path,
                    )
                )
            if seg.end < seg.start or (last_end is not None and seg.start <= last_end):
                out.append(
                    diag(
                        "FK414",
                        f"segment [{seg.start}, {seg.end}] out of order or overlapping the one "
                        "before",
                        pointer=sat,
                        path=path,
                    )
                )
            last_end = seg.end
            if seg.probs is None and seg.label is None:
                out.append(
                    diag("FK413", "a segment needs 'label' or 'probs'", pointer=sat, path=path)
                )
            if seg.probs is not None:
                if len(seg.probs) != len(classes):
                    out.append(
                        diag(
                            "FK413",
                            f"{len(seg.probs)} probabilities for {len(classes)} classes in "
                            "classes.actions",
                            pointer=f"{sat}/probs",
                            path=path,
                        )
                    )
                if any(not math.isfinite(p) or p < 0 for p in seg.probs):
                    out.append(
                        diag(
                            "FK412",
                            "probabilities must be finite and non-negative",
                            pointer=f"{sat}/probs",
                            path=path,
                        )
                    )
            if seg.label is not None and known and seg.label not in known:
                out.append(
                    diag(
                        "FK415",
                        f"label {seg.label!r} is not in classes.actions",
                        pointer=f"{sat}/label",
                        path=path,
                    )
                )
    return out
