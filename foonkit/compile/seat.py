"""Demonstrated goal poses onto the anchor's connection sites.

A plan's target pose for an attached part (a leg screwed into the table top) is what the pose
estimator saw at the end of the demonstration's tighten step, relative to the anchor. Two
things make it unusable as is: the estimate is off by a few millimetres to centimetres (a leg
seen half screwed in, a thin part under the hand), and the anchor is symmetric (a plain slab
looks the same turned 180 degrees), so the frame the estimator chose for it may be any of its
symmetric images. A screw fits its hole or it does not, so compilation seats each such target:
over the anchor's symmetries and its free connection sites, it takes the site the part's own
site lies closest to (across the site axis, along it, and by the angle between the axes,
within :data:`SEAT_LATERAL`, :data:`SEAT_AXIAL` and :data:`SEAT_ANGLE`), and returns the pose
that puts the part's site on it, axes opposed, keeping the demonstrated turn about the axis.
What the demonstration decides is which site and which turn; the furniture's geometry decides
the rest.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from ..geometry import rotation_angle, rotation_transform
from ..io.furniture import PartModel, Site

#: Largest distance across the site axis between the part's site and the anchor's (metres).
SEAT_LATERAL = 0.04
#: Largest distance along the site axis (a part seen not yet screwed home), metres.
SEAT_AXIAL = 0.12
#: Largest angle between the part's site axis and the reversed axis of the anchor's site.
SEAT_ANGLE = math.radians(25.0)


@dataclass(frozen=True)
class Seat:
    """Where a demonstrated target was seated, and how far that moved it."""

    site: str  #: the anchor's site it sits on
    T_anchor_part: np.ndarray  #: the seated pose
    lateral: float  #: metres across the site axis, before seating
    axial: float  #: metres along it
    angle: float  #: radians between the axes
    symmetry: str  #: the anchor symmetry the estimate was read through ("none", "Rx 180")

    def score(self) -> float:
        """How far the estimate was from the site (lower is closer): metres across the
        axis, a quarter of the metres along it, 5 cm per radian of axis angle."""
        return self.lateral + 0.25 * self.axial + 0.05 * self.angle

    def note(self) -> dict:
        """What a program records about the seating."""
        return {
            "site": self.site,
            "lateral_m": round(self.lateral, 4),
            "axial_m": round(self.axial, 4),
            "angle_deg": round(math.degrees(self.angle), 2),
            "anchor_symmetry": self.symmetry,
        }


def box_symmetries(size) -> list[tuple[str, np.ndarray]]:
    """The rotations that map a box of ``size`` (centred on its origin) onto itself: the
    identity and the half turns about each axis, and the quarter turns about z when its
    footprint is square. Names say which ("Rz 90 Rx 180")."""
    sx, sy, _ = (float(v) for v in size)
    turns = [("", np.eye(3))]
    for axis, name in ((0, "Rx 180"), (1, "Ry 180"), (2, "Rz 180")):
        R = -np.eye(3)
        R[axis, axis] = 1.0
        turns.append((name, R))
    quarter = [("", np.eye(3))]
    if math.isclose(sx, sy, rel_tol=1e-3):
        Rz = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
        quarter += [("Rz 90", Rz), ("Rz 270", Rz.T)]
    out, seen = [], []
    for (qn, Q), (tn, R) in itertools.product(quarter, turns):
        M = Q @ R
        if any(np.allclose(M, other) for other in seen):
            continue
        seen.append(M)
        out.append((" ".join(n for n in (qn, tn) if n) or "none", M))
    return out


def _rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation taking unit vector ``a`` onto unit vector ``b``."""
    v = np.cross(a, b)
    c = float(np.dot(a, b))
    if np.linalg.norm(v) < 1e-12:
        if c > 0:
            return np.eye(3)
        perp = np.eye(3)[int(np.argmin(np.abs(a)))]
        axis = np.cross(a, perp)
        axis /= np.linalg.norm(axis)
        return 2.0 * np.outer(axis, axis) - np.eye(3)
    vx = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + vx + vx @ vx / (1.0 + c)


def seat_target(
    T_anchor_part: np.ndarray,
    part: PartModel,
    anchor: PartModel,
    taken: set[str] = frozenset(),
    symmetries: list[tuple[str, np.ndarray]] | None = None,
) -> Seat | None:
    """The seated pose of a demonstrated ``T_anchor_part`` on one of the anchor's free sites
    (not in ``taken``), read through one of ``symmetries`` (default: all of the anchor's box
    symmetries), or None when none is within the limits (or either part has no sites)."""
    if not part.sites or not anchor.sites:
        return None
    best: tuple[float, Seat] | None = None
    if symmetries is None:
        symmetries = box_symmetries(anchor.size)
    for (name, S), mine, hole in itertools.product(symmetries, part.sites, anchor.sites):
        if hole.name in taken:
            continue
        T = T_anchor_part.copy()
        T[:3, :3] = S @ T[:3, :3]
        T[:3, 3] = S @ T[:3, 3]
        seat = _seat_on(T, mine, hole, name)
        if seat is None:
            continue
        score = seat.score()
        if best is None or score < best[0]:
            best = (score, seat)
    return None if best is None else best[1]


def _seat_on(T: np.ndarray, mine: Site, hole: Site, symmetry: str) -> Seat | None:
    position = T[:3, :3] @ np.asarray(mine.position, float) + T[:3, 3]
    axis = T[:3, :3] @ np.asarray(mine.axis, float)
    axis /= np.linalg.norm(axis)
    hole_axis = np.asarray(hole.axis, float) / np.linalg.norm(hole.axis)
    offset = position - np.asarray(hole.position, float)
    axial = abs(float(offset @ hole_axis))
    lateral = float(np.linalg.norm(offset - (offset @ hole_axis) * hole_axis))
    angle = math.acos(max(-1.0, min(1.0, float(axis @ -hole_axis))))
    if lateral > SEAT_LATERAL or axial > SEAT_AXIAL or angle > SEAT_ANGLE:
        return None
    seated = np.eye(4)
    seated[:3, :3] = _rotation_between(axis, -hole_axis) @ T[:3, :3]
    seated[:3, 3] = np.asarray(hole.position, float) - seated[:3, :3] @ np.asarray(mine.position)
    return Seat(hole.name, seated, lateral, axial, angle, symmetry)


def self_turns(model: PartModel) -> list[np.ndarray]:
    """Rotations about the part's connection axis that map its box onto itself (four for a
    square cross-section, two otherwise; none without a site)."""
    if not model.sites:
        return [np.eye(4)]
    axis = np.asarray(model.sites[0].axis, float)
    across = [v for i, v in enumerate(model.size) if abs(axis[i]) < 0.5]
    n = 4 if len(across) == 2 and math.isclose(across[0], across[1], rel_tol=1e-3) else 2
    centre = np.asarray(model.sites[0].position, float)
    turns = []
    for k in range(n):
        turn = rotation_transform(axis, 2.0 * math.pi * k / n)
        turn[:3, 3] = centre - turn[:3, :3] @ centre  # about the axis through the site
        turns.append(turn)
    return turns


def nearest_turn(T_anchor_part: np.ndarray, T_slot: np.ndarray, model: PartModel) -> np.ndarray:
    """``T_slot`` turned by the self-turn of ``model`` that brings it nearest in rotation to
    ``T_anchor_part`` (a seated square leg looks the same every quarter turn)."""
    return min(
        (T_slot @ turn for turn in self_turns(model)),
        key=lambda T: rotation_angle(T, T_anchor_part),
    )
