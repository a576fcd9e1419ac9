"""The part poses of a recording's detections against its true poses (annotations.json):
what ``bench/pose.py predicted`` prints and the tests check.

In each frame the estimated instances of a class are matched one-to-one to its true
instances (least total distance of the model centres; identical legs carry numbers of their
own on either side, so numbers are not compared). For each match: the translation error, the
distance of the centres of the model's bounding box (the centre does not move under the
part's symmetries), and the rotation error under the part's best symmetry. A part is turned
over when its estimate reverses the axis that sets the model apart (the thin axis of a table
top, the long axis of a leg) against the truth: a box-shaped top upside down looks the same
and scores no rotation error, but puts every leg on the wrong face. Coverage: of the true
instances visible in a frame (:data:`VISIBLE_PIXELS` depth pixels of the instance masks, when
the recording has them), the share with a matched estimate within :data:`NEAR`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linear_sum_assignment

from foonkit.geometry import pose_to_matrix

#: An estimate this close to a visible true instance covers it (metres).
NEAR = 0.05
#: A true instance with this many depth pixels in its instance mask is visible.
VISIBLE_PIXELS = 24


@dataclass
class ClassScore:
    label: str
    translation: list[float] = field(default_factory=list)  #: metres, per matched estimate
    rotation: list[float] = field(default_factory=list)  #: degrees, under the symmetries
    turned_over: list[int] = field(default_factory=list)  #: frames of turned-over estimates
    unmatched: int = 0  #: estimates without a true instance to match (more than there are)
    visible: int = 0  #: visible true instances
    covered: int = 0  #: of those, with a matched estimate within NEAR

    def row(self) -> dict:
        t = 100 * np.asarray(self.translation)
        r = np.asarray(self.rotation)

        def q(a, p):
            return round(float(np.quantile(a, p)), 2) if len(a) else None

        return {
            "estimates": len(t),
            "median_cm": q(t, 0.5),
            "p90_cm": q(t, 0.9),
            "rot_median_deg": q(r, 0.5),
            "rot_p90_deg": q(r, 0.9),
            "turned_over": len(self.turned_over),
            "unmatched": self.unmatched,
            "coverage_pct": round(100 * self.covered / self.visible, 2) if self.visible else None,
        }


def _angle(Ra: np.ndarray, Rb: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip((np.trace(Ra.T @ Rb) - 1) / 2, -1.0, 1.0))))


def _poses(frame: dict) -> list[tuple[str, np.ndarray]]:
    from foonkit.schema.common import Pose

    return [
        (o["label"], pose_to_matrix(Pose.model_validate(o["pose"])))
        for o in frame.get("objects", [])
        if o.get("pose") is not None
    ]


def distinct_axis(points: np.ndarray) -> int:
    """The axis of the model's bounding box whose extent differs most from the other two's."""
    ext = points.max(0) - points.min(0)
    return int(np.argmax([abs(ext[k] - np.mean(np.delete(ext, k))) for k in range(3)]))


def compare(
    detections: dict,
    truth: dict,
    models: dict[str, tuple[np.ndarray, np.ndarray, int]],
    visible: dict[int, dict[str, int]] | None = None,
) -> dict[str, ClassScore]:
    """Scores per class of ``detections`` (a detections document as a dict) against
    ``truth`` (the recording's annotations.json as a dict). ``models``: class label ->
    (bounding-box centre, symmetries (G, 4, 4), :func:`distinct_axis`); ``visible``: frame ->
    class label -> visible true instances (default: every true instance of the frame)."""
    true_frames = {f["index"]: _poses(f) for f in truth["frames"]}
    out = {label: ClassScore(label) for label in models}
    for frame in detections["frames"]:
        i = frame["index"]
        est_all, true_all = _poses(frame), true_frames.get(i, [])
        for label, (centre, symmetries, axis) in models.items():
            est = [T for lab, T in est_all if lab == label]
            tru = [T for lab, T in true_all if lab == label]
            score = out[label]
            seen = len(tru) if visible is None else visible.get(i, {}).get(label, 0)
            score.visible += min(seen, len(tru))
            if not est or not tru:
                score.unmatched += len(est)
                continue
            c_est = np.array([T[:3, :3] @ centre + T[:3, 3] for T in est])
            c_true = np.array([T[:3, :3] @ centre + T[:3, 3] for T in tru])
            cost = np.linalg.norm(c_est[:, None] - c_true[None], axis=-1)
            rows, cols = linear_sum_assignment(cost)
            score.unmatched += len(est) - len(rows)
            near = 0
            for r, c in zip(rows, cols, strict=True):
                Re, Rt = est[r][:3, :3], tru[c][:3, :3]
                score.translation.append(float(cost[r, c]))
                score.rotation.append(min(_angle(Re @ g[:3, :3], Rt) for g in symmetries))
                if Re[:, axis] @ Rt[:, axis] < 0:
                    score.turned_over.append(i)
                near += cost[r, c] <= NEAR
            score.covered += min(near, seen)
    return out


def recording_models(furniture: str) -> dict[str, tuple[np.ndarray, np.ndarray, int]]:
    """The ``models`` argument of :func:`compare` for a bundled furniture."""
    from .objects import furniture_models

    out = {}
    for m in furniture_models(furniture).values():
        centre = (m.points.min(0) + m.points.max(0)) / 2
        out.setdefault(m.label, (centre, m.symmetries, distinct_axis(m.points)))
    return out


def visible_instances(recording) -> dict[int, dict[str, int]] | None:
    """Frame -> class label -> true instances with at least :data:`VISIBLE_PIXELS` depth
    pixels in the recording's instance masks; None when it has none."""
    from foonkit.io.recording import Recording

    rec = recording if isinstance(recording, Recording) else Recording(recording)
    if not rec.has_instances:
        return None
    parts = rec.instance_parts()
    out: dict[int, dict[str, int]] = {}
    for i in range(len(rec)):
        ids = rec.instance_mask(i)[rec.depth_raw(i) > 0]
        counts = np.bincount(ids.ravel(), minlength=256)
        row: dict[str, int] = {}
        for k, part in parts.items():
            if counts[k] >= VISIBLE_PIXELS:
                label = part.split("#")[0]
                row[label] = row.get(label, 0) + 1
        out[i] = row
    return out
