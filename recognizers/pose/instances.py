"""Part instances from class masks, and their numbers over a recording.

Legs look alike, so the pose network needs one mask per leg. At inference a class mask is
split into connected components whose neighbouring pixels also agree in depth (two legs that
touch in the image but lie at different distances come apart), tiny pieces are dropped, and
:class:`InstanceTracker` follows the instances from frame to frame by their estimated poses.

Numbering keeps the convention of ``foonkit build`` and the furniture's parts.json: when a
class first shows its instances, they are numbered by their distance to the anchor part (the
table top), nearest first -- the order in which the bundled scenes lay the legs out -- and a
track keeps its number for the whole recording; an instance that appears later takes the
lowest free number. ``instances_from_truth`` recovers instance masks of recordings made
before ``foonkit synth`` wrote them, from the class masks and the true poses (evaluation).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linear_sum_assignment

#: Neighbouring pixels further apart in depth than this belong to different instances (m).
DEPTH_STEP = 0.02
#: Pieces smaller than this many pixels are dropped (a leg end peeking out behind the hand).
MIN_PIECE = 24
#: A piece with this share of its pixels within BLEED_PIXELS of, and BLEED_STEP metres behind,
#: another piece of the part masks is the mask spilling onto the background (:func:`drop_bleed`).
BLEED_SHARE = 0.7
BLEED_PIXELS = 5
BLEED_STEP = 0.03


def split_instances(
    class_mask: np.ndarray, depth: np.ndarray, min_pixels: int = MIN_PIECE
) -> list[np.ndarray]:
    """Boolean masks of the instances in ``class_mask`` (H x W bool): connected components of
    its pixels with depth, where two 4-neighbours are connected only when their depths differ
    by less than :data:`DEPTH_STEP` (plus 2 % of the depth); largest first."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    valid = class_mask & (depth > 0)
    if not valid.any():
        return []
    H, W = valid.shape
    ids = np.full((H, W), -1, dtype=np.int64)
    ids[valid] = np.arange(int(valid.sum()))
    rows, cols = [], []
    for a, b, za, zb in (
        (ids[:, :-1], ids[:, 1:], depth[:, :-1], depth[:, 1:]),
        (ids[:-1, :], ids[1:, :], depth[:-1, :], depth[1:, :]),
    ):
        ok = (a >= 0) & (b >= 0) & (np.abs(za - zb) < DEPTH_STEP + 0.02 * za)
        rows.append(a[ok])
        cols.append(b[ok])
    r, c = np.concatenate(rows), np.concatenate(cols)
    n = int(valid.sum())
    graph = coo_matrix((np.ones(len(r), dtype=np.int8), (r, c)), shape=(n, n))
    count, labels = connected_components(graph, directed=False)
    sizes = np.bincount(labels, minlength=count)
    out = []
    for k in np.argsort(-sizes, kind="stable"):
        if sizes[k] < min_pixels:
            break
        m = np.zeros((H, W), dtype=bool)
        m[valid] = labels == k
        out.append(m)
    return out


def instances_from_truth(
    class_mask: np.ndarray,
    depth: np.ndarray,
    K: np.ndarray,
    parts: list[tuple[str, int, np.ndarray, np.ndarray]],
) -> dict[str, np.ndarray]:
    """Instance masks from a class mask and the true poses: each pixel of class c goes to the
    part of class c whose model surface (``points`` in its frame, moved by ``T_camera_part``)
    is nearest to the pixel's back-projected point. ``parts``: (part id, class id,
    T_camera_part, model points)."""
    from scipy.spatial import cKDTree

    from .samples import backproject

    out: dict[str, np.ndarray] = {}
    by_class: dict[int, list] = {}
    for part in parts:
        by_class.setdefault(part[1], []).append(part)
    for cls, members in by_class.items():
        ys, xs = np.nonzero((class_mask == cls) & (depth > 0))
        if len(xs) == 0:
            continue
        pts = backproject(xs, ys, depth[ys, xs], K)
        dist = np.empty((len(members), len(xs)))
        for i, (_, _, T, model) in enumerate(members):
            surface = model @ T[:3, :3].T + T[:3, 3]
            dist[i] = cKDTree(surface).query(pts)[0]
        owner = dist.argmin(axis=0)
        for i, (part_id, *_rest) in enumerate(members):
            m = np.zeros(class_mask.shape, dtype=bool)
            sel = owner == i
            m[ys[sel], xs[sel]] = True
            if sel.any():
                out[part_id] = m
    return out


def behind_share(piece: np.ndarray, others: np.ndarray, depth: np.ndarray) -> float:
    """Share of ``piece``'s depth pixels that lie within :data:`BLEED_PIXELS` of a pixel of
    ``others`` (the other pieces of any part mask) that is more than :data:`BLEED_STEP`
    closer to the camera: a piece that is all such pixels is a band of background seen just
    past a part's outline, which a coarse mask labelled as part (see :func:`drop_bleed`)."""
    from scipy.ndimage import minimum_filter

    valid = piece & (depth > 0)
    count = int(valid.sum())
    if count == 0:
        return 0.0
    ys, xs = np.nonzero(valid)
    r = BLEED_PIXELS
    y0, y1 = max(ys.min() - r, 0), ys.max() + r + 1
    x0, x1 = max(xs.min() - r, 0), xs.max() + r + 1
    win = (slice(y0, y1), slice(x0, x1))
    near = np.where(others[win] & (depth[win] > 0), depth[win], np.inf)
    nearest = minimum_filter(near, size=2 * r + 1, mode="constant", cval=np.inf)
    behind = valid[win] & (depth[win] > nearest + BLEED_STEP)
    return float(behind.sum()) / count


