"""Where the executor's part poses come from: the setup camera, through a pose source.

A pose source returns ``T_camera_part`` for the parts the setup camera sees; the executor
takes them to the world frame with the camera's calibration ``T_world_camera``.

* :class:`SimulatedPoses`: the simulation's true poses as the camera would see them, with
  Gaussian noise on position (metres) and orientation (radians, as a random rotation
  vector) drawn from the executor's seeded generator.
* :class:`EstimatedPoses`: foonkit's recognizers on the setup camera's rendered RGB-D image
  of the cell, the chain the demonstration goes through: a segmenter (``hfswin``) gives part
  class masks, the masks are cleaned with what the robot knows of its cell (see
  :func:`clean_masks`), the pose estimator (``pose``) turns them into part instances with
  poses, and the instances are matched to the executor's part ids (see :func:`match_parts`).
  A leg is then placed along its axis by the ends the camera sees free (:mod:`.bar_ends`;
  with none, where the robot believes it is). A part the robot put down or holds is where
  the robot believes it is when something hides it (:data:`HIDDEN_FRACTION`) or when that
  explains the depth image better than the estimate (:meth:`EstimatedPoses.residuals`).
  Nothing of the simulation's part poses is used; a part the chain misses, or places where
  the part cannot be, fails the observation (:class:`ObservationFailed`).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import tempfile
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from ...errors import FoonkitError, InputError
from ...geometry import invert, pose_to_matrix, rotation_angle
from .bar_ends import BarEnds, BarShape, FrameView, along, measure_ends

#: Default noise of simulated observations: 2 mm and 0.5 degrees (standard deviations).
DEFAULT_NOISE = (0.002, float(np.radians(0.5)))
#: Mask cleaning: pixels whose point lies less than this above the bench top are the bench
#: (metres); parts lie on it, the thinnest 2 cm thick.
BENCH_CLEARANCE = 0.004
#: ... and pixels beyond the bench's footprint by more than this are not in the cell (m).
FOOTPRINT_MARGIN = 0.25
#: ... and pixels beside a jump in depth of more than this are cut away (m): two legs lying
#: side by side meet in the image only along such an occlusion edge.
DEPTH_EDGE = 0.005
#: ... and connected pieces smaller than this fraction of the image are dropped.
MIN_PIECE_FRACTION = 0.0008
#: A piece is one class when that class has this fraction of its labelled pixels ...
PIECE_MAJORITY = 0.7
#: ... and a piece with fewer than this fraction of its pixels labelled at all is dropped.
PIECE_SUPPORT = 0.15
#: A mask piece belongs to a class when its centre lies within half a part's box diagonal
#: plus this of where the robot believes a part of that class is (m).
PIECE_REACH = 0.05
#: An estimate is implausible when its centre is further than this from where the robot
#: believes the part is (it put it there, or holds it) (m) ...
EXPECTED_GATE = 0.06
#: ... or, at the first look, further than this beyond the farthest a placement within the
#: part's placement range in the scene puts its centre (m).
NOMINAL_MARGIN = 0.03


#: A part the robot is not holding is hidden when the robot's silhouette, or something
#: nearer to the camera, covers more than this fraction of the part's outline where the robot
#: put it; such a part is where the robot put it (the pose estimate of what is left in view
#: can be a centimetre off: the arm, or the leg it holds, in front of the upturned top hides
#: the edges that fix it along the bench).
HIDDEN_FRACTION = 0.15
#: ... "nearer" meaning by more than this in front of the part's box (m).
OCCLUDER_MARGIN = 0.01
#: A pose's disagreement with the depth image is clipped at this per pixel (m): a pixel
#: where the part is seen but the pose puts none, or the reverse, counts this much.
RESIDUAL_CLIP = 0.02
#: A piece of a bar-shaped class (a leg) is one bar when all but :data:`BAR_OUTLIERS` of its
#: points lie within the bar's half cross-section diagonal plus this of the line fitted
#: through them (m); else it is bars lying against each other, and is split.
BAR_MARGIN = 0.008
BAR_OUTLIERS = 0.05
#: A part is a bar when its longest side is this many times its second longest.
BAR_ASPECT = 4.0


def box_entry_depth(xs, ys, K, T_camera_box, lo, hi) -> np.ndarray:
    """Depth (camera z, m) at which the rays of pixels (``xs``, ``ys``) enter the box
    [``lo``, ``hi``] (its frame) placed at ``T_camera_box``; inf where a ray misses it."""
    rays = np.stack(
        [(np.asarray(xs) - K[0, 2]) / K[0, 0], (np.asarray(ys) - K[1, 2]) / K[1, 1]], axis=-1
    )
    rays = np.concatenate([rays, np.ones((len(rays), 1))], axis=1)  # z = 1: t is the depth
    R, t = T_camera_box[:3, :3], T_camera_box[:3, 3]
    origin = -R.T @ t
    direction = rays @ R
    with np.errstate(divide="ignore", invalid="ignore"):
        a = (lo - origin) / direction
        b = (hi - origin) / direction
    near = np.nanmax(np.minimum(a, b), axis=1)
    far = np.nanmin(np.maximum(a, b), axis=1)
    return np.where((near <= far) & (far > 0), np.maximum(near, 0.0), np.inf)


class ObservationFailed(Exception):
    """The setup camera's image did not give a usable pose of a part; the message says why."""


