"""Scoring a recognizer on synthetic recordings: actions, segmentation and the plan.

For each recording (a folder with ``annotations.json``, ``masks/`` and ``plan.json``) and the
detections a recognizer made of it:

* actions: top-1, top-3, macro recall and mAP (``foonkit.metrics.actions``, the IKEA ASM
  protocol; plain rasterisation by default for synthetic truth, ``official=True`` for the
  dataset's quirk);
* segmentation: mean accuracy and mIoU from one confusion matrix over every recognized frame
  of every recording (``foonkit.metrics.segmentation``), the part-class masks of the
  detections against ``masks/``, at the recording's resolution, background included;
* the plan: ``build`` (grammar-constrained decoding with the domain the detections name)
  against the recording's true ``plan.json``: unit precision / recall / F1 and edit score;
  whether the recognizer named the recording's domain.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..check.load import load_document, load_tracks
from ..decode.build import build_plan
from ..domains import named_domain
from ..errors import InputError
from ..io.recording import Recording
from ..masks import decode as decode_rle
from ..schema.detections import Detections
from ..schema.track import track_from_recording
from .actions import action_metrics, track_segments
from .plans import compare_plans
from .segmentation import confusion_matrix, segmentation_scores

#: IKEA ASM part-class ids used in masks/ (0 = background)
PART_IDS = {
    "table_top": 1,
    "leg": 2,
    "shelf": 3,
    "side_panel": 4,
    "front_panel": 5,
    "bottom_panel": 6,
    "rear_panel": 7,
}


def predicted_label_map(frame, classes: list[str], size: tuple[int, int], where: str) -> np.ndarray:
    """(H, W) class index (0 = background, k = classes[k - 1]) from a frame's object masks."""
    out = np.zeros(size, dtype=np.int64)
    index = {c: k for k, c in enumerate(classes, start=1)}
    for obj in frame.objects:
        if obj.mask is None or obj.label not in index:
            continue
        mask = decode_rle(obj.mask, where)
        if mask.shape != size:
            raise InputError(
                f"frame {frame.index}: mask of {obj.label!r} is {mask.shape[1]}x{mask.shape[0]}, "
                f"the recording's frames are {size[1]}x{size[0]}",
                where=where,
            )
        out[mask] = index[obj.label]
    return out


def segmentation_confusion(recording: Path, det: Detections, classes: list[str]) -> np.ndarray:
    """Confusion matrix (len(classes) + 1 square) of one recording's recognized frames."""
    rec = Recording(recording)
    n = len(classes) + 1
    cm = np.zeros((n, n), dtype=np.int64)
    if not rec.has_masks:
        raise InputError("scoring segmentation needs masks/ in the recording", where=str(recording))
    lut = np.zeros(256, dtype=np.int64)
    for k, c in enumerate(classes, start=1):
        if c in PART_IDS:
            lut[PART_IDS[c]] = k
    for frame in det.frames or []:
        truth = lut[rec.mask(frame.index)]
        pred = predicted_label_map(frame, classes, truth.shape, str(recording))
        cm += confusion_matrix(truth, pred, n)
    return cm


def score_frames(recording: Path, det: Detections, *, official: bool = False) -> dict:
    """The per-frame figures of one recording: actions (IKEA ASM protocol) and the
    segmentation confusion matrix (for pooling), against its ``annotations.json``."""
    recording = Path(recording)
    truth_path = recording / "annotations.json"
    if not truth_path.is_file():
        raise InputError(f"scoring needs {truth_path.name} in the recording", where=str(recording))
    ((_, truth_track),) = load_tracks(truth_path).items()
    name = recording.name
    segments = track_segments(truth_track)
    pred_track = track_from_recording(det, name, "recognizer")
    actions = action_metrics(
        {name: segments},
        {name: pred_track},
        list(truth_track.labels),
        official=official,
        n_frames={name: truth_track.frame_count},
    )
    classes = list(det.classes.objects)
    return {
        "recording": str(recording),
        "frames": len(det.frames or []),
        "top1": actions["top1"],
        "top3": actions["top3"],
        "macro_recall": actions["macro_recall"],
        "mAP": actions["mAP"],
        "confusion": segmentation_confusion(recording, det, classes),
        "classes": ["background", *classes],
        "track": pred_track,
    }


def score_recording(recording: Path, det: Detections, *, official: bool = False) -> dict:
    """Everything for one recording: :func:`score_frames` and the plan ``build`` makes from
    the detections against the recording's ``plan.json``."""
    recording = Path(recording)
    plan_path = recording / "plan.json"
    if not plan_path.is_file():
        raise InputError(f"scoring needs {plan_path.name} in the recording", where=str(recording))
    frames = score_frames(recording, det, official=official)
    truth_plan = load_document(plan_path, "plan")
    if det.domain is None:
        raise InputError(
            "the detections name no domain: cannot build the plan", where=recording.name
        )
    built = build_plan(frames.pop("track"), named_domain(det.domain, recording.name)).plan
    plan = compare_plans(truth_plan, built)
    return {
        **{k: v for k, v in frames.items() if k not in ("confusion", "classes")},
        "unit_f1": plan["unit_f1"],
        "unit_precision": plan["unit_precision"],
        "unit_recall": plan["unit_recall"],
        "edit_score": plan["edit_score"],
        "domain": det.domain,
        "domain_ok": det.domain == truth_plan.metadata.domain,
        "units": len(built.units),
        "true_units": len(truth_plan.units),
        "confusion": frames["confusion"],
        "classes": frames["classes"],
    }


def summarise(rows: list[dict]) -> dict:
    """Means over recordings (actions, plans) and pooled segmentation scores."""
    if not rows:
        raise InputError("no recordings were scored")
    cm = sum(r["confusion"] for r in rows)
    seg = segmentation_scores(cm)
    mean = {
        k: float(np.mean([r[k] for r in rows]))
        for k in ("top1", "top3", "macro_recall", "mAP", "unit_f1", "edit_score")
    }
    return {
        "recordings": len(rows),
        "frames": int(sum(r["frames"] for r in rows)),
        **mean,
        "mean_accuracy": seg["mean_accuracy"],
        "mIoU": seg["mIoU"],
        "iou_per_class": dict(zip(rows[0]["classes"], seg["iou_per_class"], strict=True)),
        "domain_accuracy": float(np.mean([r["domain_ok"] for r in rows])),
        "per_recording": [
            {k: v for k, v in r.items() if k not in ("confusion", "classes")} for r in rows
        ],
    }
