"""Headless RGB-D rendering with pybullet's TinyRenderer (CPU, no display, no GPU).

The renderer loads the workbench, a floor, the part URDFs and the hand proxy into a DIRECT
pybullet client, moves the bodies to the poses of one frame and renders RGB, metric depth
(z along the optical axis, from the depth buffer with the near/far clips) and a
segmentation image of body ids. Intrinsics are honoured exactly through an OpenGL
projection matrix built from K (OpenCV convention: pixel centres at integer coordinates).
"""

from __future__ import annotations

import contextlib
import os
import sys
from dataclasses import dataclass

import numpy as np

from ..camera import PinholeCamera
from ..errors import InputError
from ..geometry import T_GL_CV, invert, matrix_to_quat
from ..io.furniture import Furniture
from .script import HAND_SIZE

HAND_COLOR = (0.86, 0.66, 0.52, 1.0)
FLOOR_COLOR = (0.35, 0.33, 0.30, 1.0)


@contextlib.contextmanager
def quiet_c_stdout():
    """Silence what C code prints on stdout and stderr inside the block: pybullet prints a
    build banner when it loads and connects, which would end up in the output of
    ``foonkit synth``. Only wrap calls that report failures by raising."""
    sys.stdout.flush()
    sys.stderr.flush()
    try:
        saved = [os.dup(1), os.dup(2)]
    except OSError:  # no usable stdout/stderr: nothing to protect
        yield
        return
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), 1)
            os.dup2(devnull.fileno(), 2)
            try:
                yield
            finally:
                _flush_c_stdout()  # C keeps the text in its buffer until flushed
    finally:
        for fd, copy in ((1, saved[0]), (2, saved[1])):
            os.dup2(copy, fd)
            os.close(copy)


def _flush_c_stdout() -> None:
    try:
        import ctypes

        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):  # no C runtime reachable: the banner shows, harmless
        pass


def import_pybullet():
    """``import pybullet``; an ImportError becomes an error that names the extra."""
    try:
        with quiet_c_stdout():
            import pybullet
    except ImportError:
        raise InputError("foonkit synth needs pybullet: pip install 'foonkit[sim]'") from None
    return pybullet


def gl_projection(camera: PinholeCamera) -> list[float]:
    """OpenGL projection (column-major, as pybullet wants it) equal to the camera's K."""
    w, h, n, f = camera.width, camera.height, camera.near, camera.far
    P = np.zeros((4, 4))
    P[0, 0] = 2.0 * camera.fx / w
    # TinyRenderer samples each pixel half a pixel off the OpenGL pixel centre (measured with
    # boxes at known points, tests/synth/test_render.py): these offsets put pixel centres at
    # integer (u, v) as K assumes.
    P[0, 2] = 1.0 - 2.0 * camera.cx / w
    P[1, 1] = 2.0 * camera.fy / h
    P[1, 2] = 2.0 * (camera.cy + 1.0) / h - 1.0
    P[2, 2] = -(f + n) / (f - n)
    P[2, 3] = -2.0 * f * n / (f - n)
    P[3, 2] = -1.0
    return P.T.flatten().tolist()


def gl_view(camera: PinholeCamera) -> list[float]:
    """OpenGL view matrix (column-major): world -> OpenGL camera axes."""
    return (T_GL_CV @ invert(camera.T_world_camera)).T.flatten().tolist()


@dataclass
class Light:
    direction: tuple[float, float, float]
    color: tuple[float, float, float]
    ambient: float
    diffuse: float
    specular: float
    shadows: bool