class PoseSource(ABC):
    #: what the trace says the poses came from
    description: str = ""
    #: observations a skill averages: noisy sources want several, a deterministic one one
    frames: int = 8

    @abstractmethod
    def observe(
        self,
        parts: list[str],
        expected: dict[str, np.ndarray] | None = None,
        held: str | None = None,
    ) -> dict[str, np.ndarray]:
        """``T_camera_part`` of each of ``parts`` the camera sees. ``expected``: where the
        robot believes some parts are (``T_world_part``: it holds them, or put them there);
        ``held``: the part in the gripper, if any."""


class SimulatedPoses(PoseSource):
    def __init__(
        self,
        true_poses: Callable[[], dict[str, np.ndarray]],
        T_world_camera,
        rng: np.random.Generator,
        noise: tuple[float, float] = DEFAULT_NOISE,
    ) -> None:
        self.true_poses, self.rng, self.noise = true_poses, rng, noise
        self.T_camera_world = invert(T_world_camera)
        mm, deg = noise[0] * 1000, np.degrees(noise[1])
        self.description = f"simulation with noise ({mm:.1f} mm, {deg:.2f} deg)"

    def observe(self, parts, expected=None, held=None) -> dict[str, np.ndarray]:
        truth = self.true_poses()
        out = {}
        out = {}
        for part in parts:
            T = self.T_camera_world @ truth[part]
            rotvec = self.rng.normal(0.0, self.noise[1], 3)
            shift = self.rng.normal(0.0, self.noise[0], 3)
            noisy = T.copy()
            noisy[:3, 3] += shift
            noisy[:3, :3] = Rotation.from_rotvec(rotvec).as_matrix() @ T[:3, :3]
            out[part] = noisy
        return out


# ---------------------------------------------------------------------- part geometry


@dataclass
class PartShape:
    """What matching needs of a part: its label, the centre of its box in the part frame and
    the rotations about that centre that map the box onto itself."""

    label: str
    centre: np.ndarray
    corner: np.ndarray
    symmetries: list[np.ndarray]

    @classmethod
    def of(cls, part) -> PartShape:
        lo, hi = part.model.mesh.bounds()
        return cls(part.model.label, (lo + hi) / 2.0, hi, box_rotations(hi - lo))

    @property
    def half_diagonal(self) -> float:
        """Half the diagonal of the part's box (m)."""
        return float(np.linalg.norm(self.centre - self.corner))

    def centre_of(self, T: np.ndarray) -> np.ndarray:
        return T[:3, :3] @ self.centre + T[:3, 3]

    def equivalents(self, T: np.ndarray) -> list[np.ndarray]:
        """``T`` and the poses that put the box exactly where ``T`` puts it."""
        out = []
        for R in self.symmetries:
            S = np.eye(4)
            S[:3, :3] = R
            S[:3, 3] = self.centre - R @ self.centre
            out.append(T @ S)
        return out

    def nearest(self, T: np.ndarray, T_ref: np.ndarray) -> np.ndarray:
        """The equivalent of ``T`` whose orientation is nearest ``T_ref``'s."""
        return min(self.equivalents(T), key=lambda E: rotation_angle(E, T_ref))

    def error(self, T: np.ndarray, T_true: np.ndarray) -> tuple[float, float]:
        """(centre distance in metres, smallest rotation angle over the symmetries in
        radians) of an estimate against the truth."""
        position = float(np.linalg.norm(self.centre_of(T) - self.centre_of(T_true)))
        return position, min(rotation_angle(E, T_true) for E in self.equivalents(T))


def box_rotations(size) -> list[np.ndarray]:
    """Rotations mapping a box of ``size`` about its centre onto itself: the signed axis
    permutations (determinant +1) that only exchange axes of equal length (8 for a leg with
    a square section, 4 for a plain box)."""
    size = np.asarray(size, dtype=float)
    out = []
    for perm in itertools.permutations(range(3)):
        if not np.allclose(size[list(perm)], size, rtol=1e-3):
            continue
        for signs in itertools.product((1.0, -1.0), repeat=3):
            R = np.zeros((3, 3))
            R[np.arange(3), perm] = signs
            if np.linalg.det(R) > 0:
                out.append(R)
    return out


def placement_spread(shape: PartShape, placement) -> float:
    """How far from the centre of its placement range (``PlacementRange``, or None for a
    fixed placement) a placement can put the part's centre (m)."""
    from ...compile.cell import placement_pose

    if placement is None:
        return 0.0
    middle = shape.centre_of(placement_pose(placement, (0.5, 0.5, 0.5), 0.5))
    corners = itertools.product((0.0, 1.0), (0.0, 1.0), (0.0, 1.0), (0.0, 1.0))
    return max(
        float(np.linalg.norm(shape.centre_of(placement_pose(placement, c[:3], c[3])) - middle))
        for c in corners
    )


# ---------------------------------------------------------------------- mask cleaning


