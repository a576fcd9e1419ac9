"""The one table of document kinds: for each ``kind`` a foonkit file can declare, its model, the
JSON Schema it is published as, and its semantic checker.

Reading a document of any kind is the same three steps (``foonkit.check.load``): parse the file
(``foonkit.io``), check its structure against the published schema and the model
(``foonkit.check.structure``), then run the kind's checker. Every checker has one signature:
``checker(model, *, path, folder) -> list[Diagnostic]``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from pydantic import BaseModel

from ..diagnostics import Diagnostic
from ..errors import UnknownName

Checker = Callable[..., list[Diagnostic]]


@dataclass(frozen=True)
class Kind:
    """One document kind. Its model and checker are loaded when a document of the kind is
    first read (reading a plan needs neither the scene model nor the detections checker)."""

    name: str  #: the ``kind`` value files write
    schema: str  #: name of the published JSON Schema, ``schemas/<schema>.schema.json``
    load_model: Callable[[], type[BaseModel]]  #: the pydantic model (source of truth)
    load_checker: Callable[[], Checker | None]  #: semantic checks after the structural ones
    description: str

    @property
    def model(self) -> type[BaseModel]:
        return self.load_model()

    def check(self, model: BaseModel, path: str = "", folder: Path | None = None):
        """The kind's semantic diagnostics of ``model`` (none when it has no checker)."""
        checker = self.load_checker()
        return [] if checker is None else checker(model, path=path, folder=folder)


def _plan():
    from ..schema.plan import Plan

    return Plan


def _plan_checker():
    from .plan import check_plan

    return check_plan


def _domain():
    from ..schema.domain import Domain

    return Domain


def _domain_checker():
    from .domain import check_domain

    return check_domain


def _scene():
    from ..schema.scene import Scene

    return Scene


def _scene_checker():
    from .scene import check_scene

    return check_scene


def _detections():
    from ..schema.detections import Detections

    return Detections


def _detections_checker():
    from .detections import check_detections

    return check_detections


def _program():
    from ..schema.program import Program

    return Program


def _trace():
    from ..schema.trace import Trace

    return Trace


def _motion():
    from ..schema.motion import Motion

    return Motion


def _none():
    return None


KINDS: dict[str, Kind] = {
    kind.name: kind
    for kind in (
        Kind("plan", "plan", _plan, _plan_checker, "a FOON plan: one demonstration, acyclic"),
        Kind("network", "plan", _plan, _plan_checker, "a merged FOON network (cycles allowed)"),
        Kind("domain", "domain", _domain, _domain_checker, "object classes, states, actions"),
        Kind("scene", "scene", _scene, _scene_checker, "a workbench scene: parts, cameras, robot"),
        Kind("detections", "detections", _detections, _detections_checker, "recognizer output"),
        Kind("program", "program", _program, _none, "a plan compiled into motion primitives"),
        Kind("trace", "trace", _trace, _none, "what an executor did, unit by unit"),
        Kind("motion", "motion", _motion, _none, "an execution sampled over simulated time"),
    )
}


def kind(name: str) -> Kind:
    """The kind ``name``; ``UnknownName`` listing the known ones."""
    if name not in KINDS:
        raise UnknownName("document kind", name, KINDS)
    return KINDS[name]


def published_schemas() -> dict[str, type[BaseModel]]:
    """Schema name -> model, for every published JSON Schema."""
    return {k.schema: k.model for k in KINDS.values()}
