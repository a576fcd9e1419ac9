"""Part instances from class masks, and their numbers over a recording.

Legs look alike, so the pose network needs one mask per leg. At inference a class mask is
split into connected components whose neighbouring pixels also agree in depth (two legs that
touch in the image but lie at different distances come apart), tiny pieces are dropped, and
so are pieces that are the mask spilling onto the background (:func:`drop_bleed`);
:mod:`.tracker` follows the instances from frame to frame. ``instances_from_truth`` recovers
instance masks of recordings made before ``foonkit synth`` wrote them, from the class masks
and the true poses (evaluation).
"""

from __future__ import annotations

import numpy as np

#: Neighbouring pixels further apart in depth than this belong to different instances (m).
DEPTH_STEP = 0.02
#: Pieces smaller than this many pixels are dropped (a leg end peeking out behind the hand).
MIN_PIECE = 24
#: A piece with this share of its pixels within BLEED_PIXELS of, and BLEED_STEP metres behind,
#: another piece of the part masks is the mask spilling onto the background (:func:`drop_bleed`).
BLEED_SHARE = 0.7
BLEED_PIXELS = 5
BLEED_STEP = 0.03


def _depth_components(valid: np.ndarray, depth: np.ndarray) -> tuple[int, np.ndarray]:
    """Connected components of the ``valid`` pixels (H x W bool, all with depth), where two
    4-neighbours are connected only when their depths differ by less than :data:`DEPTH_STEP`
    (plus 2 % of the depth): the number of components and each valid pixel's component (in
    the order of ``np.nonzero(valid)``)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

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
    return connected_components(graph, directed=False)


def split_instances(
    class_mask: np.ndarray, depth: np.ndarray, min_pixels: int = MIN_PIECE
) -> list[np.ndarray]:
    """Boolean masks of the instances in ``class_mask`` (H x W bool): connected components of
    its pixels with depth, where two 4-neighbours are connected only when their depths differ
    by less than :data:`DEPTH_STEP` (plus 2 % of the depth); largest first."""
    valid = class_mask & (depth > 0)
    if not valid.any():
        return []
    count, labels = _depth_components(valid, depth)
    sizes = np.bincount(labels, minlength=count)
    out = []
    for k in np.argsort(-sizes, kind="stable"):
        if sizes[k] < min_pixels:
            break
        m = np.zeros(valid.shape, dtype=bool)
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