def clean_masks(
    masks: dict[str, np.ndarray],
    depth: np.ndarray,
    robot: np.ndarray,
    K: np.ndarray,
    T_world_camera: np.ndarray,
    bench_size,
    priors: dict[str, list[tuple[np.ndarray, float]]] | None = None,
    bars: dict[str, tuple[float, int]] | None = None,
) -> dict[str, np.ndarray]:
    """Part class masks with what cannot be a part taken out, from what the robot knows of
    its own cell, never from the parts: its own silhouette (``robot``: drawn from its joint
    state and model), the bench (points within :data:`BENCH_CLEARANCE` of its top or below
    it) and what lies outside the bench's footprint, pixels without depth, occlusion edges
    (:data:`DEPTH_EDGE`, which separate neighbouring parts) and pieces too small to be a
    part; then pieces are given classes (:func:`label_pieces`) and, with ``priors`` (label
    -> [(centre in the camera frame, reach)] of where the robot believes each part of that
    class is), a piece of one class far from every part of its class goes to the class of
    a part it is near, or is dropped (:func:`place_pieces`); last, with ``bars`` (label ->
    (half the cross-section diagonal, how many parts of the class there are) of bar-shaped
    classes), bars touching in the image are cut apart (:func:`split_bars`)."""

    H, W = depth.shape
    points, world = cell_points(depth, K, T_world_camera)
    keep = _part_like(depth, robot, world, bench_size) & ~depth_jumps(depth)
    min_pixels = max(1, int(MIN_PIECE_FRACTION * H * W))
    labelled = label_pieces(masks, keep, min_pixels)
    if priors is not None:
        labelled = place_pieces(labelled, points, priors)
    for label, (radius, most) in (bars or {}).items():
        if label in labelled:
            labelled[label] = split_bars(labelled[label], points, radius, most)
    return labelled


def cell_points(depth: np.ndarray, K: np.ndarray, T_world_camera: np.ndarray):
    """(points in the camera frame, points in the world frame), H x W x 3 each, of a depth
    image in metres."""
    H, W = depth.shape
    v, u = np.mgrid[0:H, 0:W]
    points = np.stack(
        [(u - K[0, 2]) / K[0, 0] * depth, (v - K[1, 2]) / K[1, 1] * depth, depth], axis=-1
    )
    return points, points @ T_world_camera[:3, :3].T + T_world_camera[:3, 3]


def _part_like(depth, robot, world, bench_size) -> np.ndarray:
    """Pixels that can show a part: with depth, not the robot, above the bench top by
    :data:`BENCH_CLEARANCE`, within :data:`FOOTPRINT_MARGIN` of the bench's footprint."""
    sx, sy, _ = bench_size
    return (
        (depth > 0)
        & ~robot
        & (world[..., 2] > BENCH_CLEARANCE)
        & (np.abs(world[..., 0]) < sx / 2 + FOOTPRINT_MARGIN)
        & (np.abs(world[..., 1]) < sy / 2 + FOOTPRINT_MARGIN)
    )


def frame_view(depth, robot, K, T_world_camera, bench_size) -> FrameView:
    """The :class:`~.bar_ends.FrameView` of one image of the cell (``parts`` left empty for
    the caller to fill with the cleaned masks)."""
    points, world = cell_points(depth, K, T_world_camera)
    return FrameView(
        points=points,
        depth=depth,
        robot=robot,
        part_like=_part_like(depth, robot, world, bench_size),
        bench_z=world[..., 2],
        jumps=depth_jumps(depth),
        parts=np.zeros(depth.shape, dtype=bool),
        K=np.asarray(K, dtype=float),
    )


def line_distances(points: np.ndarray, line_points: np.ndarray | None = None) -> np.ndarray:
    """Distances of ``points`` (N x 3) from the line fitted (least squares) through
    ``line_points`` (default: ``points`` themselves)."""
    fit = points if line_points is None else line_points
    centre = fit.mean(axis=0)
    direction = np.linalg.svd(fit - centre, full_matrices=False)[2][0]
    offset = points - centre
    return np.linalg.norm(offset - np.outer(offset @ direction, direction), axis=1)


def split_bars(mask: np.ndarray, points: np.ndarray, radius: float, most: int) -> np.ndarray:
    """``mask`` (a bar-shaped class: legs) with bars that touch in the image cut apart.

    Two legs lying side by side on the bench touch along a line where the depth does not
    jump (their faces are level), so depth edges do not part them and the pose estimator
    would fit one leg to both. A connected piece is one bar when its points (``points``,
    H x W x 3) lie within ``radius`` (half the bar's cross-section diagonal) plus
    :data:`BAR_MARGIN` of the line through them (all but :data:`BAR_OUTLIERS`); otherwise it
    is split in two by fitting two lines (the points go to the nearer one, the lines are
    refitted, until nothing changes), the pixels where the halves meet are cut away, and
    each half is looked at again, into at most ``most`` bars."""
    from scipy import ndimage

    pieces, count = ndimage.label(mask)
    out = np.zeros(mask.shape, dtype=bool)
    budget = most - count
    for k in range(1, count + 1):
        parts, budget = _split_bar(pieces == k, points, radius, budget)
        for part in parts:
            out |= part
    return out


