"""Per-frame poses of one part over a recording: a consistent symmetric representative,
outliers dropped by confidence and by disagreement with their neighbours, and a weighted
average over a short window.

For a part with symmetries (a square leg, the side-table top) the network may report any
of the equivalent rotations ``T @ g``; :func:`choose_representative` picks the one nearest a
reference rotation, so that averaging and the relative poses ``foonkit build`` computes see
one rotation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

#: Estimates below this fraction of the track's median confidence are dropped.
CONFIDENCE_FRACTION = 0.5
#: An estimate further than this from both neighbours (which agree) is an outlier (metres).
JUMP = 0.05
#: Neighbours within this of an estimate are averaged with it (metres, degrees).
AGREE_M = 0.01
AGREE_DEG = 4.0


@dataclass
class Estimate:
    frame: int
    T: np.ndarray  #: T_camera_part (4x4)
    confidence: float


def choose_representative(T: np.ndarray, symmetries: np.ndarray, R_ref: np.ndarray) -> np.ndarray:
    """The equivalent pose ``T @ g`` whose rotation is nearest ``R_ref``."""
    best, best_angle = T, np.inf
    for g in symmetries:
        Tg = T @ g
        R = R_ref.T @ Tg[:3, :3]
        angle = np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))
        if angle < best_angle - 1e-9:
            best, best_angle = Tg, angle
    return best


def follow_representative(
    estimates: list[Estimate], symmetries: np.ndarray, R_start: np.ndarray | None
) -> None:
    """Pick each estimate's representative nearest the one before (in place); the first one
    nearest ``R_start`` (the world axes, when the camera pose is known). A part turned over
    (the side-table top, a plain box, looks the same upside down) stays turned over as long
    as consecutive estimates are within 45 degrees of each other up to a symmetry."""
    if len(symmetries) <= 1 or not estimates:
        return
    R_ref = R_start if R_start is not None else estimates[0].T[:3, :3]
    for e in estimates:
        e.T = choose_representative(e.T, symmetries, R_ref)
        R_ref = e.T[:3, :3]


def reject_outliers(estimates: list[Estimate]) -> list[Estimate]:
    """Drop estimates with a low confidence and isolated jumps."""
    if not estimates:
        return []
    median = float(np.median([e.confidence for e in estimates]))
    kept = [e for e in estimates if e.confidence >= CONFIDENCE_FRACTION * median]
    out = []
    for i, e in enumerate(kept):
        if 0 < i < len(kept) - 1:
            a, b = kept[i - 1].T[:3, 3], kept[i + 1].T[:3, 3]
            p = e.T[:3, 3]
            gap = max(kept[i + 1].frame - kept[i - 1].frame, 1)
            if (
                np.linalg.norm(a - b) < JUMP * gap / 2
                and min(np.linalg.norm(p - a), np.linalg.norm(p - b)) > JUMP
            ):
                continue
        out.append(e)
    return out


def smooth(estimates: list[Estimate], symmetries: np.ndarray, window: int = 2) -> list[Estimate]:
    """Confidence-weighted average over ``window`` frames each side (triangular weights) of
    the neighbours that agree with the centre (within :data:`AGREE_M` and
    :data:`AGREE_DEG`, after aligning their representatives to the centre's): estimation
    noise averages out while the part stands still, and a part that moves (a leg turned into
    its hole) is not dragged back towards where it was."""
    out = []
    for e in estimates:
        members, Ts = [], []
        for o in estimates:
            if abs(o.frame - e.frame) > window:
                continue
            T = choose_representative(o.T, symmetries, e.T[:3, :3])
            R = e.T[:3, :3].T @ T[:3, :3]
            angle = np.degrees(np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1)))
            if np.linalg.norm(T[:3, 3] - e.T[:3, 3]) <= AGREE_M and angle <= AGREE_DEG:
                members.append(o)
                Ts.append(T)
        weights = np.array([o.confidence * (window + 1 - abs(o.frame - e.frame)) for o in members])
        t = np.average([T[:3, 3] for T in Ts], axis=0, weights=weights)
        quats = Rotation.from_matrix(np.stack([T[:3, :3] for T in Ts])).as_quat()
        q0 = quats[members.index(e)]
        quats = np.where((quats @ q0)[:, None] < 0, -quats, quats)
        q = np.average(quats, axis=0, weights=weights)
        T = np.eye(4)
        T[:3, :3] = Rotation.from_quat(q / np.linalg.norm(q)).as_matrix()
        T[:3, 3] = t
        out.append(Estimate(e.frame, T, e.confidence))
    return out
