"""Where the executor's part poses come from: the setup camera, through a pose source.

A pose source returns ``T_camera_part`` for the parts the setup camera sees; the executor
takes them to the world frame with the camera's calibration ``T_world_camera``.

* :class:`SimulatedPoses`: the simulation's true poses as the camera would see them, with
  Gaussian noise on position (metres) and orientation (radians, as a random rotation
  vector) drawn from the executor's seeded generator.
* :class:`EstimatedPoses`: a pose estimator (a recognizer registered as ``pose``) run on the
  setup camera's RGB-D image of the cell, written as a one-frame recording.
"""

from __future__ import annotations

import json
import tempfile
from abc import ABC, abstractmethod
from collections.abc import Callable
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from ...errors import FoonkitError, InputError
from ...geometry import invert, pose_to_matrix

#: Default noise of simulated observations: 2 mm and 0.5 degrees (standard deviations).
DEFAULT_NOISE = (0.002, float(np.radians(0.5)))


class PoseSource(ABC):
    #: what the trace says the poses came from
    description: str = ""

    @abstractmethod
    def observe(self, parts: list[str]) -> dict[str, np.ndarray]:
        """``T_camera_part`` of each of ``parts`` the camera sees."""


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

    def observe(self, parts: list[str]) -> dict[str, np.ndarray]:
        truth = self.true_poses()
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


class EstimatedPoses(PoseSource):
    """A recognizer named ``estimator`` run on a rendered RGB-D frame of the setup camera."""

    def __init__(self, estimator, render: Callable[[], tuple], camera_json: dict) -> None:
        self.estimator, self.render, self.camera_json = estimator, render, camera_json
        self.description = f"estimated by {estimator.name!r} on the setup camera"

    def observe(self, parts: list[str]) -> dict[str, np.ndarray]:
        from PIL import Image

        rgb, depth = self.render()
        with tempfile.TemporaryDirectory(prefix="foonkit-observe-") as folder:
            root = Path(folder)
            (root / "rgb").mkdir()
            (root / "depth").mkdir()
            Image.fromarray(rgb).save(root / "rgb" / "000000.png")
            millimetres = np.clip(np.round(depth * 1000.0), 0, 65535).astype(np.uint16)
            Image.fromarray(millimetres).save(root / "depth" / "000000.png")
            (root / "camera.json").write_text(json.dumps(self.camera_json), encoding="utf-8")
            try:
                detections = self.estimator.recognize(root)
            except FoonkitError as exc:
                raise InputError(
                    f"the pose estimator cannot run on the setup camera's image ({exc.message}); "
                    "use --pose-source simulation"
                ) from None
        out = {}
        for frame in detections.frames or []:
            for obj in frame.objects:
                name = obj.label if obj.instance is None else f"{obj.label}#{obj.instance}"
                if name in parts and obj.pose is not None:
                    if obj.pose.frame not in ("camera", "setup_camera", "demo_camera"):
                        raise InputError(
                            f"the pose estimator gave {name} in frame {obj.pose.frame!r}; "
                            "expected the camera's frame"
                        )
                    out[name] = pose_to_matrix(obj.pose)
        return out
