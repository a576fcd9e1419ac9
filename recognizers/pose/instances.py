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


@dataclass
class Track:
    number: int
    position: np.ndarray  #: last estimated centre of the model in the camera frame
    last_frame: int
    history: list = field(default_factory=list)  #: (frame, index into that frame's items)


class InstanceTracker:
    """Numbers of the instances of one class over a recording (see the module docstring).

    ``assign(frame, centres, anchor)`` takes the estimated model centres (camera frame) of the
    instances seen in a frame and returns their numbers. A detection joins the track whose
    last centre is nearest, within ``gate`` metres (tracks unseen for a while get a wider
    gate); when the class already has all its instances, an unmatched detection takes the
    nearest unmatched track; otherwise it starts a track with the lowest free number.
    """

    def __init__(self, count: int, gate: float = 0.12) -> None:
        self.count, self.gate = count, gate
        self.tracks: list[Track] = []

    def assign(self, frame: int, centres: np.ndarray, anchor: np.ndarray | None) -> list[int]:
        centres = np.asarray(centres, dtype=float).reshape(-1, 3)
        numbers = [0] * len(centres)
        if len(centres) == 0:
            return numbers
        free = list(range(len(centres)))
        if self.tracks:
            cost = np.array(
                [[np.linalg.norm(c - t.position) for t in self.tracks] for c in centres]
            )
            gates = np.array(
                [self.gate * (1 + 0.5 * min(frame - t.last_frame - 1, 6)) for t in self.tracks]
            )
            rows, cols = linear_sum_assignment(np.where(cost <= gates, cost, 1e6))
            for r, c in zip(rows, cols, strict=True):
                if cost[r, c] <= gates[c]:
                    numbers[r] = self.tracks[c].number
                    self.tracks[c].position = centres[r]
                    self.tracks[c].last_frame = frame
                    free.remove(r)
        # when every instance already has a track, a detection far from all of them is one
        # that reappeared (after an occlusion or a fast move): it takes the nearest free track
        if free and len(self.tracks) >= self.count:
            used = {n for n in numbers if n}
            for i in list(free):
                spare = [t for t in self.tracks if t.number not in used]
                if not spare:
                    break
                t = min(spare, key=lambda t: float(np.linalg.norm(centres[i] - t.position)))
                numbers[i] = t.number
                t.position, t.last_frame = centres[i], frame
                used.add(t.number)
                free.remove(i)
        if free:
            if anchor is not None:
                free.sort(key=lambda i: float(np.linalg.norm(centres[i] - anchor)))
            taken = {t.number for t in self.tracks}
            for i in free:
                n = next(k for k in range(1, 10_000) if k not in taken)
                taken.add(n)
                numbers[i] = n
                self.tracks.append(Track(n, centres[i], frame))
        return numbers
