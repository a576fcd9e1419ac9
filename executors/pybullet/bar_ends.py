"""Where a bar (a leg) lies along its own axis, from the ends the setup camera sees.

A pose estimate of a bar is good across its axis and in orientation (a few tenths of a
millimetre and of a degree on the cell's frames) but can be centimetres off *along* it: the
fit slides along a long, uniform box when an end is hidden or its mask is cut short. Along the
axis the image fixes the bar only at an end that is *free*: one the camera sees end, with
nothing that could hide or continue it beyond. So:

1. the bar's points are the pixels of its class mask that lie on its estimated box (within
   :data:`MARGIN` of its section, away from its axis by at least half the section, so that a
   thin tip such as a leg's screw does not count), in pieces of the mask that lie mostly on
   the box (the two pieces the fingers of a gripper cut a held leg into are both the bar's),
   without points inside the box of another estimated part, and with the pixels next to a
   depth edge that the mask cleaning cut away;
2. its two ends are the extreme points along the axis; an end is free when the pixels just
   beyond it in the image (in the bar's width) are, for at most :data:`OCCLUDED_MAX` of them,
   the robot, a surface nearer than the end, a surface that continues the bar's section, or
   a part touching it; pixels without depth (nothing there) and the bench at the foot of a
   bar lying on it leave it free;
3. a free end places the bar (both: their mean when they agree within :data:`AGREE`); with
   none, the position along the axis is not known from this image
   (:meth:`BarEnds.shift` returns None) and the caller takes it from what it knows (where
   the robot put or holds the bar).

The geometry of the bar comes from its mesh (:class:`BarShape`): the range along the axis
where it has its full section, and the thin tips beyond it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: A point is on the bar's box when it is within this of the box's section (m).
MARGIN = 0.003
#: Points are looked for this far beyond either end of the estimated box (m): estimates are
#: off along the axis by up to a few centimetres.
WINDOW = 0.08
#: A piece of the class mask is the bar's when at least this fraction of it lies on the box.
PIECE_ON_BOX = 0.5
#: Points within this of an end along the axis are that end's band (m) ...
BAND = 0.004
#: ... and the pixels up to this many beyond the band in the image are what lies beyond it.
RING = 4
#: A part within this in depth of an end, beyond it in the image, touches it (m).
CONTACT = 0.02
#: A surface nearer than an end by more than this hides what lies behind it (m).
NEARER = 0.005
#: An end is free when at most this fraction of the pixels beyond it hide or continue it ...
OCCLUDED_MAX = 0.5
#: ... and at least this many pixels lie beyond it.
RING_MIN = 5
#: Fewer points on the box than this: the bar's ends are not measured.
MIN_POINTS = 30
#: Two free ends agree when the positions they give are within this (m).
AGREE = 0.005
#: A bar's end rests on the bench when its lowest point is within this of the bench top (m).
RESTING = 0.014
#: Another estimate along the same line as the bar (axes within this angle, lines within one
#: section) is the same bar twice, and does not take the bar's points.
SAME_LINE_COS = float(np.cos(np.radians(10.0)))


@dataclass
class BarShape:
    """A bar's geometry in its part frame: the axis (index of the longest box side), the two
    section axes and half sizes, the range along the axis where the mesh has its full
    section (``body``), and the thin tip beyond each body end (length, half size)."""

    axis: int
    across: tuple[int, int]
    half: np.ndarray
    body: tuple[float, float]
    tips: tuple[tuple[float, float], tuple[float, float]]
    box_lo: np.ndarray
    box_hi: np.ndarray

    @classmethod
    def of(cls, vertices: np.ndarray) -> BarShape:
        v = np.asarray(vertices, dtype=float)
        lo, hi = v.min(axis=0), v.max(axis=0)
        size = hi - lo
        axis = int(np.argmax(size))
        across = tuple(int(k) for k in range(3) if k != axis)
        centre = (lo + hi) / 2.0
        half = size[list(across)] / 2.0
        section = np.max(np.abs(v[:, across] - centre[list(across)]) / half, axis=1)
        full = v[section >= 0.5, axis]
        body = (float(full.min()), float(full.max()))
        radial = np.max(np.abs(v[:, across] - centre[list(across)]), axis=1)
        below, above = v[:, axis] < body[0] - 1e-9, v[:, axis] > body[1] + 1e-9
        tips = (
            (body[0] - float(lo[axis]), float(radial[below].max()) if below.any() else 0.0),
            (float(hi[axis]) - body[1], float(radial[above].max()) if above.any() else 0.0),
        )
        return cls(axis, across, half, body, tips, lo, hi)

    @property
    def centre(self) -> np.ndarray:
        return (self.box_lo + self.box_hi) / 2.0


@dataclass
class FrameView:
    """What the end test needs of one image (all H x W): ``points`` in the camera frame,
    ``depth`` (0: no reading), the robot's silhouette, ``part_like`` (pixels that can be a
    part: depth, not the robot, above the bench), ``bench_z`` (height of each point above the
    bench top), ``jumps`` (pixels beside a depth edge), ``parts`` (the union of the cleaned
    part masks of every class) and ``K``."""

    points: np.ndarray
    depth: np.ndarray
    robot: np.ndarray
    part_like: np.ndarray
    bench_z: np.ndarray
    jumps: np.ndarray
    parts: np.ndarray
    K: np.ndarray

    def crop(self, y0: int, y1: int, x0: int, x1: int) -> FrameView:
        """The rows ``y0:y1`` and columns ``x0:x1`` (``K`` moved with them)."""
        K = self.K.copy()
        K[0, 2] -= x0
        K[1, 2] -= y0
        box = (slice(y0, y1), slice(x0, x1))
        return FrameView(
            self.points[box], self.depth[box], self.robot[box], self.part_like[box],
            self.bench_z[box], self.jumps[box], self.parts[box], K,
        )  # fmt: skip


@dataclass
class BarEnds:
    """The bar's observed ends as points on its axis line (camera frame) and whether each is
    free; ``line`` is (a point, the unit direction) of the estimate's axis."""

    line: tuple[np.ndarray, np.ndarray]
    ends: tuple[np.ndarray, np.ndarray]
    free: tuple[bool, bool]
    points: int

    def shift(self, T_camera_part: np.ndarray, shape: BarShape) -> tuple[float | None, str]:
        """(how far to move ``T_camera_part`` along its own axis so that its body ends lie on
        the free observed ends, or None when no end is free; which ends gave it)."""
        axis = T_camera_part[:3, shape.axis]
        origin = T_camera_part[:3, 3]
        s = [float((e - origin) @ axis) for e in self.ends]
        order = np.argsort(s)
        s_sorted = [s[k] for k in order]
        free = [self.free[k] for k in order]
        shifts = [s_sorted[0] - shape.body[0], s_sorted[1] - shape.body[1]]
        if free[0] and free[1]:
            if abs(shifts[0] - shifts[1]) <= AGREE:
                return (shifts[0] + shifts[1]) / 2.0, "both ends"
            # one end is longer than the bar allows: something the mask took is not the bar
            k = int(np.argmin(np.abs(shifts)))
            return shifts[k], "the end nearer the estimate"
        if free[0]:
            return shifts[0], "one end"
        if free[1]:
            return shifts[1], "one end"
        return None, "no free end"


