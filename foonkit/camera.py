"""The one camera model: a pinhole camera with its pose and clip distances.

OpenCV conventions (DESIGN.md): pixel centres at integer coordinates, x right, y down, z along
the optical axis. ``T_world_camera`` is the camera's pose in the world (None when unknown, as
for a real video). Scenes (``foonkit.schema.scene.Camera``) and recordings (``camera.json``)
are files that describe a camera; this is what code computes with.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .geometry import pose_to_matrix, transform_points
from .schema.scene import Camera as SceneCamera


@dataclass(frozen=True, eq=False)
class PinholeCamera:
    """Intrinsics in pixels for a ``width`` x ``height`` image, pose, and clips in metres."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    T_world_camera: np.ndarray | None = None
    near: float = 0.1
    far: float = 4.0

    @classmethod
    def from_K(cls, K, width: int, height: int, **kw) -> PinholeCamera:
        """A camera from a 3x3 intrinsics matrix."""
        K = np.asarray(K, dtype=float)
        return cls(int(width), int(height), K[0, 0], K[1, 1], K[0, 2], K[1, 2], **kw)

    @property
    def K(self) -> np.ndarray:
        """3x3 intrinsics matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def scaled(self, width: int, height: int) -> PinholeCamera:
        """The same camera for an image resized to ``width`` x ``height`` (pixel centres stay
        on the same rays)."""
        sx, sy = width / self.width, height / self.height
        return replace(
            self,
            width=int(width),
            height=int(height),
            fx=self.fx * sx,
            fy=self.fy * sy,
            cx=(self.cx + 0.5) * sx - 0.5,
            cy=(self.cy + 0.5) * sy - 0.5,
        )

    def with_pose(self, T_world_camera) -> PinholeCamera:
        return replace(self, T_world_camera=np.asarray(T_world_camera, dtype=float))

    def project(self, points_camera) -> tuple[np.ndarray, np.ndarray]:
        """Pixel coordinates (N, 2) and depths (N,) of points in the camera frame."""
        p = np.asarray(points_camera, dtype=float).reshape(-1, 3)
        z = p[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            uv = np.stack([self.fx * p[:, 0] / z + self.cx, self.fy * p[:, 1] / z + self.cy], 1)
        return uv, z

    def project_world(self, points_world) -> tuple[np.ndarray, np.ndarray]:
        """Pixel coordinates and depths of points in the world frame (needs the pose)."""
        if self.T_world_camera is None:
            raise ValueError("the camera's pose is unknown")
        T_camera_world = np.linalg.inv(self.T_world_camera)
        return self.project(transform_points(T_camera_world, points_world))

    def backproject(self, depth, pixels=None) -> np.ndarray:
        """Points in the camera frame of a depth image (H, W) in metres: (H, W, 3), or (N, 3)
        for ``pixels`` given as (N, 2) integer (u, v) coordinates."""
        depth = np.asarray(depth, dtype=float)
        if pixels is None:
            v, u = np.mgrid[0 : depth.shape[0], 0 : depth.shape[1]]
            z = depth
        else:
            pixels = np.asarray(pixels)
            u, v = pixels[:, 0], pixels[:, 1]
            z = depth[v, u]
        x = (u - self.cx) / self.fx * z
        y = (v - self.cy) / self.fy * z
        return np.stack([x, y, z], axis=-1)


def scene_camera(camera: SceneCamera) -> PinholeCamera:
    """The pinhole camera a scene file describes (its intrinsics, pose and clips)."""
    k = camera.intrinsics
    return PinholeCamera(
        width=k.width,
        height=k.height,
        fx=k.fx,
        fy=k.fy,
        cx=k.cx,
        cy=k.cy,
        T_world_camera=pose_to_matrix(camera.T_world_camera),
        near=camera.near,
        far=camera.far,
    )