def _split_bar(piece, points, radius, budget):
    """([masks of the bars in ``piece``], budget left): see :func:`split_bars`."""
    from scipy import ndimage

    P = points[piece]
    limit = radius + BAR_MARGIN
    if budget <= 0 or len(P) < 20 or np.quantile(line_distances(P), 1 - BAR_OUTLIERS) <= limit:
        return [piece], budget
    centre = P.mean(axis=0)
    across = np.linalg.svd(P - centre, full_matrices=False)[2][1]
    side = (P - centre) @ across > 0
    for _ in range(20):
        if side.all() or not side.any() or min(side.sum(), (~side).sum()) < 3:
            return [piece], budget
        near = line_distances(P, P[side]) < line_distances(P, P[~side])
        if np.array_equal(near, side):
            break
        side = near
    halves = []
    for s in (True, False):
        half = np.zeros(piece.shape, dtype=bool)
        half[piece] = side == s
        halves.append(half)
    seam = (
        ndimage.binary_dilation(halves[0]) & halves[1]
        | ndimage.binary_dilation(halves[1]) & halves[0]
    )
    budget -= 1
    out = []
    for half in halves:
        half &= ~seam
        parts, budget = _split_bar(half, points, radius, budget)
        out += parts
    return out, budget


def place_pieces(
    masks: dict[str, np.ndarray],
    points: np.ndarray,
    priors: dict[str, list[tuple[np.ndarray, float]]],
) -> dict[str, np.ndarray]:
    """Each connected piece of a class mask whose centre (mean of its ``points``, H x W x 3
    in the camera frame) is not within reach of any believed part centre of its class
    (``priors``: label -> [(centre, reach)]) moves to the class with a part it is nearest
    within reach, or is dropped: a held leg the segmenter calls table top is a leg where
    the robot holds one."""
    from scipy import ndimage

    def reach_gap(label: str, centre: np.ndarray) -> float:
        gaps = [float(np.linalg.norm(centre - c)) - r for c, r in priors.get(label, [])]
        return min(gaps) if gaps else math.inf

    out = {label: np.zeros(m.shape, dtype=bool) for label, m in masks.items()}
    for label in priors:
        out.setdefault(label, np.zeros(points.shape[:2], dtype=bool))
    for label, mask in masks.items():
        pieces, count = ndimage.label(mask)
        for k in range(1, count + 1):
            inside = pieces == k
            centre = points[inside].mean(axis=0)
            if reach_gap(label, centre) <= 0:
                out[label] |= inside
                continue
            gaps = {other: reach_gap(other, centre) for other in priors if other != label}
            if gaps and min(gaps.values()) <= 0:
                out[min(gaps, key=gaps.get)] |= inside
    return {label: m for label, m in out.items() if m.any()}


def depth_jumps(depth: np.ndarray) -> np.ndarray:
    """Pixels beside a jump in depth: where the step to the next pixel differs by more than
    :data:`DEPTH_EDGE` from the mean of the steps before and after it. A plane seen aslant
    changes depth by the same step from pixel to pixel and has none; one part in front of
    another has one along its outline. Pixels without depth (0: nothing within range) make
    no jump: a part seen against nothing has no neighbour to be told apart from, and a thin
    one (a leg standing up, 13 pixels wide) would lose a third of its width."""
    edge = np.zeros(depth.shape, dtype=bool)
    valued = np.where(depth > 0, depth, np.nan)
    for axis in (0, 1):
        step = np.diff(valued, axis=axis)
        padded = np.pad(step, [(1, 1) if a == axis else (0, 0) for a in (0, 1)], mode="edge")
        before = np.take(padded, range(0, step.shape[axis]), axis=axis)
        after = np.take(padded, range(2, step.shape[axis] + 2), axis=axis)
        slope = np.where(
            np.isnan(before), after, np.where(np.isnan(after), before, (before + after) / 2.0)
        )
        slope = np.where(np.isnan(slope), 0.0, slope)
        with np.errstate(invalid="ignore"):
            jump = np.abs(step - slope) > DEPTH_EDGE
        if axis == 0:
            edge[1:] |= jump
            edge[:-1] |= jump
        else:
            edge[:, 1:] |= jump
            edge[:, :-1] |= jump
    return edge


