"""The trace model: what an executor did, unit by unit and primitive by primitive.

Every executor writes the same trace (``foonkit execute -o trace.json``): the status of each
unit (py_trees-style: ``success``, ``failure``, ``unsupported``, ``skipped``; ``invalid`` for a
unit never started), per primitive what planning and execution measured, and at the end the
pose error of every part against its assembled pose.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field

from .common import StrictModel

TRACE_SCHEMA_VERSION = "1.0"

#: Status values of a unit or primitive (see ``foonkit.plugins.Status``).
StatusValue = Literal["invalid", "running", "success", "failure", "unsupported", "skipped"]


class PrimitiveRecord(StrictModel):
    """One primitive as executed."""

    kind: str = Field(min_length=1)
    status: StatusValue
    part: str | None = Field(default=None, description="part it moved or acted on")
    index: int | None = Field(
        default=None, ge=0, description="index of the program primitive it carried out"
    )
    message: str | None = None
    planning_time: float | None = Field(default=None, description="seconds spent planning")
    path_length: float | None = Field(default=None, description="joint-space length, rad")
    duration: float | None = Field(default=None, description="trajectory duration, seconds")
    tracking_error: float | None = Field(default=None, description="largest joint error, rad")
    contacts: list[str] = Field(
        default_factory=list, description="contacts the robot or held part made (body names)"
    )
    extra: dict[str, Any] = Field(default_factory=dict)


class UnitRecord(StrictModel):
    """One functional unit as executed."""

    unit: str = Field(min_length=1)
    action: str = Field(min_length=1)
    status: StatusValue
    message: str | None = None
    wall_time: float | None = Field(default=None, description="seconds it took to run")
    primitives: list[PrimitiveRecord] = Field(default_factory=list)


class PartResult(StrictModel):
    """A part's final pose against its assembled pose relative to the anchor."""

    part: str = Field(min_length=1)
    matched: str | None = Field(
        default=None,
        description="the part whose assembled pose it was compared with (identical parts are "
        "interchangeable: the matching with the least total position error)",
    )
    position_error: float = Field(description="metres")
    rotation_error: float = Field(description="radians")
    ok: bool = Field(description="within the success tolerances")


class Trace(StrictModel):
    """An execution trace."""

    schema_version: Literal["1.0"] = TRACE_SCHEMA_VERSION
    kind: Literal["trace"] = "trace"
    executor: str = Field(min_length=1)
    program: str | None = Field(default=None, description="program or plan file it ran")
    seed: int | None = None
    pose_source: str | None = Field(
        default=None, description="where part poses came from: simulation, estimated, ..."
    )
    success: bool = False
    message: str | None = None
    units: list[UnitRecord] = Field(default_factory=list)
    parts: list[PartResult] = Field(default_factory=list)
    final_state: str | None = Field(default=None, description="file with the final part poses")
    extra: dict[str, Any] = Field(default_factory=dict)
