"""Semantic checks of detections files (``kind: detections``): frame order (FK411), finite
non-negative scores (FK412: JSON has no NaN, but Python's reader accepts ``NaN``), probability
vectors that match the class list (FK413), segment order (FK414), known labels (FK415) and
something to read at all (FK416)."""

from __future__ import annotations

import math
from pathlib import Path

from ..diagnostics import Diagnostic, diag
from ..schema.detections import Detections, Recording


def check_detections(
    doc: Detections, *, path: str = "", folder: Path | None = None
) -> list[Diagnostic]:
    """Every semantic problem of a detections document (the detections checker of the kinds
    table)."""
    nan = _nan_diagnostics(doc.model_dump(mode="python"), path)
    if nan:
        return nan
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
        out = []
        for i, rec in enumerate(doc.recordings):
            out += _recording_diagnostics(rec, f"/recordings/{i}", path)
        return out
    return _recording_diagnostics(doc, "", path)


def _bad_number(x) -> bool:
    return isinstance(x, float) and (math.isnan(x) or math.isinf(x))


def _nan_diagnostics(data, path: str) -> list[Diagnostic]:
    """NaN/inf anywhere under a score, probs or pose: JSON Schema cannot see them as errors."""
    out = []

    def walk(node, where):
        if isinstance(node, dict):
            for k, v in node.items():
                walk(v, f"{where}/{k}")
        elif isinstance(node, list):
            for i, v in enumerate(node):
                walk(v, f"{where}/{i}")
        elif _bad_number(node):
            out.append(
                diag("FK412", f"value {node!r} is not a finite number", pointer=where, path=path)
            )

    walk(data, "")
    return out


def _recording_diagnostics(rec: Recording, at: str, path: str) -> list[Diagnostic]:
    out = []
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
        for i, frame in enumerate(rec.frames):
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
        for i, seg in enumerate(rec.segments):
            sat = f"{at}/segments/{i}"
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
