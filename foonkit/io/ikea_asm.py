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
import io
import json
import math
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..schema.track import Track, check_probs
from .jsonfile import load_json_file, load_text
from .limits import MAX_CSV_FIELD, MAX_FRAME, size_text
from .quote import found_text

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


def _label_index(label: object, where: str) -> int:
    if not isinstance(label, str):
        raise InputError(f"expected a label (text), found {found_text(label)}", where=where)
    if label not in CLASS_INDEX:
        raise InputError(
            f"unknown IKEA ASM label {found_text(label)}; expected one of the 33 classes, "
            "e.g. 'pick up leg'",
            where=where,
        )
    return CLASS_INDEX[label]


def is_ikea_json(data: object) -> bool:
    return (
        isinstance(data, dict) and ("database" in data or "results" in data) and "kind" not in data
    )


def read_text_maybe_gz(path: Path) -> str:
    """The text of a file, gzip or not, read once and bounded (``foonkit.io.limits``)."""
    return load_text(path)


def frame_number(value: object, what: str, where: str) -> int:
    """A frame number from a file: a whole number in [0, ``MAX_FRAME``] (JSON may write it as
    ``12.0``); ``InputError`` naming ``what`` otherwise."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{what}: expected a frame number, found {found_text(value)}", where=where)
    if not (math.isfinite(value) and value == int(value) and 0 <= value <= MAX_FRAME):
        raise InputError(
            f"{what}: expected a whole frame number in [0, {MAX_FRAME}], found {value!r}",
            where=where,
        )
    return int(value)


def _probability_vector(text: str, column: str, where: str) -> np.ndarray:
    """The class probabilities of one CSV row (a JSON object label -> probability)."""
    try:
        probs = json.loads(text)
    except (ValueError, RecursionError):
        raise InputError(
            f"{column}: expected a JSON object label -> probability, found {found_text(text)}",
            where=where,
        ) from None
    if not isinstance(probs, dict):
        raise InputError(f"{column}: expected an object label -> probability", where=where)
    vec = np.zeros(len(ACTION_CLASSES))
    for name, p in probs.items():
        if isinstance(p, bool) or not isinstance(p, (int, float)):
            raise InputError(
                f"{column}: the probability of {found_text(name)} is {found_text(p)}, "
                "expected a number",
                where=where,
            )
        vec[_label_index(name, where)] = float(p)
    return vec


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
        check_video_name(video, path)
        segs = get(entry)
        if not isinstance(segs, list):
            raise InputError(f"video {video!r}: expected a list of segments", where=path)
        rows = []
        for i, seg in enumerate(segs):
            what = f"video {video!r} segment {i}"
            try:
                label, span = seg["label"], seg["segment"]
                score = seg.get("score")
                start, end = span[0], span[1]
            except (KeyError, TypeError, IndexError, AttributeError):
                raise InputError(
                    f"{what}: expected {{'label', 'segment': [start, end]}}, found "
                    f"{found_text(seg)}",
                    where=path,
                ) from None
            if not isinstance(label, str):
                raise InputError(f"{what}: expected a label, found {found_text(label)}", where=path)
            start = frame_number(start, f"{what} start", path)
            end = frame_number(end, f"{what} end", path)
            if end < start:
                raise InputError(f"{what}: segment [{start}, {end}] out of order", where=path)
            if score is not None and (
                isinstance(score, bool)
                or not isinstance(score, (int, float))
                or not math.isfinite(score)
            ):
                raise InputError(
                    f"{what}: expected a finite score, found {found_text(score)}", where=path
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


def check_video_name(video: object, where: str) -> None:
    """Video names become file names (``foonkit build`` writes one plan per video): text
    without control characters (a NUL cannot be in a file name)."""
    if not isinstance(video, str) or not video.strip():
        raise InputError(f"expected a video name, found {found_text(video)}", where=where)
    bad = next((c for c in video if ord(c) < 32 or ord(c) == 127), None)
    if bad is not None:
        raise InputError(
            f"video name {found_text(video)} holds the control character {bad!r}", where=where
        )


def read_activitynet(path: str | Path, data: dict | None = None) -> dict[str, Track]:
    """Label-only tracks from ground truth (``database``) or results (``results``)."""
    path = Path(path)
    if data is None:
        data = load_json_file(path)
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


def _rows(path: Path, required: tuple[str, ...], text: str | None = None):
    """(header, row iterator of (line number, row)) of a CSV file, each field at most
    ``MAX_CSV_FIELD`` bytes."""
    text = read_text_maybe_gz(path) if text is None else text
    if csv.field_size_limit() < MAX_CSV_FIELD:
        csv.field_size_limit(MAX_CSV_FIELD)
    reader = csv.reader(io.StringIO(text))

    def rows():
        while True:
            try:
                row = next(reader)
            except StopIteration:
                return
            except csv.Error as exc:
                raise InputError(
                    f"malformed CSV: {exc} (fields hold at most {size_text(MAX_CSV_FIELD)})",
                    where=f"{path}:{reader.line_num}",
                ) from None
            yield reader.line_num, row

    lines = rows()
    try:
        _, header = next(lines)
    except StopIteration:
        raise InputError("empty CSV file: expected a header row", where=str(path)) from None
    missing = [c for c in required if c not in header]
    if missing:
        raise InputError(
            f"CSV lacks column(s) {', '.join(missing)}; expected {', '.join(required)}; "
            f"found {found_text(', '.join(header))}",
            where=str(path),
        )
    return header, lines


def _csv_int(row: list[str], col: int, what: str, where: str) -> int:
    try:
        value = row[col].strip()
    except IndexError:
        raise InputError(f"malformed row: no {what} column", where=where) from None
    if not (value.isascii() and value.isdigit()) or len(value) > 12:
        raise InputError(
            f"{what}: expected a frame number (a whole number >= 0), found {found_text(value)}",
            where=where,
        )
    return frame_number(int(value), what, where)


def read_predictions_csv(path: str | Path, text: str | None = None) -> dict[str, Track]:
    """The released run-level predictions: one Track per video with mean probabilities."""
    path = Path(path)
    header, reader = _rows(path, PRED_COLUMNS, text)
    col = {name: header.index(name) for name in PRED_COLUMNS}
    per_video: dict[str, list] = {}
    for lineno, row in reader:
        if not row:
            continue
        where = f"{path}:{lineno}"
        if len(row) < len(header):
            raise InputError(
                f"malformed row: {len(row)} fields, the header has {len(header)}", where=where
            )
        video = row[col["case_name"]]
        check_video_name(video, where)
        start = _csv_int(row, col["start_timestamp"], "start_timestamp", where)
        end = _csv_int(row, col["end_timestamp"], "end_timestamp", where)
        vec = _probability_vector(row[col["avg_probs_json"]], "avg_probs_json", where)
        label = row[col["pred_label_name"]]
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


def read_frames_csv(path: str | Path, text: str | None = None) -> dict[str, Track]:
    """Per-frame CSV (``case_name, frame, label[, probs_json]``): one Track per video."""
    path = Path(path)
    header, reader = _rows(path, FRAME_COLUMNS, text)
    col = {name: header.index(name) for name in header}
    per_video: dict[str, list] = {}
    with_probs = "probs_json" in col
    for lineno, row in reader:
        if not row:
            continue
        where = f"{path}:{lineno}"
        if len(row) < len(header):
            raise InputError(
                f"malformed row: {len(row)} fields, the header has {len(header)}", where=where
            )
        video, label = row[col["case_name"]], row[col["label"]]
        check_video_name(video, where)
        frame = _csv_int(row, col["frame"], "frame", where)
        vec = (
            _probability_vector(row[col["probs_json"]], "probs_json", where) if with_probs else None
        )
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
    """Any IKEA ASM file by its form: ActivityNet JSON, predictions CSV, per-frame CSV. The
    file is read (and decompressed) once."""
    path = Path(path)
    name = path.name.lower()
    if name.endswith((".csv", ".csv.gz")):
        text = read_text_maybe_gz(path)
        header_line = text.split("\n", 1)[0]
        if "avg_probs_json" in header_line or "pred_label_name" in header_line:
            return read_predictions_csv(path, text)
        if "frame" in header_line.split(","):
            return read_frames_csv(path, text)
        return read_predictions_csv(path, text)  # names the missing columns
    return read_activitynet(path)
