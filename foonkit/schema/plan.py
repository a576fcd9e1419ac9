"""The plan model (FOON): object nodes, action nodes and functional units.

A plan is a bipartite directed graph. An object node is one object instance in one state
(``leg#2 [in hand]``); an action node is one performed action (FOON's motion node). A
functional unit binds one action node to its input and output object nodes; edges run
object -> action -> object. Ids are stable strings; files are written in canonical order
(see ``foonkit.io.plan_json``) so the same plan always gives the same bytes.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field

from .common import FrameSpan, Pose, StrictModel

SCHEMA_VERSION = "1.0"


def frame_time(frame: int, fps: float | None) -> str | None:
    """A frame index as a FOON time ``m:ss.cc`` (None without a frame rate)."""
    if not fps:
        return None
    seconds = frame / fps
    return f"{int(seconds // 60)}:{seconds % 60:05.2f}"


class State(StrictModel):
    """One state of an object: ``in [bowl]`` has related object ``bowl``; ``contains {salt,
    pepper}`` has contents."""

    label: str = Field(min_length=1)
    related: str | None = Field(default=None, description="related object label ([...] in FOON)")
    contents: list[str] | None = Field(
        default=None, description="contents or ingredients ({...} in FOON)"
    )


class ObjectNode(StrictModel):
    """An object instance in a state."""

    id: str = Field(min_length=1)
    label: str = Field(min_length=1, description="object class, e.g. 'leg'")
    instance: int | None = Field(
        default=None, ge=1, description="which one of several alike objects (leg#2)"
    )
    states: list[State] = Field(default_factory=list)
    goal: bool = Field(default=False, description="a goal object ('!' in FOON)")
    category: str | None = Field(default=None, description="FOON dish category (4th field)")
    pose: Pose | None = None
    attrs: dict[str, Any] = Field(default_factory=dict, description="free-form extras")

    @property
    def name(self) -> str:
        """``label`` or ``label#instance``."""
        return self.label if self.instance is None else f"{self.label}#{self.instance}"


class ActionNode(StrictModel):
    """One performed action (FOON motion node)."""

    id: str = Field(min_length=1)
    label: str = Field(min_length=1, description="verb, e.g. 'pick_up' or 'pour'")
    roles: dict[str, str] = Field(
        default_factory=dict, description="role name -> object node id (e.g. part, base)"
    )
    span: FrameSpan | None = Field(default=None, description="demonstration frames it came from")
    start_time: str | None = Field(default=None, description="FOON time as written ('1:10')")
    end_time: str | None = Field(default=None, description="FOON time as written")
    confidence: float | None = Field(default=None, description="recogniser confidence in [0, 1]")
    success_rate: float | None = Field(default=None, description="FOON weighted success rate")
    entity: str | None = Field(default=None, description="who performs it (weighted FOON)")
    composite: bool = Field(default=False, description="a composite unit ('*' in FOON)")
    params: dict[str, Any] = Field(
        default_factory=dict, description="execution parameters (target poses, ...)"
    )
    origin: str | None = Field(
        default=None, description="where the unit was read from: file:line or file:/pointer"
    )


class UnitObject(StrictModel):
    """An object node taking part in a unit; ``moving`` is FOON's motion flag."""

    object: str = Field(min_length=1, description="object node id")
    moving: bool = Field(default=False, description="the object is moved in the action")


class FunctionalUnit(StrictModel):
    """One action node with its input and output object nodes."""

    id: str = Field(min_length=1)
    inputs: list[UnitObject]
    action: str = Field(min_length=1, description="action node id")
    outputs: list[UnitObject]

    def produced(self) -> list[str]:
        """Ids of the objects this unit makes: its outputs that are not also inputs (a tool or
        a base the action leaves unchanged is kept by the unit, not made by it)."""
        inputs = {r.object for r in self.inputs}
        return [r.object for r in self.outputs if r.object not in inputs]


class Metadata(StrictModel):
    """Where a plan came from."""

    name: str | None = None
    source: str | None = Field(default=None, description="file or recording it was made from")
    domain: str | None = Field(default=None, description="domain name it was built or checked with")
    recognizer: str | None = None
    provenance: list[str] = Field(
        default_factory=list, description="sources it was merged from (sorted)"
    )
    extra: dict[str, Any] = Field(default_factory=dict)


class Plan(StrictModel):
    """A FOON plan (one demonstration, acyclic) or network (a merged FOON, cycles allowed)."""

    schema_version: Literal["1.0"] = SCHEMA_VERSION
    kind: Literal["plan", "network"] = "plan"
    metadata: Metadata = Field(default_factory=Metadata)
    objects: list[ObjectNode] = Field(default_factory=list)
    actions: list[ActionNode] = Field(default_factory=list)
    units: list[FunctionalUnit] = Field(default_factory=list)


def producers(plan: Plan) -> dict[str, list[int]]:
    """Object id -> positions (in ``plan.units``) of the units that make it, in plan order."""
    made_by: dict[str, list[int]] = {}
    for i, unit in enumerate(plan.units):
        for object_id in unit.produced():
            made_by.setdefault(object_id, []).append(i)
    return made_by
