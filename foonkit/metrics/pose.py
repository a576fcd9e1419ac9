"""6-DoF pose metrics: ADD, ADD-S, their area under the accuracy-threshold curve, and the
fraction of poses within a distance.

- ADD: the mean distance between the model points moved by the estimated pose and by the true
  pose (point to the same point).
- ADD-S: the mean distance from each model point under the estimated pose to the nearest
  model point under the true pose (for symmetric objects; never larger than ADD).
- AUC: the area under the curve "fraction of poses with a distance below d" for d from 0 to
  ``max_threshold`` (0.1 m), computed as the YCB-Video toolbox does (as ported in FFB6D's
  ``cal_auc``): distances above the maximum count as failures, the curve is made monotone
  and summed VOC-style, and the result is scaled to percent. All distances zero give 100,
  all above the maximum give 0.

Poses are 4x4 matrices ``T_camera_object``; model points are (M, 3) in the object frame.
"""

from __future__ import annotations

import numpy as np

from ..schema.detections import Detections

MAX_THRESHOLD = 0.1  # metres
THRESHOLDS = {"adds_lt_1cm": 0.01, "adds_lt_2cm": 0.02, "adds_lt_5cm": 0.05}


def _moved(points: np.ndarray, T: np.ndarray) -> np.ndarray:
    T = np.asarray(T, dtype=float)
    return np.asarray(points, dtype=float) @ T[:3, :3].T + T[:3, 3]


def add(points: np.ndarray, T_pred: np.ndarray, T_true: np.ndarray) -> float:
    """ADD in metres."""
    return float(np.linalg.norm(_moved(points, T_pred) - _moved(points, T_true), axis=1).mean())


def adds(points: np.ndarray, T_pred: np.ndarray, T_true: np.ndarray, surface=None) -> float:
    """ADD-S in metres. ``surface``: a ``cKDTree`` of a dense sample of the model surface in
    the object frame to find the nearest true point in (default: the model points
    themselves). With sparse model points on a large part, the spacing of the points alone
    gives an ADD-S of several millimetres to a pose that is right up to a symmetry; a dense
    surface removes that floor."""
    from scipy.spatial import cKDTree

    if surface is None:
        distances, _ = cKDTree(_moved(points, T_true)).query(_moved(points, T_pred))
    else:
        T_true = np.asarray(T_true, dtype=float)
        moved = _moved(points, T_pred)
        local = (moved - T_true[:3, 3]) @ T_true[:3, :3]  # into the object frame
        distances, _ = surface.query(local)
    return float(distances.mean())


def auc(distances, max_threshold: float = MAX_THRESHOLD) -> float:
    """Area under the accuracy-threshold curve up to ``max_threshold``, in percent."""
    d = np.asarray(distances, dtype=float).ravel()
    if d.size == 0:
        return float("nan")
    d = np.where(d > max_threshold, np.inf, d)
    d = np.sort(d)
    accuracy = np.arange(1, d.size + 1, dtype=float) / d.size
    finite = np.isfinite(d)
    if not finite.any():
        return 0.0
    rec, prec = d[finite], accuracy[finite]
    mrec = np.concatenate(([0.0], rec, [max_threshold]))
    mpre = np.concatenate(([0.0], prec, [prec[-1]]))
    mpre = np.maximum.accumulate(mpre)
    i = np.flatnonzero(mrec[1:] != mrec[:-1]) + 1
    return float(np.sum((mrec[i] - mrec[i - 1]) * mpre[i]) / max_threshold * 100.0)


def fraction_below(distances, threshold: float) -> float:
    """Percent of distances strictly below ``threshold``."""
    d = np.asarray(distances, dtype=float).ravel()
    return float(np.mean(d < threshold) * 100.0) if d.size else float("nan")


def summarise(add_distances, adds_distances) -> dict:
    """The figures ``foonkit eval pose`` reports for one set of poses (percent)."""
    out = {
        "count": int(np.asarray(adds_distances).size),
        "adds_auc": auc(adds_distances),
        "add_auc": auc(add_distances),
    }
    for key, threshold in THRESHOLDS.items():
        out[key] = fraction_below(adds_distances, threshold)
    out["add_lt_1cm"] = fraction_below(add_distances, 0.01)
    return out


def match_frame_poses(
    pred: Detections, truth: Detections
) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """(label, T_pred, T_true) of every estimated part pose, each matched within its frame to
    a true pose of the same class: identical parts (four legs) are interchangeable, so the
    matching with the least total position error pairs them; an estimate left without a true
    partner (more estimates than parts) is paired with the nearest true pose of its class."""
    from scipy.optimize import linear_sum_assignment

    from ..geometry import pose_to_matrix

    true_frames = {f.index: f for f in truth.frames or []}
    out = []
    for frame in pred.frames or []:
        seen = true_frames.get(frame.index)
        if seen is None:
            continue
        for label in sorted({o.label for o in frame.objects if o.pose is not None}):
            mine = [pose_to_matrix(o.pose) for o in frame.objects if o.label == label and o.pose]
            true = [pose_to_matrix(o.pose) for o in seen.objects if o.label == label and o.pose]
            if not true:
                continue
            cost = np.array([[np.linalg.norm(a[:3, 3] - b[:3, 3]) for b in true] for a in mine])
            rows, cols = linear_sum_assignment(cost)
            paired = dict(zip(rows.tolist(), cols.tolist(), strict=True))
            for i, T in enumerate(mine):
                j = paired.get(i, int(np.argmin(cost[i])))
                out.append((label, T, true[j]))
    return out
