"""IKEA ASM files: ground-truth segments, the released predictions, per-frame label files.

* Ground truth, ActivityNet style: ``{"database": {video: {"annotation": [{"label",
  "segment": [start, end]}]}}}`` with inclusive ends (``gt_segments_test_derived.json``).
* ActivityNet results: ``{"results": {video: [{"label", "score", "segment"}]}}``.
* The released P3D / C3D predictions (``predictions/*.csv.gz``): one row per run of frames with
  the same top-1 label, columns ``case_name, start_timestamp, end_timestamp, pred_label_name,
  avg_probs_json`` (the mean softmax over the run's frames), inclusive ends.
* Per-frame CSV: ``case_name, frame, label`` and optionally ``probs_json`` per row.

Every reader returns ``{video: Track}`` in file order. The class list is IKEA ASM's 33 labels
(``ACTION_CLASSES``: sorted, NA first), the order of the official code.
"""

from __future__ import annotations

import csv
import gzip
import io
import json
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..schema.track import Track, check_probs

FPS = 25.0

#: The 33 IKEA ASM action classes in the official index order (sorted, NA inserted at 0).
ACTION_CLASSES = [
    "NA",
    "align leg screw with table thread",
    "align side panel holes with front panel dowels",
    "attach drawer back panel",
    "attach drawer side panel",
    "attach shelf to table",
    "flip shelf",
    "flip table",
    "flip table top",
    "insert drawer pin",
    "lay down back panel",
    "lay down bottom panel",
    "lay down front panel",
    "lay down leg",
    "lay down shelf",
    "lay down side panel",
    "lay down table top",
    "other",
    "pick up back panel",
    "pick up bottom panel",
    "pick up front panel",
    "pick up leg",
    "pick up pin",
    "pick up shelf",
    "pick up side panel",
    "pick up table top",
    "position the drawer right side up",
    "push table",
    "push table top",
    "rotate table",
    "slide bottom of drawer",
    "spin leg",
    "tighten leg",
]
CLASS_INDEX = {label: i for i, label in enumerate(ACTION_CLASSES)}

PRED_COLUMNS = (
    "case_name",
    "start_timestamp",
    "end_timestamp",
    "pred_label_name",
    "avg_probs_json",
)
FRAME_COLUMNS = ("case_name", "frame", "label")


def _label_index(label: str, where: str) -> int:
    if label not in CLASS_INDEX:
        raise InputError(
            f"unknown IKEA ASM label {label!r}; expected one of the 33 classes, e.g. 'pick up leg'",
            where=where,
        )
    return CLASS_INDEX[label]


def is_ikea_json(data: object) -> bool:
    return (
        isinstance(data, dict) and ("database" in data or "results" in data) and "kind" not in data
    )


def read_text_maybe_gz(path: Path) -> str:
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise InputError("no such file", where=str(path)) from None
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror}", where=str(path)) from None
    if raw[:2] == b"\x1f\x8b":
        try:
            raw = gzip.decompress(raw)
        except (OSError, EOFError) as exc:
            raise InputError(f"broken gzip file: {exc}", where=str(path)) from None
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise InputError("expected UTF-8 text", where=str(path)) from None


def segments_from_json(
    data: dict, path: str
) -> dict[str, list[tuple[str, int, int, float | None]]]:
    """{video: [(label, start, end inclusive, score or None)]} from ground truth or results."""
    if "database" in data:
        body = data["database"]
        get = lambda v: v.get("annotation") if isinstance(v, dict) else None  # noqa: E731
    elif "results" in data:
        body = data["results"]
        get = lambda v: v  # noqa: E731
    else:
        raise InputError("expected an ActivityNet JSON with 'database' or 'results'", where=path)
    if not isinstance(body, dict):
        raise InputError("expected an object of videos", where=path)
    out = {}
    for video, entry in body.items():
        segs = get(entry)
        if not isinstance(segs, list):
            raise InputError(f"video {video!r}: expected a list of segments", where=path)
        rows = []
        for i, seg in enumerate(segs):
            try:
                label = seg["label"]
                start, end = int(seg["segment"][0]), int(seg["segment"][1])
                score = seg.get("score")
            except (KeyError, TypeError, IndexError, ValueError):
                found = repr(seg)[:200]
                raise InputError(
                    f"video {video!r} segment {i}: expected {{'label', 'segment': [start, end]}}, "
                    f"found {found}",
                    where=path,
                ) from None
            if end < start or start < 0:
                raise InputError(
                    f"video {video!r} segment {i}: segment [{start}, {end}] out of order",
                    where=path,
                )
            rows.append((label, start, end, None if score is None else float(score)))
        rows.sort(key=lambda r: r[1])
        for a, b in zip(rows, rows[1:], strict=False):
            if b[1] <= a[2] and "database" in data:
                raise InputError(
                    f"video {video!r}: segments [{a[1]}, {a[2]}] and [{b[1]}, {b[2]}] overlap",
                    where=path,
                )
        out[video] = rows
    return out


def read_activitynet(path: str | Path, data: dict | None = None) -> dict[str, Track]:
    """Label-only tracks from ground truth (``database``) or results (``results``)."""
    path = Path(path)
    if data is None:
        try:
            data = json.loads(read_text_maybe_gz(path))
        except json.JSONDecodeError as exc:
            raise InputError(
                f"expected JSON: {exc.msg} (line {exc.lineno})", where=str(path)
            ) from None
    tracks = {}
    for video, rows in segments_from_json(data, str(path)).items():
        starts = np.array([r[1] for r in rows], dtype=np.int64)
        ends = np.array([r[2] for r in rows], dtype=np.int64)
        lab = np.array([_label_index(r[0], f"{path}: {video}") for r in rows], dtype=np.int64)
        tracks[video] = Track(
            video=video,
            labels=ACTION_CLASSES,
            starts=starts,
            ends=ends,
            label_idx=lab,
            fps=FPS,
            source=str(path),
        )
    return tracks