def label_pieces(
    masks: dict[str, np.ndarray], keep: np.ndarray, min_pixels: int
) -> dict[str, np.ndarray]:
    """Class masks from the connected pieces of ``keep`` (what can be a part, cut at
    occlusion edges) and the segmenter's class masks: a piece most of whose labelled pixels
    one class has (:data:`PIECE_MAJORITY`) is that class whole, so the segmenter's ragged
    borders and stray pixels do not cut parts short or spill over onto neighbours; in a
    piece where classes mix, or where another class labels a connected region of part size
    (``min_pixels``: a leg standing on the table top), each pixel keeps the class the
    segmenter gave it. Pieces the segmenter hardly labels at all
    (:data:`PIECE_SUPPORT`), and pieces smaller than ``min_pixels``, are dropped."""
    from scipy import ndimage

    pieces, count = ndimage.label(keep)
    labels = sorted(masks)
    out = {label: np.zeros(keep.shape, dtype=bool) for label in labels}
    if count == 0 or not labels:
        return {}
    sizes = np.bincount(pieces.ravel(), minlength=count + 1)
    votes = np.stack([np.bincount(pieces[masks[label]], minlength=count + 1) for label in labels])
    votes[:, 0] = 0
    for piece in np.nonzero(sizes >= min_pixels)[0]:
        if piece == 0:
            continue
        labelled = votes[:, piece].sum()
        if labelled < PIECE_SUPPORT * sizes[piece]:
            continue
        inside = pieces == piece
        best = int(np.argmax(votes[:, piece]))
        if votes[best, piece] >= PIECE_MAJORITY * labelled and not _holds_another_part(
            inside, masks, labels[best], min_pixels
        ):
            out[labels[best]] |= inside
        else:
            for label in labels:
                out[label] |= inside & masks[label]
    result = {}
    for label, m in out.items():
        parts, n = ndimage.label(m)
        if n == 0:
            continue
        big = np.nonzero(np.bincount(parts.ravel(), minlength=n + 1) >= min_pixels)[0]
        m = np.isin(parts, big[big > 0])
        if m.any():
            result[label] = m
    return result


def _holds_another_part(
    inside: np.ndarray, masks: dict[str, np.ndarray], majority: str, min_pixels: int
) -> bool:
    """Whether a class other than ``majority`` labels a connected region of part size
    (``min_pixels``) in the piece ``inside``: a leg standing in the upturned top meets it
    without a depth edge, and would otherwise go to the top's class with the rest."""
    from scipy import ndimage

    for label, mask in masks.items():
        if label == majority:
            continue
        region = inside & mask
        if int(region.sum()) < min_pixels:
            continue
        parts, n = ndimage.label(region)
        if n and np.bincount(parts.ravel())[1:].max() >= min_pixels:
            return True
    return False


# ---------------------------------------------------------------------- matching


def match_parts(
    estimates: dict[str, list[np.ndarray]],
    priors: dict[str, np.ndarray],
    shapes: dict[str, PartShape],
) -> dict[str, tuple[np.ndarray, float, int]]:
    """Part id -> (``T_camera_part``, distance of its centre from the prior's, index of the
    instance in its class's list) for the estimated instances of each class: the assignment
    of instances to the part ids of that class with the least total centre distance to the
    priors (where each part is believed, or was last seen), each pose turned into its
    symmetric equivalent nearest the prior's orientation. ``estimates``: label -> instance
    poses; ``priors``: part id -> pose."""
    from scipy.optimize import linear_sum_assignment

    out = {}
    for label, poses in estimates.items():
        ids = sorted(k for k in priors if shapes[k].label == label)
        if not ids or not poses:
            continue
        cost = np.array(
            [
                [
                    np.linalg.norm(shapes[k].centre_of(T) - shapes[k].centre_of(priors[k]))
                    for k in ids
                ]
                for T in poses
            ]
        )
        rows, cols = linear_sum_assignment(cost)
        for r, c in zip(rows, cols, strict=True):
            part = ids[c]
            out[part] = (shapes[part].nearest(poses[r], priors[part]), float(cost[r, c]), int(r))
    return out


