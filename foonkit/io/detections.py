"""Detections files (``kind: detections``): checking and reading into build tracks.

``validate_detections_data(data, path)`` returns diagnostics (schema FK004/FK005, then
FK411-FK416: frame order, finite scores, probability vectors, segment order, labels, empty).
``read_detections(path)`` returns ``{video: Track}`` or raises ``InputError`` naming the first
problem. JSON does not allow NaN, but Python's reader accepts ``NaN``; such scores are caught.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
from pydantic import ValidationError

from ..decode.track import Track
from ..diagnostics import Diagnostic, diag
from ..errors import InputError
from ..schema.detections import Detections, Recording
from .jsonfile import read_json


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
                        f"frame index {frame.index} after {last}: frames must be in increasing order",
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
                            f"score {score.score!r} of {score.label!r} is not a finite non-negative number",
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
                        f"segment [{seg.start}, {seg.end}] out of order or overlapping the one before",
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
                            f"{len(seg.probs)} probabilities for {len(classes)} classes in classes.actions",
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


def validate_detections_data(data: object, path: str = "") -> list[Diagnostic]:
    """Diagnostics for a parsed detections document."""
    from .plan_json import model_diagnostics, schema_diagnostics

    nan = _nan_diagnostics(data, path)
    if nan:
        return nan
    problems = schema_diagnostics(data, "detections", path)
    if problems:
        return problems
    try:
        doc = Detections.model_validate(data)
    except ValidationError as exc:
        return model_diagnostics(exc, path)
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


def detections_from_data(data: object, path: str) -> Detections:
    """The checked detections model of parsed ``data``; ``InputError`` naming the first
    problem when it is not a valid detections document."""
    problems = [d for d in validate_detections_data(data, path) if d.is_error]
    if problems:
        first = problems[0]
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        raise InputError(f"{first.code} {first.message}{more}", where=first.location())
    return Detections.model_validate(data)


def tracks_from_data(data: object, path: str) -> dict[str, Track]:
    doc = detections_from_data(data, path)
    stem = Path(path).name
    for suffix in (".gz", ".json", ".detections"):
        stem = stem[: -len(suffix)] if stem.endswith(suffix) else stem
    if doc.recordings is not None:
        return {
            rec.video or f"{stem}_{i}": track_from_recording(rec, rec.video or f"{stem}_{i}", path)
            for i, rec in enumerate(doc.recordings)
        }
    name = doc.video or stem
    return {name: track_from_recording(doc, name, path)}


def read_detections(path: str | Path) -> dict[str, Track]:
    path = Path(path)
    data, problems = read_json(path)
    if data is None:
        first = problems[0]
        raise InputError(f"{first.code} {first.message}", where=first.location())
    return tracks_from_data(data, str(path))


def read_any(path: str | Path) -> dict[str, Track]:
    """A detections file or any IKEA ASM file, told apart by content."""
    from .ikea_asm import is_ikea_json, read_activitynet, read_ikea, read_text_maybe_gz

    path = Path(path)
    if not path.exists():
        raise InputError("no such file", where=str(path))
    if path.is_dir():
        raise InputError("is a directory, expected a detections or IKEA ASM file", where=str(path))
    if path.name.lower().endswith((".csv", ".csv.gz")):
        return read_ikea(path)
    text = read_text_maybe_gz(path)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(
            f"expected JSON: {exc.msg} (line {exc.lineno}, column {exc.colno})", where=str(path)
        ) from None
    if is_ikea_json(data):
        return read_activitynet(path, data)
    if isinstance(data, dict) and data.get("kind") == "detections":
        return tracks_from_data(data, str(path))
    kind = data.get("kind") if isinstance(data, dict) else type(data).__name__
    raise InputError(
        f"expected a detections file (kind: detections) or IKEA ASM segments JSON; found kind {kind!r}",
        where=str(path),
    )


def detections_to_json(doc: Detections) -> str:
    """Canonical JSON text of a detections document (keys sorted, unset fields left out)."""
    data = doc.model_dump(mode="json", exclude_none=True)
    data = {"schema_version": doc.schema_version, "kind": doc.kind, **data}
    return json.dumps(data, indent=1, sort_keys=True, ensure_ascii=False, allow_nan=False) + "\n"


def write_detections(doc: Detections, path: str | Path) -> None:
    """Check ``doc`` and write it atomically; an invalid document is never written."""
    from .atomic import write_text_atomic

    text = detections_to_json(doc)
    detections_from_data(json.loads(text), str(path))
    write_text_atomic(path, text)