def drop_bleed(
    pieces: list[np.ndarray], all_masks: np.ndarray, depth: np.ndarray
) -> list[np.ndarray]:
    """``pieces`` without those that are bleed: at least :data:`BLEED_SHARE` of their pixels
    just behind another piece of the part masks ``all_masks`` (:func:`behind_share`).

    A class mask predicted on a coarse grid and upsampled spills a few pixels past each
    part's outline; where the part stands in front of something far (the wall behind the
    bench, the floor), the spilled pixels lie at that far depth and the depth split makes
    them pieces of their own, which the network would turn into parts metres away."""
    return [p for p in pieces if behind_share(p, all_masks & ~p, depth) < BLEED_SHARE]


@dataclass
class Track:
    number: int
    position: np.ndarray  #: last centre of the instance (camera frame, metres)
    time: float  #: when it was last seen (seconds)
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))  #: metres per second


class InstanceTracker:
    """Numbers of the instances of one class over a recording (see the module docstring).

    ``assign(time, centres, anchor)`` takes the estimated centres (camera frame) of the
    instances seen at ``time`` (seconds) and returns their numbers, None for a detection no
    track may take. Each track predicts where its instance is now (last centre plus its
    recent velocity) and may take a detection within ``gate`` metres of that, plus the way
    a part can go at ``speed`` metres per second since the track was last seen, at most
    ``reach`` metres: identical parts (legs) keep their numbers through crossings and short
    losses, and a detection a hand could not have carried there is nobody's. The assignment
    is one-to-one and minimises the total distance. A detection no track takes starts a new
    one (the lowest free number) while the class has fewer tracks than instances and the
    detection may start one (``may_start``); otherwise it is dropped.
    """

    def __init__(
        self, count: int, gate: float = 0.05, speed: float = 1.0, reach: float = 0.6
    ) -> None:
        self.count, self.gate, self.speed, self.reach = count, gate, speed, reach
        self.tracks: list[Track] = []

    def _predict(self, track: Track, time: float) -> tuple[np.ndarray, float]:
        dt = max(time - track.time, 0.0)
        moved = track.velocity * min(dt, 0.5)
        return track.position + moved, min(self.gate + self.speed * dt, self.reach)

    def assign(
        self,
        time: float,
        centres,
        anchor: np.ndarray | None = None,
        may_start: list[bool] | None = None,
    ) -> list[int | None]:
        centres = np.asarray(centres, dtype=float).reshape(-1, 3)
        numbers: list[int | None] = [None] * len(centres)
        if len(centres) == 0:
            return numbers
        free = list(range(len(centres)))
        if self.tracks:
            predicted = [self._predict(t, time) for t in self.tracks]
            cost = np.array([[np.linalg.norm(c - p) for p, _ in predicted] for c in centres])
            gates = np.array([g for _, g in predicted])
            rows, cols = linear_sum_assignment(np.where(cost <= gates, cost, 1e6))
            for r, c in zip(rows, cols, strict=True):
                if cost[r, c] > gates[c]:
                    continue
                track = self.tracks[c]
                dt = time - track.time
                if 0 < dt <= 0.3:
                    v = (centres[r] - track.position) / dt
                    v = 0.5 * track.velocity + 0.5 * v
                    speed = float(np.linalg.norm(v))
                    track.velocity = v if speed <= self.speed else v * (self.speed / speed)
                else:
                    track.velocity = np.zeros(3)
                track.position, track.time = centres[r], time
                numbers[r] = track.number
                free.remove(r)
        starters = [i for i in free if may_start is None or may_start[i]]
        if starters and len(self.tracks) < self.count:
            if anchor is not None:
                starters.sort(key=lambda i: float(np.linalg.norm(centres[i] - anchor)))
            taken = {t.number for t in self.tracks}
            for i in starters[: self.count - len(self.tracks)]:
                n = next(k for k in range(1, 10_000) if k not in taken)
                taken.add(n)
                numbers[i] = n
                self.tracks.append(Track(n, centres[i], time))
        return numbers

    def match(self, time: float, centres, skip: set[int]) -> list[int | None]:
        """Numbers of the tracks (not in ``skip``) that ``centres`` fall within the gate of,
        one-to-one, nearest first, None for the rest; the tracks are left as they are (for
        estimates that are evidence of a part's rotation but not of where it is)."""
        centres = np.asarray(centres, dtype=float).reshape(-1, 3)
        numbers: list[int | None] = [None] * len(centres)
        tracks = [t for t in self.tracks if t.number not in skip]
        if not tracks or len(centres) == 0:
            return numbers
        predicted = [self._predict(t, time) for t in tracks]
        cost = np.array([[np.linalg.norm(c - p) for p, _ in predicted] for c in centres])
        gates = np.array([g for _, g in predicted])
        rows, cols = linear_sum_assignment(np.where(cost <= gates, cost, 1e6))
        for r, c in zip(rows, cols, strict=True):
            if cost[r, c] <= gates[c]:
                numbers[r] = tracks[c].number
        return numbers