def _rows(path: Path, required: tuple[str, ...]):
    text = read_text_maybe_gz(path)
    reader = csv.reader(io.StringIO(text))
    try:
        header = next(reader)
    except StopIteration:
        raise InputError("empty CSV file: expected a header row", where=str(path)) from None
    missing = [c for c in required if c not in header]
    if missing:
        raise InputError(
            f"CSV lacks column(s) {', '.join(missing)}; expected {', '.join(required)}; "
            f"found {', '.join(header)}",
            where=str(path),
        )
    return header, reader


def read_predictions_csv(path: str | Path) -> dict[str, Track]:
    """The released run-level predictions: one Track per video with mean probabilities."""
    path = Path(path)
    header, reader = _rows(path, PRED_COLUMNS)
    col = {name: header.index(name) for name in PRED_COLUMNS}
    per_video: dict[str, list] = {}
    for lineno, row in enumerate(reader, start=2):
        if not row:
            continue
        where = f"{path}:{lineno}"
        try:
            video = row[col["case_name"]]
            start, end = int(row[col["start_timestamp"]]), int(row[col["end_timestamp"]])
            probs = json.loads(row[col["avg_probs_json"]])
            label = row[col["pred_label_name"]]
        except (IndexError, ValueError) as exc:
            raise InputError(f"malformed row: {exc}", where=where) from None
        if not isinstance(probs, dict):
            raise InputError("avg_probs_json: expected an object label -> probability", where=where)
        vec = np.zeros(len(ACTION_CLASSES))
        for name, p in probs.items():
            vec[_label_index(name, where)] = float(p)
        if end < start:
            raise InputError(f"run [{start}, {end}] out of order", where=where)
        per_video.setdefault(video, []).append(
            (start, end, _label_index(label, where), vec, lineno)
        )
    tracks = {}
    for video, rows in per_video.items():
        rows.sort(key=lambda r: r[0])
        for a, b in zip(rows, rows[1:], strict=False):
            if b[0] <= a[1]:
                raise InputError(
                    f"video {video!r}: runs [{a[0]}, {a[1]}] and [{b[0]}, {b[1]}] overlap",
                    where=f"{path}:{b[4]}",
                )
        probs = np.array([r[3] for r in rows])
        check_probs(probs, f"{path}: {video}")
        tracks[video] = Track(
            video=video,
            labels=ACTION_CLASSES,
            starts=np.array([r[0] for r in rows], dtype=np.int64),
            ends=np.array([r[1] for r in rows], dtype=np.int64),
            label_idx=np.array([r[2] for r in rows], dtype=np.int64),
            probs=probs,
            fps=FPS,
            source=str(path),
        )
    return tracks


def read_frames_csv(path: str | Path) -> dict[str, Track]:
    """Per-frame CSV (``case_name, frame, label[, probs_json]``): one Track per video."""
    path = Path(path)
    header, reader = _rows(path, FRAME_COLUMNS)
    col = {name: header.index(name) for name in header}
    per_video: dict[str, list] = {}
    with_probs = "probs_json" in col
    for lineno, row in enumerate(reader, start=2):
        if not row:
            continue
        where = f"{path}:{lineno}"
        try:
            video, frame, label = row[col["case_name"]], int(row[col["frame"]]), row[col["label"]]
        except (IndexError, ValueError) as exc:
            raise InputError(f"malformed row: {exc}", where=where) from None
        vec = None
        if with_probs:
            probs = json.loads(row[col["probs_json"]])
            vec = np.zeros(len(ACTION_CLASSES))
            for name, p in probs.items():
                vec[_label_index(name, where)] = float(p)
        rows = per_video.setdefault(video, [])
        if rows and frame <= rows[-1][0]:
            raise InputError(
                f"video {video!r}: frame {frame} after frame {rows[-1][0]}: frames out of order",
                where=where,
            )
        rows.append((frame, _label_index(label, where), vec))
    tracks = {}
    for video, rows in per_video.items():
        idx = np.array([r[0] for r in rows], dtype=np.int64)
        if with_probs:
            probs = np.array([r[2] for r in rows])
            check_probs(probs, f"{path}: {video}")
            tracks[video] = Track(
                video=video,
                labels=ACTION_CLASSES,
                frame_index=idx,
                frame_probs=probs,
                fps=FPS,
                source=str(path),
            )
        else:
            lab = np.array([r[1] for r in rows], dtype=np.int64)
            cut = np.flatnonzero(np.diff(lab) != 0) + 1
            first = np.concatenate(([0], cut))
            last = np.concatenate((cut - 1, [len(lab) - 1]))
            tracks[video] = Track(
                video=video,
                labels=ACTION_CLASSES,
                starts=idx[first],
                ends=idx[last],
                label_idx=lab[first],
                fps=FPS,
                source=str(path),
            )
    return tracks


def read_ikea(path: str | Path) -> dict[str, Track]:
    """Any IKEA ASM file by its form: ActivityNet JSON, predictions CSV, per-frame CSV."""
    path = Path(path)
    name = path.name.lower()
    if name.endswith((".csv", ".csv.gz")):
        header_line = read_text_maybe_gz(path).split("\n", 1)[0]
        if "avg_probs_json" in header_line or "pred_label_name" in header_line:
            return read_predictions_csv(path)
        if "frame" in header_line.split(","):
            return read_frames_csv(path)
        return read_predictions_csv(path)  # names the missing columns
    return read_activitynet(path)
