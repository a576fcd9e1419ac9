"""The program model: a plan compiled for a robot cell (``foonkit compile``).

A program lists, for each functional unit of the plan in execution order, the motion
primitives an executor performs (pick, place, align, screw, tighten, flip, rotate, push, ...),
each with the part it moves and its target pose in the cell's ``world`` frame (after pose
interpretation: demonstration camera -> anchor object -> setup camera -> world). Executors
(``foonkit.executors``) run programs; nothing here depends on a simulator.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field

from .common import Pose, StrictModel

PROGRAM_SCHEMA_VERSION = "1.0"


class Primitive(StrictModel):
    """One motion primitive of a unit."""

    kind: str = Field(min_length=1, description="pick, place, align, screw, tighten, flip, ...")
    part: str | None = Field(default=None, description="part instance it moves: leg#2")
    base: str | None = Field(default=None, description="part it acts against: table_top")
    target: Pose | None = Field(
        default=None,
        description="target pose of the part at the end (world; from the nominal scene poses)",
    )
    anchor_target: Pose | None = Field(
        default=None,
        description="the same target relative to the anchor (frame object:<anchor>), which an "
        "executor resolves against the anchor pose it observes",
    )
    params: dict[str, Any] = Field(default_factory=dict, description="primitive parameters")


class ProgramUnit(StrictModel):
    """The primitives of one functional unit."""

    unit: str = Field(min_length=1, description="unit id in the plan")
    action: str = Field(min_length=1, description="domain action label")
    primitive: str = Field(min_length=1, description="the domain's primitive template")
    roles: dict[str, str] = Field(default_factory=dict, description="role -> part instance id")
    primitives: list[Primitive] = Field(default_factory=list)


class Program(StrictModel):
    """A compiled plan."""

    schema_version: Literal["1.0"] = PROGRAM_SCHEMA_VERSION
    kind: Literal["program"] = "program"
    plan: str | None = Field(default=None, description="plan file it was compiled from")
    domain: str | None = None
    scene: str | None = Field(default=None, description="scene file of the cell")
    anchor: str | None = Field(default=None, description="part the plan's poses are relative to")
    furniture: str | None = Field(default=None, description="furniture name of the scene")
    units: list[ProgramUnit] = Field(default_factory=list)
    extra: dict[str, Any] = Field(default_factory=dict)