class Renderer:
    """One pybullet DIRECT client holding the scene's bodies."""

    def __init__(
        self,
        furniture: Furniture,
        colors: dict[str, tuple[float, float, float, float]],
        bench_size,
        bench_color,
    ) -> None:
        p = import_pybullet()
        self.p = p
        with quiet_c_stdout():
            self.client = p.connect(p.DIRECT)
        c = {"physicsClientId": self.client}
        sx, sy, sz = bench_size
        bench = p.createVisualShape(
            p.GEOM_BOX, halfExtents=[sx / 2, sy / 2, sz / 2], rgbaColor=bench_color, **c
        )
        p.createMultiBody(0, -1, bench, basePosition=[0, 0, -sz / 2], **c)
        floor = p.createVisualShape(
            p.GEOM_BOX, halfExtents=[4, 4, 0.01], rgbaColor=FLOOR_COLOR, **c
        )
        p.createMultiBody(0, -1, floor, basePosition=[0, 0, -sz - 0.01], **c)
        self.bodies: dict[str, int] = {}
        self.class_of_body: dict[int, int] = {}
        self.part_of_body: dict[int, str] = {}
        for part in furniture.parts:
            try:
                with quiet_c_stdout():
                    body = p.loadURDF(str(part.model.urdf_file), useFixedBase=True, **c)
            except p.error:
                self.close()
                raise InputError(
                    f"pybullet cannot load the URDF of part {part.id!r} (or a mesh it names)",
                    where=str(part.model.urdf_file),
                ) from None
            p.changeVisualShape(body, -1, rgbaColor=list(colors[part.id]), **c)
            self.bodies[part.id] = body
            self.class_of_body[body] = part.model.class_id
            self.part_of_body[body] = part.id
        hand = p.createVisualShape(
            p.GEOM_BOX, halfExtents=[v / 2 for v in HAND_SIZE], rgbaColor=HAND_COLOR, **c
        )
        self.hand = p.createMultiBody(0, -1, hand, basePosition=[0, 0, -5], **c)

    def close(self) -> None:
        if self.client is not None:
            self.p.disconnect(self.client)
            self.client = None

    def __enter__(self) -> Renderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def set_poses(self, T_world: dict[str, np.ndarray], T_world_hand: np.ndarray) -> None:
        for part_id, T in T_world.items():
            self._place(self.bodies[part_id], T)
        self._place(self.hand, T_world_hand)

    def _place(self, body: int, T: np.ndarray) -> None:
        self.p.resetBasePositionAndOrientation(
            body, T[:3, 3].tolist(), matrix_to_quat(T[:3, :3]).tolist(), physicsClientId=self.client
        )

    def render(
        self, camera: PinholeCamera, light: Light
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """RGB (H, W, 3) uint8, depth (H, W) float metres (0 where nothing is within the far
        clip) and segmentation (H, W) int32 body ids (-1 = nothing)."""
        p = self.p
        _, _, rgba, zbuf, seg = p.getCameraImage(
            camera.width,
            camera.height,
            viewMatrix=gl_view(camera),
            projectionMatrix=gl_projection(camera),
            renderer=p.ER_TINY_RENDERER,
            lightDirection=list(light.direction),
            lightColor=list(light.color),
            lightAmbientCoeff=light.ambient,
            lightDiffuseCoeff=light.diffuse,
            lightSpecularCoeff=light.specular,
            shadow=1 if light.shadows else 0,
            physicsClientId=self.client,
        )
        shape = (camera.height, camera.width)
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(shape + (4,))[:, :, :3].copy()
        z = np.asarray(zbuf, dtype=np.float64).reshape(shape)
        n, f = camera.near, camera.far
        depth = f * n / (f - (f - n) * z)
        depth[z >= 1.0] = 0.0
        seg = np.asarray(seg, dtype=np.int32).reshape(shape)
        return rgb, depth, seg

    def class_mask(self, seg: np.ndarray) -> np.ndarray:
        """Part-class ids (uint8) from body ids; background, workbench and hand are 0."""
        lut = np.zeros(max(self.class_of_body) + 2, dtype=np.uint8)
        for body, cls in self.class_of_body.items():
            lut[body] = cls
        ids = np.where((seg >= 0) & (seg < len(lut)), seg, len(lut) - 1)
        return lut[ids]

    def instance_mask(self, seg: np.ndarray, numbers: dict[str, int]) -> np.ndarray:
        """Part-instance ids (uint8) from body ids: ``numbers`` maps a part id (``leg#2``) to
        its number in the mask (1, 2, ...); everything else is 0."""
        lut = np.zeros(max(self.part_of_body) + 2, dtype=np.uint8)
        for body, part_id in self.part_of_body.items():
            lut[body] = numbers[part_id]
        ids = np.where((seg >= 0) & (seg < len(lut)), seg, len(lut) - 1)
        return lut[ids]
