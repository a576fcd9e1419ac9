"""Poses and frames: the one place foonkit does rigid transforms.

Conventions (DESIGN.md): 4x4 homogeneous matrices, quaternions ``[x, y, z, w]``, and
``T_a_b`` = the pose of frame b in frame a, so ``T_a_c = T_a_b @ T_b_c`` and a point
``p_b`` maps to ``p_a = T_a_b @ p_b``. Cameras use the OpenCV convention: x right, y down,
z forward (along the optical axis).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from .schema.common import Pose

#: OpenCV camera frame (x right, y down, z forward) -> OpenGL camera frame (y up, z backward).
T_GL_CV = np.diag([1.0, -1.0, -1.0, 1.0])


def quat_to_matrix(quaternion) -> np.ndarray:
    """3x3 rotation matrix of a quaternion ``[x, y, z, w]`` (normalised first)."""
    return Rotation.from_quat(np.asarray(quaternion, dtype=float)).as_matrix()


def matrix_to_quat(rotation) -> np.ndarray:
    """Quaternion ``[x, y, z, w]`` of a 3x3 rotation, with ``w >= 0`` (one canonical sign)."""
    q = Rotation.from_matrix(np.asarray(rotation, dtype=float)[:3, :3]).as_quat()
    return -q if q[3] < 0 else q


def make_transform(position=(0.0, 0.0, 0.0), quaternion=(0.0, 0.0, 0.0, 1.0)) -> np.ndarray:
    """4x4 transform from a translation and a quaternion ``[x, y, z, w]``."""
    T = np.eye(4)
    T[:3, :3] = quat_to_matrix(quaternion)
    T[:3, 3] = np.asarray(position, dtype=float)
    return T


def rotation_transform(axis, angle: float, position=(0.0, 0.0, 0.0)) -> np.ndarray:
    """4x4 transform rotating by ``angle`` radians about ``axis``, then translating."""
    axis = np.asarray(axis, dtype=float)
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(axis / np.linalg.norm(axis) * angle).as_matrix()
    T[:3, 3] = np.asarray(position, dtype=float)
    return T


def pose_to_matrix(pose: Pose) -> np.ndarray:
    """``T_frame_object`` of a :class:`Pose` as a 4x4 matrix."""
    return make_transform(pose.position, pose.quaternion)


def matrix_to_pose(T, frame: str = "world", decimals: int | None = 9) -> Pose:
    """A :class:`Pose` in ``frame`` from a 4x4 matrix; values rounded to ``decimals`` so that
    files written from it are reproducible byte for byte (None: no rounding)."""
    T = np.asarray(T, dtype=float)
    position, quaternion = T[:3, 3], matrix_to_quat(T[:3, :3])
    if decimals is not None:
        position = np.round(position, decimals) + 0.0  # + 0.0 turns -0.0 into 0.0
        quaternion = np.round(quaternion, decimals) + 0.0
    return Pose(
        position=tuple(float(v) for v in position),
        quaternion=tuple(float(v) for v in quaternion),
        frame=frame,
    )


def invert(T) -> np.ndarray:
    """Inverse of a rigid transform (``T_b_a`` from ``T_a_b``), exact for rotations."""
    T = np.asarray(T, dtype=float)
    R, t = T[:3, :3], T[:3, 3]
    out = np.eye(4)
    out[:3, :3] = R.T
    out[:3, 3] = -R.T @ t
    return out


def compose(*transforms) -> np.ndarray:
    """``T_a_b @ T_b_c @ ...`` -> ``T_a_z``."""
    out = np.eye(4)
    for T in transforms:
        out = out @ np.asarray(T, dtype=float)
    return out


def transform_points(T, points) -> np.ndarray:
    """Apply ``T_a_b`` to an (N, 3) array of points in frame b; returns them in frame a."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    T = np.asarray(T, dtype=float)
    return points @ T[:3, :3].T + T[:3, 3]


def look_at(eye, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """``T_world_camera`` (OpenCV axes) of a camera at ``eye`` looking at ``target``."""
    eye, target, up = (np.asarray(v, dtype=float) for v in (eye, target, up))
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-9:
        raise ValueError("look_at: the viewing direction is parallel to 'up'")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, y, z, eye
    return T


def interpolate(T0, T1, s: float) -> np.ndarray:
    """The pose a fraction ``s`` in [0, 1] of the way from ``T0`` to ``T1``: linear in
    translation, spherical-linear in rotation (the shorter way)."""
    T0, T1 = np.asarray(T0, dtype=float), np.asarray(T1, dtype=float)
    r0, r1 = Rotation.from_matrix(T0[:3, :3]), Rotation.from_matrix(T1[:3, :3])
    delta = (r0.inv() * r1).as_rotvec()
    out = np.eye(4)
    out[:3, :3] = (r0 * Rotation.from_rotvec(delta * s)).as_matrix()
    out[:3, 3] = (1.0 - s) * T0[:3, 3] + s * T1[:3, 3]
    return out


def rotation_angle(T_a, T_b) -> float:
    """Angle in radians of the rotation between two poses."""
    R = np.asarray(T_a, dtype=float)[:3, :3].T @ np.asarray(T_b, dtype=float)[:3, :3]
    return float(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)))


