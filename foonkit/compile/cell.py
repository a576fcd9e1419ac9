"""The nominal cell: where each part is expected to be as a program runs, without sensing.

Compilation follows the parts through the plan on this model: parts start at the centre of
their scene placement range (or at their fixed placement), move when a primitive moves them,
and move with the part they are attached to. Executors observe the real poses instead.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..geometry import pose_to_matrix, quat_to_matrix, rotation_transform, transform_points
from ..io.furniture import Furniture
from ..schema.scene import PlacementRange, Scene


def placement_pose(placement: PlacementRange, u_position, u_yaw: float) -> np.ndarray:
    """``T_world_part`` at fractions ``u_position`` (3 values) and ``u_yaw`` in [0, 1] of a
    placement range: the position and yaw drawn there, after the range's base orientation."""
    lo, hi = np.asarray(placement.position_min), np.asarray(placement.position_max)
    position = lo + np.asarray(u_position, dtype=float) * (hi - lo)
    yaw = placement.yaw_min + u_yaw * (placement.yaw_max - placement.yaw_min)
    T = rotation_transform((0.0, 0.0, 1.0), yaw, position)
    T[:3, :3] = T[:3, :3] @ quat_to_matrix(placement.base_quaternion)
    return T


def nominal_placements(scene: Scene) -> dict[str, np.ndarray]:
    """Each scene part at its fixed placement, or at the centre of its placement range."""
    out = {}
    for part in scene.parts:
        if part.placement is not None:
            out[part.id] = pose_to_matrix(part.placement)
        else:
            out[part.id] = placement_pose(part.placement_range, (0.5, 0.5, 0.5), 0.5)
    return out


@dataclass
class NominalCell:
    """Part poses ``T_world_part`` and which part is attached to which."""

    furniture: Furniture
    poses: dict[str, np.ndarray]
    parent: dict[str, str] = field(default_factory=dict)  # child -> the part it is fixed to

    def group(self, part: str) -> list[str]:
        """``part`` and every part attached to it, directly or not."""
        out, todo = [], [part]
        while todo:
            p = todo.pop()
            out.append(p)
            todo += sorted(c for c, q in self.parent.items() if q == p)
        return out

    def move(self, part: str, T_world_part) -> None:
        """Move ``part`` to ``T_world_part`` and what is attached to it rigidly with it."""
        delta = np.asarray(T_world_part, dtype=float) @ np.linalg.inv(self.poses[part])
        for p in self.group(part):
            self.poses[p] = delta @ self.poses[p]

    def attach(self, child: str, parent: str) -> None:
        self.parent[child] = parent

    def detach(self, child: str) -> None:
        self.parent.pop(child, None)

    def lowest_point(self, part: str) -> float:
        """Lowest world z of the meshes of ``part`` and what is attached to it."""
        lowest = np.inf
        for p in self.group(part):
            vertices = self.furniture.part(p).model.mesh.vertices
            lowest = min(lowest, float(transform_points(self.poses[p], vertices)[:, 2].min()))
        return lowest

    def rest_on_bench(self, part: str) -> None:
        """Lower or raise ``part`` (with its group) until its lowest point is at z = 0."""
        T = self.poses[part].copy()
        T[2, 3] -= self.lowest_point(part)
        self.move(part, T)
