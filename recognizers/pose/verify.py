"""Does a pose explain the image? Render-and-compare checks of one estimate.

A predicted class mask is not a clean instance mask: upsampled from the recognizer's coarse
grid it bleeds a few pixels past a part's outline, onto the bench or the far wall behind it,
and some of its pieces are not the part at all. The network gives such a piece a pose (with
a confident score), so each estimate is checked against the depth image and the class mask:

* **fit**: the share of the piece's own 3-D points that lie on the model surface at the pose
  (within :data:`ON_SURFACE`);
* **coverage**: the model's points projected into the image at the pose, where the depth
  image sees them (their depth agrees with the observed one within :data:`DEPTH_TOLERANCE`),
  should fall in the class mask (dilated by :data:`MASK_SLACK` pixels for the coarse mask's
  outline); coverage is the share that does, among the points that are seen or that would
  hide what the camera sees (:data:`DEPTH_TOLERANCE` in front of the observed surface: the
  part cannot be there). Points behind the observed surface are occluded (by a hand, another
  part, or the part's own front) and count for nothing. A pixel without depth saw no surface
  within the sensor's range (the sky above the bench in the synthetic recordings): a point
  of the model there would hide that, so it counts against the pose. A patch of wall
  labelled "table top" gets a slab flush with the wall, most of which is wall the mask does
  not cover; a leg put into the middle of a table top is seen on the top, outside the leg
  mask.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: A point within this of the model surface is explained by it (metres).
ON_SURFACE = 0.015
#: Model and observed depth within this agree (metres).
DEPTH_TOLERANCE = 0.02
#: The class mask is dilated by this many pixels before the coverage test.
MASK_SLACK = 2


@dataclass
class Check:
    fit: float  #: share of the piece's points on the model surface
    coverage: float  #: share of the model's seen points inside the class mask
    seen: int  #: model points the depth image sees (or that would hide what it sees)
    explained: np.ndarray  #: (H, W) bool: the piece's pixels on the model surface

    def score(self) -> float:
        """A ranking of estimates of one class: explained pixels weighted by coverage."""
        return float(self.explained.sum()) * self.coverage


def dilate(mask: np.ndarray, pixels: int) -> np.ndarray:
    """``mask`` grown by ``pixels`` (a square neighbourhood)."""
    from scipy.ndimage import binary_dilation

    if pixels <= 0:
        return mask
    return binary_dilation(mask, structure=np.ones((3, 3), bool), iterations=pixels)


def on_surface(
    T_camera_part: np.ndarray, model_tree, pixels: np.ndarray, depth: np.ndarray, K: np.ndarray
) -> np.ndarray:
    """(H, W) bool: the ``pixels`` with depth whose 3-D points lie on the model surface
    (within :data:`ON_SURFACE`) at pose ``T_camera_part`` (``model_tree``: a ``cKDTree`` of
    the model's points in the part frame)."""
    from .samples import backproject

    out = np.zeros(depth.shape, dtype=bool)
    ys, xs = np.nonzero(pixels & (depth > 0))
    if len(xs):
        pts = backproject(xs, ys, depth[ys, xs], K)
        R, t = T_camera_part[:3, :3], T_camera_part[:3, 3]
        dist, _ = model_tree.query((pts - t) @ R)
        on = dist < ON_SURFACE
        out[ys[on], xs[on]] = True
    return out


#: A pose's silhouette is the pixels its model points fall in, closed over a square this many
#: pixels wide (:func:`render_depth`): the points lie about a centimetre apart.
SPLAT = 5
#: The rendered depth of a pixel is the nearest model point's within a square this many
#: pixels wide: randomly sampled points leave gaps on a face where only the points of the
#: face behind it fall.
NEAREST_WINDOW = 9


def render_depth(
    T_camera_part: np.ndarray, model_points: np.ndarray, shape: tuple[int, int], K: np.ndarray
) -> np.ndarray:
    """(H, W) float: the depth of the model's nearest surface at pose ``T_camera_part`` in
    each pixel (the nearest of its points within :data:`NEAREST_WINDOW` pixels), ``inf``
    outside its silhouette (the pixels its points fall in, closed over :data:`SPLAT` pixels:
    holes between the points are filled, the outline is not grown)."""
    from scipy.ndimage import binary_closing, minimum_filter

    H, W = shape
    X = model_points @ T_camera_part[:3, :3].T + T_camera_part[:3, 3]
    X = X[X[:, 2] > 1e-3]
    u = np.floor(K[0, 0] * X[:, 0] / X[:, 2] + K[0, 2] + 0.5).astype(np.int64)
    v = np.floor(K[1, 1] * X[:, 1] / X[:, 2] + K[1, 2] + 0.5).astype(np.int64)
    ok = (u >= 0) & (u < W) & (v >= 0) & (v < H)
    out = np.full((H, W), np.inf)
    if not ok.any():
        return out
    u, v, z = u[ok], v[ok], X[ok, 2]
    # the work is done on the box around the silhouette
    pad = max(SPLAT, NEAREST_WINDOW)
    x0, y0 = max(int(u.min()) - pad, 0), max(int(v.min()) - pad, 0)
    x1, y1 = min(int(u.max()) + pad + 1, W), min(int(v.max()) + pad + 1, H)
    zbuf = np.full((y1 - y0, x1 - x0), np.inf)
    np.minimum.at(zbuf, (v - y0, u - x0), z)
    square = np.ones((SPLAT, SPLAT), dtype=bool)
    silhouette = binary_closing(np.isfinite(zbuf), structure=square, border_value=0)
    near = minimum_filter(zbuf, size=NEAREST_WINDOW, mode="constant", cval=np.inf)
    out[y0:y1, x0:x1] = np.where(silhouette, near, np.inf)
    return out


def check_pose(
    T_camera_part: np.ndarray,
    model_points: np.ndarray,
    model_tree,
    piece: np.ndarray,
    class_mask_slack: np.ndarray,
    depth: np.ndarray,
    K: np.ndarray,
) -> Check:
    """Fit and coverage of a pose (see the module docstring). ``model_points``: (M, 3) in the
    part frame, ``model_tree`` their ``cKDTree``; ``piece`` the instance's pixels;
    ``class_mask_slack`` its class mask already dilated (:func:`dilate`); ``depth`` metres."""
    R, t = T_camera_part[:3, :3], T_camera_part[:3, 3]
    H, W = depth.shape
    # fit: the piece's own points against the model surface
    explained = on_surface(T_camera_part, model_tree, piece, depth, K)
    with_depth = int((piece & (depth > 0)).sum())
    fit = float(explained.sum()) / with_depth if with_depth else 0.0
    # coverage: the model projected into the image
    X = model_points @ R.T + t
    z = X[:, 2]
    front = z > 1e-3
    u = np.floor(K[0, 0] * X[front, 0] / z[front] + K[0, 2] + 0.5).astype(np.int64)
    v = np.floor(K[1, 1] * X[front, 1] / z[front] + K[1, 2] + 0.5).astype(np.int64)
    z = z[front]
    inside = (u >= 0) & (u < W) & (v >= 0) & (v < H)
    u, v, z = u[inside], v[inside], z[inside]
    d = depth[v, u]
    d = np.where(d > 0, d, np.inf)  # no depth: no surface within the sensor's range
    agree = np.abs(z - d) <= DEPTH_TOLERANCE
    hides = z < d - DEPTH_TOLERANCE
    seen = int(agree.sum() + hides.sum())
    covered = int((agree & class_mask_slack[v, u]).sum())
    coverage = covered / seen if seen else 0.0
    return Check(fit, coverage, seen, explained)


#: The points that fill a model stay this far inside its bounding box (metres): parts that
#: touch, estimated a few millimetres into each other, do not share space.
INSIDE_MARGIN = 0.005


def box_grid(lo: np.ndarray, hi: np.ndarray, per_axis: int = 6) -> np.ndarray:
    """(per_axis ** 3, 3) points filling the box ``lo``..``hi`` shrunk by
    :data:`INSIDE_MARGIN` on every side (a grid, corners included)."""
    lo, hi = lo + INSIDE_MARGIN, hi - INSIDE_MARGIN
    axes = [np.linspace(lo[k], hi[k], per_axis) for k in range(3)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)


def inside_share(
    volume: np.ndarray, T_a: np.ndarray, T_b: np.ndarray, lo: np.ndarray, hi: np.ndarray
) -> float:
    """Share of the points ``volume`` (part frame: points filling a model, :func:`box_grid`)
    of a model at pose ``T_a`` that lie inside the box ``lo``..``hi`` at pose ``T_b``: two
    solid parts cannot share space."""
    R = T_b[:3, :3].T @ T_a[:3, :3]
    t = T_b[:3, :3].T @ (T_a[:3, 3] - T_b[:3, 3])
    local = volume @ R.T + t
    inside = np.all((local >= lo) & (local <= hi), axis=1)
    return float(inside.mean()) if len(volume) else 0.0
