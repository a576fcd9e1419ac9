"""The default scenes of the bundled furniture (``examples/ikea/<name>/scene.json``).

The camera follows the paper (section 4.3): a Kinect v1 (640 x 480, f = 525 px) about 1 m
from the front-right corner of the workbench, looking at the work area.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..geometry import look_at, matrix_to_pose
from ..io.atomic import write_text_atomic
from ..schema.common import Pose
from ..schema.scene import (
    Camera,
    Furniture,
    Intrinsics,
    Lighting,
    PlacementRange,
    Robot,
    Scene,
    ScenePart,
    Workbench,
)

#: Kinect v1 colour camera intrinsics at 640 x 480 (the usual calibration, OpenCV convention).
KINECT = {"width": 640, "height": 480, "fx": 525.0, "fy": 525.0, "cx": 319.5, "cy": 239.5}

#: A leg lying on its side: its axis (+z) along world +x (90 degrees about y).
LYING = (0.0, float(np.sqrt(0.5)), 0.0, float(np.sqrt(0.5)))


def _camera(bench_x: float, bench_y: float, target, distance: float, height: float) -> Camera:
    corner = np.array([bench_x / 2, -bench_y / 2, 0.0])
    horizontal = np.sqrt(max(distance**2 - height**2, 0.0) / 2.0)
    eye = corner + [horizontal, -horizontal, height]
    T = look_at(eye, target)
    return Camera(
        name="kinect",
        intrinsics=Intrinsics(**KINECT),
        T_world_camera=matrix_to_pose(T, "world", 6),
        near=0.1,
        far=4.0,
        target=tuple(float(v) for v in target),
        position_jitter=0.08,
        target_jitter=0.05,
    )


def _range(lo, hi, yaw=(0.0, 0.0), base=(0.0, 0.0, 0.0, 1.0)) -> PlacementRange:
    return PlacementRange(
        position_min=lo, position_max=hi, yaw_min=yaw[0], yaw_max=yaw[1], base_quaternion=base
    )


def _robot(x: float, y: float) -> Robot:
    return Robot(
        model="ur5e",
        gripper="robotiq_2f_85",
        base_pose=Pose(position=(x, y, 0.0), quaternion=(0.0, 0.0, 0.0, 1.0), frame="world"),
        home=[0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    )


def side_table_scene() -> Scene:
    """Top upright on the left, the four legs lying side by side on the right."""
    parts = [
        ScenePart(
            id="table_top",
            placement_range=_range((-0.23, -0.03, 0.02), (-0.21, 0.03, 0.02), (-0.2, 0.2)),
        )
    ]
    for k in range(4):
        x = 0.08 + 0.08 * k
        parts.append(
            ScenePart(
                id=f"leg#{k + 1}",
                placement_range=_range(
                    (x - 0.012, 0.12, 0.02), (x + 0.012, 0.16, 0.02), (1.45, 1.69), LYING
                ),
            )
        )
    return Scene(
        name="IKEA side table on a workbench",
        furniture=Furniture(name="side_table"),
        workbench=Workbench(size=(0.9, 0.6, 0.75)),
        parts=parts,
        cameras=[_camera(0.9, 0.6, (0.0, 0.0, 0.12), 1.0, 0.65)],
        lighting=Lighting(direction_jitter=0.4, intensity_jitter=0.15),
        robot=_robot(0.0, 0.55),
    )


def coffee_table_scene() -> Scene:
    """The LACK coffee table: top on the left, shelf on the right, legs in front."""
    parts = [
        ScenePart(
            id="table_top",
            placement_range=_range((-0.50, 0.22, 0.0255), (-0.44, 0.28, 0.0255), (-0.1, 0.1)),
        ),
        ScenePart(
            id="shelf",
            placement_range=_range((0.49, 0.27, 0.0064), (0.55, 0.33, 0.0064), (-0.1, 0.1)),
        ),
    ]
    for k in range(4):
        x = -0.45 + 0.14 * k
        parts.append(
            ScenePart(
                id=f"leg#{k + 1}",
                placement_range=_range(
                    (x - 0.02, -0.28, 0.0255), (x + 0.02, -0.22, 0.0255), (1.47, 1.67), LYING
                ),
            )
        )
    return Scene(
        name="IKEA LACK coffee table on a workbench",
        furniture=Furniture(name="coffee_table"),
        workbench=Workbench(size=(2.0, 1.4, 0.75)),
        parts=parts,
        cameras=[_camera(2.0, 1.4, (-0.05, 0.0, 0.15), 1.3, 0.9)],
        lighting=Lighting(direction_jitter=0.4, intensity_jitter=0.15),
        robot=_robot(0.0, 0.95),
    )


DEFAULT_SCENES = {"side_table": side_table_scene, "coffee_table": coffee_table_scene}


def scene_json(scene: Scene) -> str:
    data = scene.model_dump(mode="json", exclude_defaults=True)
    data = {"schema_version": scene.schema_version, "kind": scene.kind, **data}
    return json.dumps(data, indent=2, sort_keys=True) + "\n"


def write_default_scenes(examples: str | Path) -> None:
    for name, make in DEFAULT_SCENES.items():
        folder = Path(examples) / name
        if (folder / "parts.json").is_file():
            write_text_atomic(folder / "scene.json", scene_json(make()))