def along(T_camera_part: np.ndarray, shape: BarShape, shift: float) -> np.ndarray:
    """``T_camera_part`` moved by ``shift`` along its own axis."""
    out = np.array(T_camera_part, dtype=float)
    out[:3, 3] += shift * out[:3, shape.axis]
    return out


def _local(T_camera_part: np.ndarray, points: np.ndarray) -> np.ndarray:
    R, t = T_camera_part[:3, :3], T_camera_part[:3, 3]
    return (points - t) @ R


def _inside_box(T_camera_part, lo, hi, points, margin: float) -> np.ndarray:
    q = _local(T_camera_part, points)
    return np.all((q >= lo - margin) & (q <= hi + margin), axis=-1)


def _same_line(T_a, shape: BarShape, T_b, shape_b: BarShape) -> bool:
    a, b = T_a[:3, shape.axis], T_b[:3, shape_b.axis]
    if abs(float(a @ b)) < SAME_LINE_COS:
        return False
    ca = T_a[:3, :3] @ shape.centre + T_a[:3, 3]
    cb = T_b[:3, :3] @ shape_b.centre + T_b[:3, 3]
    off = cb - ca
    return float(np.linalg.norm(off - (off @ a) * a)) < 2.0 * float(shape.half.max())


def measure_ends(
    T_camera_part: np.ndarray,
    shape: BarShape,
    view: FrameView,
    class_mask: np.ndarray,
    raw_class_mask: np.ndarray,
    others: list[tuple[np.ndarray, object]] = (),
) -> BarEnds | None:
    """The ends of the bar estimated at ``T_camera_part`` in one image (see the module
    docstring), or None when too few of its points are seen. ``class_mask``: the cleaned
    mask of its class; ``raw_class_mask``: the segmenter's; ``others``: (pose, shape) of the
    other estimated parts (shape a :class:`BarShape`, or (box lo, box hi) for other parts)."""
    from scipy import ndimage

    window = _window(T_camera_part, shape, view)
    if window is None:
        return None
    y0, y1, x0, x1 = window
    view = view.crop(y0, y1, x0, x1)
    class_mask, raw_class_mask = class_mask[y0:y1, x0:x1], raw_class_mask[y0:y1, x0:x1]
    local = _local(T_camera_part, view.points)
    i, j = shape.across
    k = shape.axis
    c = shape.centre
    radial = np.maximum(np.abs(local[..., i] - c[i]), np.abs(local[..., j] - c[j]))
    section = shape.half.min()
    on_box = (
        (radial <= shape.half.max() + MARGIN)
        & (radial >= 0.5 * section)
        & (local[..., k] >= shape.body[0] - WINDOW)
        & (local[..., k] <= shape.body[1] + WINDOW)
        & view.part_like
    )
    for T_other, other in others:
        if isinstance(other, BarShape):
            if _same_line(T_camera_part, shape, T_other, other):
                continue
            lo, hi = other.box_lo, other.box_hi
        else:
            lo, hi = other
        on_box &= ~_inside_box(T_other, lo, hi, view.points, 0.002)
    pieces, count = ndimage.label(class_mask)
    if count == 0:
        return None
    totals = np.bincount(pieces.ravel(), minlength=count + 1)
    inside = np.bincount(pieces[on_box & class_mask], minlength=count + 1)
    mine_ids = np.nonzero((inside >= PIECE_ON_BOX * np.maximum(totals, 1)) & (totals > 0))[0]
    mine_ids = mine_ids[mine_ids > 0]
    mine = np.isin(pieces, mine_ids)
    # the pixels beside a depth edge that the cleaning cut off the bar's own pieces
    edge = view.jumps & raw_class_mask & ndimage.binary_dilation(mine, iterations=3)
    own = on_box & (mine | edge)
    if int(own.sum()) < MIN_POINTS:
        return None
    s = local[..., k]
    values = s[own]
    ends_s = (float(values.min()), float(values.max()))
    axis = T_camera_part[:3, k]
    origin = T_camera_part[:3, :3] @ c + T_camera_part[:3, 3]
    origin = origin - ((origin - T_camera_part[:3, 3]) @ axis) * axis  # on the axis, at s = 0
    ends, free = [], []
    for end, sign, (tip_len, tip_rad) in (
        (ends_s[0], -1.0, shape.tips[0]),
        (ends_s[1], 1.0, shape.tips[1]),
    ):
        point = T_camera_part[:3, :3] @ np.where(np.arange(3) == k, end, c) + T_camera_part[:3, 3]
        ends.append(point)
        band = own & (np.abs(s - end) <= BAND)
        free.append(
            _end_is_free(
                band, own, point, sign * axis, view, local, radial, s, end, sign,
                shape.half.max(), tip_len, tip_rad,
            )
        )  # fmt: skip
    return BarEnds((origin, axis), (ends[0], ends[1]), (free[0], free[1]), int(own.sum()))


