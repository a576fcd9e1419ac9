"""The motion model: what a simulated execution looked like over time.

``foonkit execute --record DIR`` writes ``DIR/motion.json``: the run sampled at a fixed rate of
simulated time (``rate``, Hz). Each sample holds the robot's joint positions (``robot.joints``,
in that order), the world pose of every part that moved since the previous sample (every part
at the first sample, so a part's pose at any time is its pose at the latest sample naming it)
and the part in the gripper. Beside the samples: the robot (its URDF, written beside the
record, and its base pose), the furniture the parts' meshes come from, the setup camera the
snapshots (``DIR/snapshots/<unit>.png``) were taken with, and when each unit started and ended
on the same clock. ``foonkit view`` replays it in rerun.

A part pose is seven numbers: the position (metres, world) then the orientation as a unit
quaternion ``[x, y, z, w]``.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, ValidationInfo, field_validator, model_validator

from .common import Pose, StrictModel
from .scene import RGBA, Intrinsics, Vec3
from .trace import StatusValue

MOTION_SCHEMA_VERSION = "1.0"

#: ``x, y, z, qx, qy, qz, qw``: a world pose as seven numbers (metres, unit quaternion).
PoseVector = tuple[float, float, float, float, float, float, float]


class MotionRobot(StrictModel):
    """The robot as the executor simulated it."""

    urdf: str = Field(
        min_length=1,
        description="URDF file of the robot (relative to the motion file); meshes are named "
        "relative to it or as package://<python package>/<path>",
    )
    T_world_base: Pose = Field(description="pose of the URDF's root link (world)")
    joints: list[str] = Field(
        min_length=1, description="names of the recorded joints, the order of every sample's q"
    )


class MotionFurniture(StrictModel):
    """Where the parts' meshes come from."""

    name: str = Field(min_length=1, description="furniture name: side_table, coffee_table, ...")
    parts_file: str | None = Field(
        default=None,
        description="the furniture file the executor read (absolute, or relative to the motion "
        "file); when it is not there, the bundled furniture of that name",
    )


class MotionPart(StrictModel):
    id: str = Field(min_length=1, description="part instance id: leg#2")
    label: str | None = Field(default=None, description="part class: table_top, leg, ...")
    color: RGBA | None = Field(default=None, description="RGBA in [0, 1] the scene gives it")


class MotionCamera(StrictModel):
    """The setup camera the snapshots were rendered from (OpenCV axes)."""

    name: str = Field(min_length=1)
    intrinsics: Intrinsics
    T_world_camera: Pose


class MotionSample(StrictModel):
    """The cell at one instant of simulated time."""

    t: float = Field(ge=0, description="simulated seconds since the run started")
    q: list[float] = Field(description="joint positions (rad), in the order of robot.joints")
    parts: dict[str, PoseVector] = Field(
        default_factory=dict,
        description="world pose of each part that moved since the previous sample (all at the "
        "first): x, y, z, qx, qy, qz, qw",
    )
    grasped: str | None = Field(default=None, description="the part the gripper holds")


class MotionUnit(StrictModel):
    """One unit of the program on the record's clock."""

    unit: str = Field(min_length=1)
    action: str = Field(min_length=1)
    part: str | None = Field(default=None, description="the part it acts on (its part role)")
    status: StatusValue = Field(description="as in the trace; invalid for a unit never started")
    message: str | None = None
    start: float | None = Field(default=None, ge=0, description="simulated seconds")
    end: float | None = Field(default=None, ge=0, description="simulated seconds")
    snapshot: str | None = Field(
        default=None, description="setup camera image at the unit's end (relative path)"
    )

    @model_validator(mode="after")
    def _in_order(self) -> MotionUnit:
        if self.start is not None and self.end is not None and self.end < self.start:
            raise ValueError(f"ends ({self.end}) before it starts ({self.start})")
        return self


class Motion(StrictModel):
    """A motion record."""

    schema_version: Literal["1.0"] = MOTION_SCHEMA_VERSION
    kind: Literal["motion"] = "motion"
    executor: str = Field(min_length=1)
    program: str | None = Field(default=None, description="program or plan file it ran")
    seed: int | None = None
    rate: float = Field(gt=0, description="samples per simulated second")
    duration: float = Field(ge=0, description="simulated seconds of the whole run")
    robot: MotionRobot
    furniture: MotionFurniture
    parts: list[MotionPart] = Field(min_length=1)
    workbench: Vec3 | None = Field(
        default=None, description="workbench size (metres); its top face is the plane z = 0"
    )
    camera: MotionCamera | None = None
    start_snapshot: str | None = Field(
        default=None, description="setup camera image before the first unit (relative path)"
    )
    samples: list[MotionSample] = Field(min_length=1)
    units: list[MotionUnit] = Field(default_factory=list)

    @field_validator("samples")
    @classmethod
    def _samples_fit(cls, samples: list[MotionSample], info: ValidationInfo):
        """Rules the schema cannot say: one position per joint, every part at the first
        sample, parts the record lists, times in order."""
        if "robot" not in info.data or "parts" not in info.data:
            return samples  # already reported
        joints, parts = len(info.data["robot"].joints), {p.id for p in info.data["parts"]}
        missing = parts - set(samples[0].parts) if samples else set()
        if missing:
            raise ValueError(
                "the first sample must give every part's pose; missing: "
                + ", ".join(sorted(missing))
            )
        last = -1.0
        for i, sample in enumerate(samples):
            if len(sample.q) != joints:
                raise ValueError(
                    f"samples[{i}]: expected {joints} joint positions (one per robot.joints), "
                    f"found {len(sample.q)}"
                )
            if sample.t < last:
                raise ValueError(f"samples[{i}]: time {sample.t} comes before {last}")
            last = sample.t
            unknown = set(sample.parts) | ({sample.grasped} - {None})
            unknown -= parts
            if unknown:
                raise ValueError(
                    f"samples[{i}]: {', '.join(sorted(unknown))} is not one of the parts"
                )
        return samples
