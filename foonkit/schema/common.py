"""Shared value types: poses, frame spans, and the base model every schema uses."""

from __future__ import annotations

import math

from pydantic import BaseModel, ConfigDict, Field


class StrictModel(BaseModel):
    """Base for every file model: unknown keys are errors, so typos do not pass silently."""

    model_config = ConfigDict(extra="forbid", populate_by_name=True)


class Pose(StrictModel):
    """A rigid pose ``T_frame_object``: position in metres and orientation as a unit quaternion.

    ``frame`` names the frame the pose is expressed in: ``world``, ``demo_camera``,
    ``setup_camera`` or ``object:<id>`` (relative to another object, e.g. the table top).
    The quaternion is ``[x, y, z, w]`` (pybullet, scipy and rerun order). Non-finite values and
    non-unit quaternions are left to the validator, which reports them with a location.
    """

    position: tuple[float, float, float] = Field(description="translation in metres")
    quaternion: tuple[float, float, float, float] = Field(
        description="orientation, [x, y, z, w], unit length"
    )
    frame: str = Field(
        default="world",
        description="frame the pose is expressed in: world, demo_camera, setup_camera, object:<id>",
    )

    def is_finite(self) -> bool:
        return all(math.isfinite(v) for v in (*self.position, *self.quaternion))


class FrameSpan(StrictModel):
    """Inclusive range of demonstration frames an action was seen in."""

    start: int = Field(description="first frame index (inclusive)")
    end: int = Field(description="last frame index (inclusive)")