def _window(T_camera_part, shape: BarShape, view: FrameView):
    """(y0, y1, x0, x1): the part of the image where the bar's points can lie (its box
    stretched by :data:`WINDOW` along the axis, projected, with room for the end tests
    around it); the whole image when the box reaches behind the camera; None when it lies
    outside the image."""
    H, W = view.depth.shape
    lo, hi = shape.box_lo.copy(), shape.box_hi.copy()
    lo[shape.axis] = shape.body[0] - WINDOW
    hi[shape.axis] = shape.body[1] + WINDOW
    for a in shape.across:
        lo[a] -= MARGIN
        hi[a] += MARGIN
    corners = np.array([[(lo, hi)[b >> a & 1][a] for a in range(3)] for b in range(8)])
    points = corners @ T_camera_part[:3, :3].T + T_camera_part[:3, 3]
    if (points[:, 2] <= 1e-3).any():
        return 0, H, 0, W
    uv = (points @ view.K.T)[:, :2] / points[:, 2:3]
    pad = RING + 4
    x0, y0 = (int(np.floor(v)) - pad for v in uv.min(axis=0))
    x1, y1 = (int(np.ceil(v)) + pad + 1 for v in uv.max(axis=0))
    x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, W), min(y1, H)
    if x1 <= x0 or y1 <= y0:
        return None
    return y0, y1, x0, x1


