"""Building the cell in a pybullet client: the workbench, a pedestal under the robot, the
furniture parts and the UR5e with its gripper.

Parts are static bodies (fixed base): a part moves only when foonkit moves it, because the
gripper holds it, because it is pushed, or because it is fixed to a part that moves. The
robot is a fixed-base multibody; the planning client loads it with self-collision.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...geometry import make_transform, matrix_to_quat
from ...io.furniture import Furniture
from ...schema.scene import Scene
from ...synth.render import quiet_c_stdout
from .robot_model import FINGER_OPEN, RobotIndex, combined_urdf

BENCH_COLOR = (0.55, 0.55, 0.58, 1.0)
PEDESTAL_SIZE = (0.16, 0.16)


@dataclass
class Bodies:
    """Body ids in one client."""

    robot: RobotIndex
    bench: int
    pedestal: int
    parts: dict[str, int]

    def names(self) -> dict[int, str]:
        """Body id -> a readable name (``bench``, ``leg#2``, ``robot``)."""
        out = {self.bench: "bench", self.pedestal: "pedestal", self.robot.body: "robot"}
        out.update({b: k for k, b in self.parts.items()})
        return out


def place_body(p, client: int, body: int, T) -> None:
    T = np.asarray(T, dtype=float)
    p.resetBasePositionAndOrientation(
        body, T[:3, 3].tolist(), matrix_to_quat(T[:3, :3]).tolist(), physicsClientId=client
    )


def body_pose(p, client: int, body: int) -> np.ndarray:
    position, quaternion = p.getBasePositionAndOrientation(body, physicsClientId=client)
    return make_transform(position, quaternion)


def build_cell(
    p,
    client: int,
    scene: Scene,
    furniture: Furniture,
    T_world_parts: dict[str, np.ndarray],
    T_world_base: np.ndarray,
    *,
    self_collision: bool,
) -> Bodies:
    """Load the cell's bodies into ``client``."""
    c = {"physicsClientId": client}
    sx, sy, sz = scene.workbench.size
    bench = p.createMultiBody(
        0,
        p.createCollisionShape(p.GEOM_BOX, halfExtents=[sx / 2, sy / 2, sz / 2], **c),
        p.createVisualShape(
            p.GEOM_BOX, halfExtents=[sx / 2, sy / 2, sz / 2], rgbaColor=BENCH_COLOR, **c
        ),
        basePosition=[0.0, 0.0, -sz / 2],
        **c,
    )
    px, py = PEDESTAL_SIZE
    base_xyz = np.asarray(T_world_base)[:3, 3]
    pedestal = p.createMultiBody(
        0,
        p.createCollisionShape(p.GEOM_BOX, halfExtents=[px / 2, py / 2, sz / 2], **c),
        p.createVisualShape(
            p.GEOM_BOX, halfExtents=[px / 2, py / 2, sz / 2], rgbaColor=(0.3, 0.3, 0.3, 1), **c
        ),
        basePosition=[base_xyz[0], base_xyz[1], base_xyz[2] - sz / 2 - 0.06],
        **c,
    )
    parts = {}
    for part in furniture.parts:
        T = T_world_parts[part.id]
        with quiet_c_stdout():
            body = p.loadURDF(
                str(part.model.urdf_file),
                T[:3, 3].tolist(),
                matrix_to_quat(T[:3, :3]).tolist(),
                useFixedBase=True,
                **c,
            )
        parts[part.id] = body
    flags = p.URDF_USE_INERTIA_FROM_FILE
    if self_collision:
        flags |= p.URDF_USE_SELF_COLLISION | p.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT
    with quiet_c_stdout():
        robot = p.loadURDF(
            str(combined_urdf()),
            np.asarray(T_world_base)[:3, 3].tolist(),
            matrix_to_quat(np.asarray(T_world_base)[:3, :3]).tolist(),
            useFixedBase=True,
            flags=flags,
            **c,
        )
    index = RobotIndex.of(p, robot, client)
    p.resetJointStatesMultiDof(
        robot, index.fingers, [[v] for v in index.finger_positions(FINGER_OPEN)], **c
    )
    return Bodies(robot=index, bench=bench, pedestal=pedestal, parts=parts)
