"""Pydantic models of every foonkit file: the source of truth for the JSON Schemas."""

from .common import FrameSpan, Pose, StrictModel
from .plan import (
    SCHEMA_VERSION,
    ActionNode,
    FunctionalUnit,
    Metadata,
    ObjectNode,
    Plan,
    State,
    UnitObject,
)

__all__ = [
    "SCHEMA_VERSION",
    "ActionNode",
    "FrameSpan",
    "FunctionalUnit",
    "Metadata",
    "ObjectNode",
    "Plan",
    "Pose",
    "State",
    "StrictModel",
    "UnitObject",
]