def _project(K, p) -> np.ndarray:
    return np.array([K[0, 0] * p[0] / p[2] + K[0, 2], K[1, 1] * p[1] / p[2] + K[1, 2]])


def _end_is_free(
    band, own, point, outward, view: FrameView, local, radial, s, end, sign, half, tip_len, tip_rad
) -> bool:
    """Whether nothing hides or continues the bar beyond its end at ``point`` (see the module
    docstring): the pixels within :data:`RING` of the end's band, beyond it along the image
    of the axis and within the band's width."""
    from scipy import ndimage

    if not band.any() or point[2] <= 0:
        return False
    H, W = band.shape
    e0 = _project(view.K, point)
    tip = point + 0.01 * outward
    if tip[2] <= 0:
        return False
    direction = _project(view.K, tip) - e0
    norm = float(np.linalg.norm(direction))
    if norm < 1e-9:  # the axis points at the camera: the end is a face, seen or hidden whole
        return False
    direction /= norm
    normal = np.array([-direction[1], direction[0]])
    ys, xs = np.nonzero(band)
    width = float(np.abs((xs - e0[0]) * normal[0] + (ys - e0[1]) * normal[1]).max()) + 0.5
    ring = ndimage.binary_dilation(band, iterations=RING) & ~own
    ry, rx = np.nonzero(ring)
    beyond = ((rx - e0[0]) * direction[0] + (ry - e0[1]) * direction[1] > 0.5) & (
        np.abs((rx - e0[0]) * normal[0] + (ry - e0[1]) * normal[1]) <= width
    )
    ry, rx = ry[beyond], rx[beyond]
    # a ring cut by the image border: what lies beyond is not seen
    if ys.min() < RING or xs.min() < RING or ys.max() >= H - RING or xs.max() >= W - RING:
        return False
    end_depth = float(np.median(view.depth[band]))
    resting = float(view.bench_z[band].min()) <= RESTING
    depth = view.depth[ry, rx]
    beyond_by = (s[ry, rx] - end) * sign
    r = radial[ry, rx]
    itself = (r <= tip_rad + MARGIN) & (beyond_by <= tip_len + MARGIN) & (depth > 0)
    robot = view.robot[ry, rx]
    void = (depth <= 0) & ~robot
    nearer = (depth > 0) & (depth < end_depth - NEARER)
    continues = (depth > 0) & (r <= half + MARGIN) & (view.part_like[ry, rx] | ~resting)
    touching = view.parts[ry, rx] & (np.abs(depth - end_depth) < CONTACT)
    occluded = robot | (~void & (nearer | continues | touching))
    counted = ~itself
    n = int(counted.sum())
    if n < RING_MIN:
        return False
    return int((occluded & counted).sum()) <= OCCLUDED_MAX * n
