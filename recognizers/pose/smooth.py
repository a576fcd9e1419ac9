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
    #: how much a weak estimate's rotation counts, 0..1: leaving it out of the track of
    #: representatives costs this times :data:`SKIP_DEG`
    weight: float = 1.0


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


#: Weights of the two costs of a track of symmetric representatives (degrees): how far the
#: part turns between estimates, and how much its turning rate changes (degrees a frame,
#: times the frames between): a part keeps still or keeps turning the way it turned.
TURN_WEIGHT = 1.0
RATE_WEIGHT = 1.0
#: A weak estimate may be left out of the track at this cost (degrees, times its weight), at
#: most MAX_SKIP in a row: a rotation the image gave little reason to trust cannot turn the
#: track over.
SKIP_DEG = 180.0
MAX_SKIP = 4


def _step(A: np.ndarray, B: np.ndarray, frames: float) -> tuple[np.ndarray, np.ndarray]:
    """Between the (G, 3, 3) representatives ``A`` of one estimate and ``B`` of a later one:
    the (G, G) angles (degrees) and (G, G, 3) turning rates (camera-frame rotation vectors,
    degrees a frame) of every pair."""
    rel = np.einsum("bij,akj->abik", B, A)  # B_b @ A_a^T
    rotvec = Rotation.from_matrix(rel.reshape(-1, 3, 3)).as_rotvec().reshape(len(A), len(B), 3)
    angle = np.degrees(np.linalg.norm(rotvec, axis=-1))
    return angle, np.degrees(rotvec) / max(frames, 1.0)


def representatives(
    estimates: list[Estimate],
    symmetries: np.ndarray,
    R_start: np.ndarray | None,
    prior: list[np.ndarray] | None = None,
) -> list[Estimate]:
    """The estimates (in frame order) with the representatives ``T @ g`` along which the part
    moves most plausibly: minimising, over every choice of ``g`` per estimate (Viterbi over
    pairs of symmetry elements), the angle from ``R_start`` to the first (the world axes,
    when the camera pose is known; None: the first as reported), plus for each step
    :data:`TURN_WEIGHT` times the angle turned and :data:`RATE_WEIGHT` times the change of
    the turning rate. A part lying still stays in one representative through any single
    wrong rotation, and a part turned over fast (a table top flipped in two seconds) keeps
    turning through the frames nobody saw. Weak estimates (``good=False``) may be left out
    (:data:`SKIP_DEG`, :data:`MAX_SKIP`). ``prior``: per estimate, (G,) further costs of
    its representatives (degrees; what other parts say, :func:`.pipeline._attachment_prior`).
    Returns new estimates, the left-out weak ones with their rotation as reported."""
    if not estimates or len(symmetries) <= 1:
        return list(estimates)
    G = symmetries[:, :3, :3]
    m, n = len(G), len(estimates)
    reps = [np.einsum("ij,gjk->gik", e.T[:3, :3], G) for e in estimates]
    frames = [e.frame for e in estimates]

    unary = [np.zeros(m) if prior is None else np.asarray(prior[k], float) for k in range(n)]

    def start(k: int) -> np.ndarray:
        """(G,) cost of estimate k's representatives as the first used."""
        first = np.zeros(m) if R_start is None else _step(R_start[None], reps[k], 1.0)[0][0]
        return first + unary[k] + np.arange(m) * 1e-6  # ties: g = identity first

    steps: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}

    def step(p: int, k: int):
        if (p, k) not in steps:
            steps[(p, k)] = _step(reps[p], reps[k], frames[k] - frames[p])
        return steps[(p, k)]

    def skipped(p: int, k: int) -> float | None:
        between = estimates[p + 1 : k]
        if len(between) > MAX_SKIP or any(e.good for e in between):
            return None
        return SKIP_DEG * sum(e.weight for e in between)

    # cost[k][p]: (G, G) over (g of p, g of k), the best path whose last two estimates used
    # are p and k; back[k][p]: (q, g of q) of the best one; p = -1: k is the first used.
    cost: list[dict[int, np.ndarray]] = []
    back: list[dict[int, tuple[np.ndarray, np.ndarray]]] = []
    for k in range(n):
        cost.append({})
        back.append({})
        lead = skipped(-1, k)
        if lead is not None:  # k is the first estimate used
            cost[k][-1] = np.tile(start(k)[None, :] + lead, (m, 1))
        for p in range(k - 1, -1, -1):
            skip = skipped(p, k)
            if skip is None:
                break
            angle, rate = step(p, k)
            gap = frames[k] - frames[p]
            best = np.full((m, m), np.inf)
            arg_q = np.full((m, m), -2, dtype=int)
            arg_i = np.zeros((m, m), dtype=int)
            for q, c in cost[p].items():
                if q == -1:  # p was the first: no turning rate before it
                    total = c[0][:, None] + np.zeros((m, m))
                    i = np.zeros((m, m), dtype=int)
                else:
                    _, rate_before = step(q, p)  # (G_q, G_p, 3)
                    change = np.linalg.norm(rate[None] - rate_before[:, :, None, :], axis=-1)
                    full = c[:, :, None] + RATE_WEIGHT * change * gap  # (G_q, G_p, G_k)
                    i = np.argmin(full, axis=0)
                    total = np.min(full, axis=0)
                better = total < best
                best = np.where(better, total, best)
                arg_q = np.where(better, q, arg_q)
                arg_i = np.where(better, i, arg_i)
            cost[k][p] = best + TURN_WEIGHT * angle + unary[k][None, :] + skip
            back[k][p] = (arg_q, arg_i)
    # the end: the last estimate used, and the weak ones after it skipped
    best_total, state = np.inf, None
    for k in range(n):
        tail = skipped(k, n)
        if tail is None:
            continue
        for p, c in cost[k].items():
            j, g = np.unravel_index(np.argmin(c), c.shape)
            if c[j, g] + tail < best_total:
                best_total, state = c[j, g] + tail, (k, p, int(j), int(g))
    chosen: dict[int, int] = {}
    k, p, j, g = state
    while True:
        chosen[k] = g
        if p == -1:
            break
        q_arr, i_arr = back[k][p]
        q, i = int(q_arr[j, g]), int(i_arr[j, g])
        k, p, g, j = p, q, j, i
    return [
        Estimate(e.frame, e.T @ symmetries[chosen[k]], e.confidence, e.good, e.weight)
        if k in chosen
        else e
        for k, e in enumerate(estimates)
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
