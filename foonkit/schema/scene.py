"""The scene model: a workbench, the furniture parts on it, cameras, lighting and the robot.

A scene says where things are before an assembly starts. ``foonkit synth`` renders
demonstrations in it (randomising what the ``*_range`` and ``jitter`` fields allow) and the
executors set up the robot cell from it. Paths are relative to the scene file.
Every pose is in the ``world`` frame: z up, the origin at the centre of the workbench top.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from .common import Pose, StrictModel

SCHEMA_VERSION = "1.0"

Vec3 = tuple[float, float, float]
RGBA = tuple[float, float, float, float]


class Workbench(StrictModel):
    """A box whose top face is the world plane z = 0."""

    size: Vec3 = Field(description="extent in metres (x, y, z); the top face is at z = 0")
    color: RGBA = Field(default=(0.55, 0.55, 0.58, 1.0), description="RGBA in [0, 1]")


class PlacementRange(StrictModel):
    """A box of allowed positions and a yaw interval; a placement is drawn uniformly in it."""

    position_min: Vec3 = Field(description="lower corner (world, metres)")
    position_max: Vec3 = Field(description="upper corner (world, metres)")
    yaw_min: float = Field(default=0.0, description="radians about world z")
    yaw_max: float = Field(default=0.0, description="radians about world z")
    base_quaternion: tuple[float, float, float, float] = Field(
        default=(0.0, 0.0, 0.0, 1.0),
        description="orientation applied before the yaw (e.g. a leg lying on its side), xyzw",
    )


class ScenePart(StrictModel):
    """One part instance of the furniture and where it starts."""

    id: str = Field(min_length=1, description="part instance id in the furniture file: leg#2")
    placement: Pose | None = Field(default=None, description="fixed initial pose (world)")
    placement_range: PlacementRange | None = Field(
        default=None, description="random initial pose; used when placement is absent"
    )
    color: RGBA | None = Field(default=None, description="RGBA; the furniture default if absent")


class Furniture(StrictModel):
    name: str = Field(min_length=1, description="side_table, coffee_table, ...")
    parts_file: str = Field(
        default="parts.json", description="furniture file (part models, sites, assembled poses)"
    )


class Intrinsics(StrictModel):
    """Pinhole intrinsics in pixels for an image of width x height."""

    width: int = Field(gt=0)
    height: int = Field(gt=0)
    fx: float = Field(gt=0)
    fy: float = Field(gt=0)
    cx: float
    cy: float


class Camera(StrictModel):
    """A camera: intrinsics, its pose ``T_world_camera`` (OpenCV axes: x right, y down,
    z forward) and how far ``foonkit synth`` may move it."""

    name: str = Field(min_length=1)
    intrinsics: Intrinsics
    T_world_camera: Pose
    near: float = Field(default=0.1, gt=0, description="clip distance in metres")
    far: float = Field(default=4.0, gt=0, description="clip distance in metres")
    target: Vec3 | None = Field(
        default=None, description="world point it looks at (used when jittering the pose)"
    )
    position_jitter: float = Field(default=0.0, ge=0, description="metres, uniform per axis")
    target_jitter: float = Field(default=0.0, ge=0, description="metres, uniform per axis")


class Lighting(StrictModel):
    """One directional light as the renderer models it (TinyRenderer coefficients)."""

    direction: Vec3 = Field(default=(0.4, -0.3, 1.0), description="towards the light (world)")
    color: Vec3 = Field(default=(1.0, 1.0, 1.0))
    ambient: float = Field(default=0.6, ge=0)
    diffuse: float = Field(default=0.35, ge=0)
    specular: float = Field(default=0.05, ge=0)
    shadows: bool = True
    direction_jitter: float = Field(default=0.0, ge=0, description="uniform per axis")
    intensity_jitter: float = Field(default=0.0, ge=0, description="relative, on ambient/diffuse")


class Robot(StrictModel):
    """The robot arm of the cell (for the executors)."""

    model: str = Field(description="robot model: a URDF path or a known name such as 'ur5e'")
    gripper: str | None = Field(default=None, description="gripper model, e.g. 'robotiq_2f_85'")
    base_pose: Pose = Field(description="pose of the robot base (world)")
    home: list[float] | None = Field(default=None, description="initial joint positions (rad)")


class Randomisation(StrictModel):
    """What ``foonkit synth`` varies per seed besides placements and cameras."""

    shuffle_leg_order: bool = True
    color_jitter: float = Field(default=0.06, ge=0, description="uniform per RGB channel")
    duration_jitter: float = Field(default=0.25, ge=0, description="relative, per action")
    lay_down_probability: float = Field(
        default=0.15,
        ge=0,
        le=1,
        description="chance a picked-up leg is laid down and picked up again",
    )


class Scene(StrictModel):
    schema_version: Literal["1.0"] = SCHEMA_VERSION
    kind: Literal["scene"] = "scene"
    name: str | None = None
    furniture: Furniture
    workbench: Workbench
    parts: list[ScenePart] = Field(min_length=1)
    cameras: list[Camera] = Field(min_length=1)
    lighting: Lighting = Field(default_factory=Lighting)
    robot: Robot | None = None
    randomisation: Randomisation = Field(default_factory=Randomisation)