class EstimatedPoses(PoseSource):
    """The setup camera's frame through ``segmenter`` (part masks) and ``estimator`` (poses);
    see the module docstring. ``render()`` gives RGB, depth in metres and the robot's own
    silhouette; ``nominal``: each part's ``T_world_part`` at the centre of its placement
    range (the cell's layout: the prior of the first look); ``placements``: the scene's
    placement range of each part (None: fixed), which bounds where the first look may find
    it."""

    frames = 1  # the same image gives the same poses: one look per observation

    def __init__(
        self,
        segmenter,
        estimator,
        render: Callable[[], tuple],
        camera_json: dict,
        *,
        domain: str | None,
        furniture,
        T_world_camera: np.ndarray,
        bench_size,
        nominal: dict[str, np.ndarray],
        placements: dict | None = None,
    ) -> None:
        self.segmenter, self.estimator = segmenter, estimator
        self.render, self.camera_json, self.domain = render, camera_json, domain
        self.T_world_camera = np.asarray(T_world_camera, dtype=float)
        self.T_camera_world = invert(self.T_world_camera)
        self.K = np.asarray(camera_json["K"], dtype=float)
        self.bench_size = bench_size
        self.shapes = {p.id: PartShape.of(p) for p in furniture.parts}
        self.bar_shapes: dict[str, BarShape] = {}  # label -> shape of the bar-shaped classes
        for p in furniture.parts:
            size = np.sort(2.0 * np.abs(self.shapes[p.id].corner - self.shapes[p.id].centre))
            if size[2] >= BAR_ASPECT * size[1] and p.model.label not in self.bar_shapes:
                self.bar_shapes[p.model.label] = BarShape.of(p.model.mesh.vertices)
        self.nominal = {k: self.T_camera_world @ T for k, T in nominal.items()}
        placements = placements or {}
        self.spread = {k: placement_spread(self.shapes[k], placements.get(k)) for k in self.shapes}
        self.last: dict[str, np.ndarray] = {}  # part id -> T_camera_part last accepted
        self._priors: dict[str, np.ndarray] = dict(self.nominal)
        self._frame_key: str | None = None
        self._estimates: dict[str, list[np.ndarray]] = {}
        self._ends: dict[str, list[BarEnds | None]] = {}  # label -> ends of each bar instance
        self.looks = 0  # frames run through the chain
        self.hidden = 0  # observations of a part hidden from view (see HIDDEN_FRACTION)
        self.believed = 0  # observations where the robot's belief explained the image better
        #: how the position along its axis of each bar observation was found: counts by
        #: "both ends", "one end", ..., "belief" (no free end: where the robot believes it)
        self.along: dict[str, int] = {}
        self._robot: np.ndarray | None = None  # the robot's silhouette in the current image
        self._depth: np.ndarray | None = None  # depth of the current image (m)
        self._raw_masks: dict[str, np.ndarray] = {}  # label -> the segmenter's mask (frame)
        self._cleaned: dict[str, np.ndarray] = {}  # label -> the cleaned mask (frame)
        weights = getattr(segmenter, "weights_path", None)
        model = f", {weights().name}" if callable(weights) else ""
        self.description = (
            f"estimated on the setup camera by {segmenter.name!r} (part masks{model}) and "
            f"{estimator.name!r} (poses)"
        )

    # .................................................................. the chain

    def estimate_frame(self, rgb, depth, robot) -> dict[str, list[np.ndarray]]:
        """Label -> ``T_camera_part`` of each instance the chain finds in one frame."""
        from PIL import Image

        from ...masks import decode, encode

        labels = {shape.label for shape in self.shapes.values()}
        with tempfile.TemporaryDirectory(prefix="foonkit-observe-") as folder:
            root = Path(folder)
            (root / "rgb").mkdir()
            (root / "depth").mkdir()
            Image.fromarray(rgb).save(root / "rgb" / "000000.png")
            millimetres = np.clip(np.round(depth * 1000.0), 0, 65535).astype(np.uint16)
            Image.fromarray(millimetres).save(root / "depth" / "000000.png")
            (root / "camera.json").write_text(json.dumps(self.camera_json), encoding="utf-8")
            depth_read = millimetres.astype(np.float64) / 1000.0
            try:
                masked = self.segmenter.recognize(root)
                frame = masked.frames[0]
                raw: dict[str, np.ndarray] = {}
                for k, obj in enumerate(frame.objects):
                    if obj.mask is not None and obj.label in labels:
                        m = decode(obj.mask, f"/frames/0/objects/{k}/mask")
                        raw[obj.label] = raw[obj.label] | m if obj.label in raw else m
                cleaned = clean_masks(
                    raw,
                    depth_read,
                    robot,
                    self.K,
                    self.T_world_camera,
                    self.bench_size,
                    self._piece_priors(),
                    self._bars(),
                )
                self._raw_masks, self._cleaned = raw, cleaned
                objects, done = [], set()
                for obj in frame.objects:
                    if obj.label in cleaned and obj.label not in done:
                        objects.append(obj.model_copy(update={"mask": encode(cleaned[obj.label])}))
                        done.add(obj.label)
                masked = masked.model_copy(
                    update={
                        "domain": self.domain or masked.domain,
                        "frames": [frame.model_copy(update={"objects": objects})],
                    }
                )
                posed = self.estimator.recognize(root, detections=masked) if objects else None
            except FoonkitError as exc:
                raise InputError(
                    f"the pose estimator cannot run on the setup camera's image ({exc.message}); "
                    "use --pose-source simulation"
                ) from None
        out: dict[str, list[np.ndarray]] = {}
        for f in posed.frames if posed is not None else []:
            for obj in f.objects:
                if obj.pose is None:
                    continue
                if obj.pose.frame not in ("camera", "setup_camera", "demo_camera"):
                    raise InputError(
                        f"the pose estimator gave {obj.label} in frame {obj.pose.frame!r}; "
                        "expected the camera's frame"
                    )
                out.setdefault(obj.label, []).append(pose_to_matrix(obj.pose))
        self._ends = self._measure_bar_ends(out, depth_read, robot)
        return out

    def _measure_bar_ends(self, estimates, depth, robot) -> dict[str, list[BarEnds | None]]:
        """Label -> the observed ends (:func:`~.bar_ends.measure_ends`) of each estimated
        instance of the bar-shaped classes in the current frame."""
        if not any(label in self.bar_shapes for label in estimates):
            return {}
        view = frame_view(depth, robot, self.K, self.T_world_camera, self.bench_size)
        view.parts = np.zeros(depth.shape, dtype=bool)
        for mask in self._cleaned.values():
            view.parts |= mask
        boxes = {}
        for shape in self.shapes.values():
            boxes.setdefault(shape.label, (2.0 * shape.centre - shape.corner, shape.corner))
        instances = [
            (label, k, T) for label, poses in estimates.items() for k, T in enumerate(poses)
        ]
        out: dict[str, list[BarEnds | None]] = {}
        for label, k, T in instances:
            if label not in self.bar_shapes:
                continue
            others = [
                (T_o, self.bar_shapes.get(lab_o, boxes.get(lab_o)))
                for lab_o, k_o, T_o in instances
                if (lab_o, k_o) != (label, k) and (lab_o in self.bar_shapes or lab_o in boxes)
            ]
            empty = np.zeros(depth.shape, dtype=bool)
            out.setdefault(label, []).append(
                measure_ends(
                    T,
                    self.bar_shapes[label],
                    view,
                    self._cleaned.get(label, empty),
                    self._raw_masks.get(label, empty),
                    others,
                )
            )
        return out

    def _bars(self) -> dict[str, tuple[float, int]]:
        """Label -> (half the cross-section diagonal, count) of the bar-shaped parts (legs)."""
        out: dict[str, tuple[float, int]] = {}
        for shape in self.shapes.values():
            size = np.sort(2.0 * np.abs(shape.corner - shape.centre))
            if size[2] >= BAR_ASPECT * size[1]:
                radius = float(np.hypot(size[0], size[1])) / 2.0
                out[shape.label] = (radius, out.get(shape.label, (radius, 0))[1] + 1)
        return out

    def _piece_priors(self) -> dict[str, list[tuple[np.ndarray, float]]]:
        """Label -> [(centre, reach)] of where each part is believed (see ``observe``):
        reach is half the part's box diagonal plus :data:`PIECE_REACH`."""
        out: dict[str, list] = {}
        for part, T in self._priors.items():
            shape = self.shapes[part]
            out.setdefault(shape.label, []).append(
                (shape.centre_of(T), shape.half_diagonal + PIECE_REACH)
            )
        return out

    def _current(self) -> dict[str, list[np.ndarray]]:
        """The chain's instances in the setup camera's current image (an image identical to
        the last one is not run through the chain again)."""
        rgb, depth, robot = self.render()
        self._robot, self._depth = robot, depth
        key = hashlib.sha1(rgb.tobytes() + depth.astype(np.float32).tobytes()).hexdigest()
        if key != self._frame_key:
            self._ends = {}
            estimates = self.estimate_frame(rgb, depth, robot)
            # bars placed along their axes by their free ends, for matching them to ids
            for label, ends in self._ends.items():
                shape = self.bar_shapes[label]
                for k, measured in enumerate(ends):
                    shift = measured.shift(estimates[label][k], shape)[0] if measured else None
                    if shift is not None:
                        estimates[label][k] = along(estimates[label][k], shape, shift)
            self._estimates = estimates
            self._frame_key = key
            self.looks += 1
        return self._estimates

    # .................................................................. observing

    def observe(self, parts, expected=None, held=None) -> dict[str, np.ndarray]:
        expected = {k: self.T_camera_world @ T for k, T in (expected or {}).items()}
        priors = {k: expected.get(k, self.last.get(k, self.nominal.get(k))) for k in self.shapes}
        priors = {k: T for k, T in priors.items() if T is not None}
        self._priors = priors
        estimates = self._current()
        matched = match_parts(estimates, priors, self.shapes)
        for part, (T, _, index) in list(matched.items()):
            label = self.shapes[part].label
            if label in self.bar_shapes:
                known = expected.get(part, self.last.get(part))
                measured = self._ends.get(label, [])[index : index + 1]
                T = self._place_along(label, T, measured, known, count=part in parts)
                offset = float(
                    np.linalg.norm(
                        self.shapes[part].centre_of(T) - self.shapes[part].centre_of(priors[part])
                    )
                )
                matched[part] = (T, offset, index)
        out = {}
        for part in parts:
            label = self.shapes[part].label
            hidden = (
                part in expected
                and part != held
                and self.hidden_fraction(part, expected[part]) > HIDDEN_FRACTION
            )
            if hidden and (
                part not in matched or not self._implausible(part, matched[part][1], expected)
            ):
                out[part] = expected[part]
                self.hidden += 1
                continue
            if part not in matched:
                found = len(estimates.get(label, []))
                total = sum(s.label == label for s in self.shapes.values())
                raise ObservationFailed(
                    f"the pose estimate of the setup camera's image has no {part} (it found "
                    f"{found} of {total} {label} instance{'s' if total != 1 else ''})"
                )
            if part in expected:
                seen, believed = self.residuals(part, [matched[part][0], expected[part]])
                if believed < seen:
                    # where the robot put or holds it explains the image better than the
                    # estimate does (which can be centimetres off on the upturned top)
                    out[part] = expected[part]
                    self.believed += 1
                    continue
            problem = self._implausible(part, matched[part][1], expected)
            if problem:
                raise ObservationFailed(
                    f"the pose estimate of the setup camera's image puts {problem}"
                )
            out[part] = matched[part][0]
        for part, (T, offset, _) in matched.items():
            if part in out or not self._implausible(part, offset, expected):
                self.last[part] = out.get(part, T)
        return out

    def _place_along(self, label: str, T, measured: list, known, count: bool) -> np.ndarray:
        """``T`` (a bar's ``T_camera_part``) placed along its axis by its free ends in the
        image (``measured``: [:class:`BarEnds`], or empty); with no free end, at the position
        along the axis of ``known`` (where the robot believes the part is, or last saw it),
        else where the estimator put it. ``count``: add it to :attr:`along`."""
        shape = self.bar_shapes[label]
        shift, how = measured[0].shift(T, shape) if measured and measured[0] else (None, "")
        if shift is None and known is not None:
            part_shape = next(s for s in self.shapes.values() if s.label == label)
            axis = T[:3, shape.axis]
            shift = float((part_shape.centre_of(known) - part_shape.centre_of(T)) @ axis)
            how = "belief"
        elif shift is None:
            how = "estimate"
        if count:
            self.along[how] = self.along.get(how, 0) + 1
        return along(T, shape, shift) if shift is not None else T

    def _outline(self, part: str, T_camera_part: np.ndarray) -> np.ndarray | None:
        """The pixels of ``part``'s box at ``T_camera_part`` projected into the image (None
        when the box is behind the camera or degenerate)."""
        from PIL import Image, ImageDraw
        from scipy.spatial import ConvexHull, QhullError

        shape = self.shapes[part]
        lo = 2.0 * shape.centre - shape.corner
        corners = np.array(list(itertools.product(*zip(lo, shape.corner, strict=True))))
        points = corners @ T_camera_part[:3, :3].T + T_camera_part[:3, 3]
        if (points[:, 2] <= 0).any():
            return None
        uv = (points @ self.K.T)[:, :2] / points[:, 2:3]
        try:
            hull = uv[ConvexHull(uv).vertices]
        except QhullError:
            return None
        H, W = self._robot.shape
        canvas = Image.new("1", (W, H), 0)
        ImageDraw.Draw(canvas).polygon([tuple(map(float, q)) for q in hull], fill=1)
        return np.asarray(canvas, dtype=bool)

    def _box_depth(self, part: str, T_camera_part, xs, ys) -> np.ndarray:
        """Depth at which the rays of pixels (``xs``, ``ys``) meet ``part``'s box at
        ``T_camera_part`` (inf: they miss it)."""
        shape = self.shapes[part]
        lo = 2.0 * shape.centre - shape.corner
        return box_entry_depth(
            xs, ys, self.K, T_camera_part, lo, np.asarray(shape.corner, dtype=float)
        )

    def hidden_fraction(self, part: str, T_camera_part: np.ndarray) -> float:
        """The fraction of ``part``'s outline at ``T_camera_part`` (its box projected into the
        image) that something hides in the current image: the robot's silhouette, or a
        surface nearer than the box by more than :data:`OCCLUDER_MARGIN` (the held leg in
        front of the table top, the legs standing in it)."""
        if self._robot is None:
            return 0.0
        outline = self._outline(part, T_camera_part)
        if outline is None or not outline.any():
            return 0.0
        hidden = outline & self._robot
        if self._depth is not None:
            ys, xs = np.nonzero(outline & ~self._robot)
            entry = self._box_depth(part, T_camera_part, xs, ys)
            seen = self._depth[ys, xs]
            nearer = (seen > 0) & np.isfinite(entry) & (seen < entry - OCCLUDER_MARGIN)
            hidden[ys[nearer], xs[nearer]] = True
        return float(hidden.sum() / outline.sum())

    def residuals(self, part: str, poses: list[np.ndarray]) -> list[float]:
        """How badly each of ``poses`` (``T_camera_part``) explains the current image of
        ``part``: over the pixels of their outlines that nothing nearer than all of them hides
        (nor the robot), the mean of |seen depth - depth of the box| where a pose puts the
        box, and of the part's class mask where it does not, each clipped at
        :data:`RESIDUAL_CLIP` (m)."""
        outlines = [self._outline(part, T) for T in poses]
        if self._robot is None or self._depth is None or any(o is None for o in outlines):
            return [math.inf] * len(poses)
        region = np.logical_or.reduce(outlines) & ~self._robot
        ys, xs = np.nonzero(region)
        if len(xs) == 0:
            return [math.inf] * len(poses)
        seen = self._depth[ys, xs]
        label = self.shapes[part].label
        mask = self._cleaned.get(label)
        ours = mask[ys, xs] if mask is not None else np.zeros(len(xs), dtype=bool)
        depths = [self._box_depth(part, T, xs, ys) for T in poses]
        nearest = np.min(depths, axis=0)
        visible = ~((seen > 0) & np.isfinite(nearest) & (seen < nearest - OCCLUDER_MARGIN))
        out = []
        for d in depths:
            hit = np.isfinite(d)
            r = np.where(
                hit,
                np.where(seen > 0, np.minimum(np.abs(seen - d), RESIDUAL_CLIP), RESIDUAL_CLIP),
                np.where(ours, RESIDUAL_CLIP, 0.0),
            )
            out.append(float(r[visible].mean()) if visible.any() else math.inf)
        return out

    def _implausible(self, part: str, offset: float, expected) -> str | None:
        """Why an estimate ``offset`` metres from its prior cannot be right, or None."""
        if part in expected:
            gate, where = EXPECTED_GATE, "where the robot put or holds it"
        elif part not in self.last:
            gate = NOMINAL_MARGIN + self.spread[part]
            where = "the centre of its placement range in the scene"
        else:
            return None
        if offset <= gate:
            return None
        return (
            f"{part} {offset * 100:.1f} cm from {where} (at most {gate * 100:.0f} cm is plausible)"
        )