def relative_pose(T_a_b, T_a_c) -> np.ndarray:
    """``T_b_c``: the pose of frame c in frame b, from both poses in a common frame a
    (``inv(T_a_b) @ T_a_c``). The assembled pose of a leg relative to the table top is
    ``relative_pose(T_camera_top, T_camera_leg)``."""
    return invert(T_a_b) @ np.asarray(T_a_c, dtype=float)


def object_frame(object_id: str) -> str:
    """The frame name of an object: ``object:<id>``, where the id is the object instance's
    name as plans and scenes write it (``table_top``, ``leg#2``)."""
    return f"object:{object_id}"


def frame_object(frame: str) -> str | None:
    """The object id of an ``object:<id>`` frame name, None for other frames."""
    return frame[len("object:") :] if frame.startswith("object:") else None


# --------------------------------------------------------------------------- pose interpretation
#
# A plan's poses are seen in the demonstration camera (frame c1); the robot cell sees the same
# anchor object (the table top) in its setup camera (frame c2). With the anchor as the common
# reference, a part pose seen in c1 becomes a pose in c2, and the cell's calibration
# ``T_world_c2`` takes it to the world frame. Every step is a full SE(3) composition.


def camera_to_camera(T_c1_anchor, T_c2_anchor) -> np.ndarray:
    """``T_c1_c2``: the setup camera in the demonstration camera's frame, from the anchor seen
    in both (``T_c1_anchor @ inv(T_c2_anchor)``)."""
    return np.asarray(T_c1_anchor, dtype=float) @ invert(T_c2_anchor)


def transfer_pose(T_c1_part, T_c1_anchor, T_c2_anchor) -> np.ndarray:
    """``T_c2_part``: a part pose seen in the demonstration camera, in the setup camera's frame
    (``inv(T_c1_c2) @ T_c1_part``). Equal to ``T_c2_anchor @ relative_pose(T_c1_anchor,
    T_c1_part)``: the part keeps its pose relative to the anchor."""
    return invert(camera_to_camera(T_c1_anchor, T_c2_anchor)) @ np.asarray(T_c1_part, dtype=float)


def anchored_to_camera(T_anchor_part, T_camera_anchor) -> np.ndarray:
    """``T_camera_part`` of a pose stored relative to the anchor, given the anchor as a camera
    sees it."""
    return np.asarray(T_camera_anchor, dtype=float) @ np.asarray(T_anchor_part, dtype=float)


def interpret_pose(T_anchor_part, T_setup_anchor, T_world_setup) -> np.ndarray:
    """``T_world_part``: a plan pose relative to the anchor, through the anchor as the setup
    camera observes it, into the cell's world frame (``T_world_setup @ T_setup_anchor @
    T_anchor_part``)."""
    return np.asarray(T_world_setup, dtype=float) @ anchored_to_camera(
        T_anchor_part, T_setup_anchor
    )


def translation_only_transfer(t_c1_part, t_c1_anchor, t_c2_anchor) -> np.ndarray:
    """The paper's equation 5 as a transfer: ``t¹ = t₂¹ + t²`` gives the offset between the
    cameras as ``t₂¹ = t¹_anchor - t²_anchor`` and the part in c2 as ``t¹_part - t₂¹``. Exact
    only when both cameras share an orientation; kept to measure how far it is off otherwise
    (``foonkit`` uses :func:`transfer_pose`)."""
    t_c2_in_c1 = np.asarray(t_c1_anchor, dtype=float) - np.asarray(t_c2_anchor, dtype=float)
    return np.asarray(t_c1_part, dtype=float) - t_c2_in_c1


def pose_error(T_a, T_b) -> tuple[float, float]:
    """(position error in metres, rotation error in radians) between two poses."""
    T_a, T_b = np.asarray(T_a, dtype=float), np.asarray(T_b, dtype=float)
    return float(np.linalg.norm(T_a[:3, 3] - T_b[:3, 3])), rotation_angle(T_a, T_b)
