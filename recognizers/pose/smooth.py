"""Per-frame poses of one part over a recording: a consistent symmetric representative, outliers
dropped, a weighted average over a short window, and the frames between good estimates filled.

For a part with symmetries (a square leg, a table top that looks the same upside down) the
network may report any of the equivalent rotations ``T @ g``. :func:`representatives` picks one
per estimate so that the part turns as little as possible over the whole track (a shortest path
over the symmetry group, frame to frame): a part lying still never jumps between its symmetric
poses, and a part turned over (the table top flipped) comes out turned over, as long as some
estimates see it on the way. :func:`smooth` averages neighbours that agree, :func:`fill_gaps`
holds or interpolates a pose through frames without a good estimate, at a lowered confidence.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from foonkit.geometry import interpolate

#: Estimates below this fraction of the track's median confidence are dropped.
CONFIDENCE_FRACTION = 0.5
#: A run of estimates further than this from the estimates around it, which agree, is an
#: outlier (metres), up to MAX_RUN estimates long.
JUMP = 0.05
MAX_RUN = 4
#: Neighbours within this of an estimate are averaged with it (metres, degrees).
AGREE_M = 0.01
AGREE_DEG = 4.0
#: A filled frame's confidence: the nearest good estimate's, times HELD, halved every
#: HALF_LIFE seconds away from it.
HELD = 0.5
HALF_LIFE = 2.0


@dataclass
class Estimate:
    frame: int
    T: np.ndarray  #: T_camera_part (4x4)
    confidence: float
    #: False: the pose failed verification and only its rotation is evidence (it takes part
    #: in :func:`representatives`, nothing else)
    good: bool = True


def angle_deg(Ra: np.ndarray, Rb: np.ndarray) -> float:
    """Degrees between two rotation matrices."""
    return float(np.degrees(np.arccos(np.clip((np.trace(Ra.T @ Rb) - 1) / 2, -1.0, 1.0))))


def choose_representative(T: np.ndarray, symmetries: np.ndarray, R_ref: np.ndarray) -> np.ndarray:
    """The equivalent pose ``T @ g`` whose rotation is nearest ``R_ref``."""
    best, best_angle = T, np.inf
    for g in symmetries:
        Tg = T @ g
        angle = angle_deg(R_ref, Tg[:3, :3])
        if angle < best_angle - 1e-9:
            best, best_angle = Tg, angle
    return best


def _angles(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """(len(A), len(B)) degrees between the rotations of two stacks of (3, 3) matrices."""
    cos = (np.einsum("aji,bji->ab", A, B) - 1) / 2
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def representatives(
    estimates: list[Estimate], symmetries: np.ndarray, R_start: np.ndarray | None
) -> list[Estimate]:
    """The estimates (in frame order) with the representatives ``T @ g`` that minimise the
    total rotation along the track: the angle from ``R_start`` to the first (the world axes,
    when the camera pose is known; None: the first as reported) plus the angles between
    consecutive estimates, minimised over every choice of ``g`` per estimate (Viterbi over the
    symmetry group). A single wrong rotation cannot turn the rest of the track over, since
    every choice for the estimates after it stays open; returns new estimates."""
    if not estimates or len(symmetries) <= 1:
        return list(estimates)
    G = symmetries[:, :3, :3]
    reps = [np.einsum("ij,gjk->gik", e.T[:3, :3], G) for e in estimates]  # (G, 3, 3) each
    cost = (
        _angles(R_start[None], reps[0])[0] if R_start is not None else np.zeros(len(G))
    ) + np.arange(len(G)) * 1e-9  # ties: the reported rotation (g = identity) first
    back = []
    for prev, cur in zip(reps, reps[1:], strict=False):
        step = cost[:, None] + _angles(prev, cur)
        back.append(np.argmin(step, axis=0))
        cost = step.min(axis=0)
    g = [int(np.argmin(cost))]
    for b in reversed(back):
        g.append(int(b[g[-1]]))
    g.reverse()
    return [
        Estimate(e.frame, e.T @ symmetries[k], e.confidence, e.good)
        for e, k in zip(estimates, g, strict=True)
    ]


def reject_outliers(estimates: list[Estimate]) -> list[Estimate]:
    """Drop estimates with a low confidence, and runs of up to :data:`MAX_RUN` estimates that
    jump away from the estimates before and after them while those two agree (a part lying
    still does not leave for a few frames and come back)."""
    if not estimates:
        return []
    median = float(np.median([e.confidence for e in estimates]))
    kept = [e for e in estimates if e.confidence >= CONFIDENCE_FRACTION * median]
    for run in range(1, MAX_RUN + 1):
        out: list[Estimate] = []
        k = 0
        while k < len(kept):
            if out and k + run < len(kept):
                a, b = out[-1].T[:3, 3], kept[k + run].T[:3, 3]
                gap = max(kept[k + run].frame - out[-1].frame, 1)
                if np.linalg.norm(a - b) < JUMP * gap / 2 and all(
                    min(np.linalg.norm(e.T[:3, 3] - a), np.linalg.norm(e.T[:3, 3] - b)) > JUMP
                    for e in kept[k : k + run]
                ):
                    k += run
                    continue
            out.append(kept[k])
            k += 1
        kept = out
    return kept


def smooth(estimates: list[Estimate], symmetries: np.ndarray, window: int = 2) -> list[Estimate]:
    """Confidence-weighted average over ``window`` frames each side (triangular weights) of
    the neighbours that agree with the centre (within :data:`AGREE_M` and :data:`AGREE_DEG`,
    after aligning their representatives to the centre's): estimation noise averages out
    while the part stands still, and a part that moves (a leg turned into its hole) is not
    dragged back towards where it was."""
    out = []
    for e in estimates:
        members, Ts = [], []
        for o in estimates:
            if abs(o.frame - e.frame) > window:
                continue
            T = choose_representative(o.T, symmetries, e.T[:3, :3])
            if (
                np.linalg.norm(T[:3, 3] - e.T[:3, 3]) <= AGREE_M
                and angle_deg(e.T[:3, :3], T[:3, :3]) <= AGREE_DEG
            ):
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


def fill_gaps(
    estimates: list[Estimate], frames: list[int], fps: float
) -> tuple[dict[int, Estimate], set[int]]:
    """Poses for every frame of ``frames``: the good estimate where there is one; between two
    the pose interpolated between them (linear in translation, the shorter rotation between
    their representatives, which :func:`representatives` chose along the part's motion);
    before the first and after the last, that pose held. A filled frame's confidence is the
    nearer estimate's times :data:`HELD`, halved every :data:`HALF_LIFE` seconds from it.
    Returns the poses by frame and the set of filled frames (the caller checks them against
    the image: a part that was carried away is not where it was held)."""
    good = sorted((e for e in estimates if e.good), key=lambda e: e.frame)
    out: dict[int, Estimate] = {}
    filled: set[int] = set()
    if not good:
        return out, filled
    at = {e.frame: e for e in good}
    k = 0
    for f in sorted(frames):
        if f in at:
            out[f] = at[f]
            continue
        while k + 1 < len(good) and good[k + 1].frame < f:
            k += 1
        before = good[k] if good[k].frame < f else None
        after = next((e for e in good[k : k + 2] if e.frame > f), None)
        if before is not None and after is not None:
            s = (f - before.frame) / (after.frame - before.frame)
            T = interpolate(before.T, after.T, s)
            near = before if s <= 0.5 else after
        else:
            near = before or after
            T = near.T.copy()
        gap = abs(f - near.frame)
        confidence = near.confidence * HELD * 0.5 ** (gap / fps / HALF_LIFE)
        out[f] = Estimate(f, T, confidence)
        filled.add(f)
    return out, filled
