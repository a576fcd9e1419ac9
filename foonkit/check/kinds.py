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
from ..schema.detections import Detections
from ..schema.domain import Domain
from ..schema.plan import Plan
from ..schema.program import Program
from ..schema.scene import Scene
from ..schema.trace import Trace
from .detections import check_detections
from .domain import check_domain
from .plan import check_plan
from .scene import check_scene

Checker = Callable[..., list[Diagnostic]]


@dataclass(frozen=True)
class Kind:
    """One document kind."""

    name: str  #: the ``kind`` value files write
    model: type[BaseModel]  #: the pydantic model (source of truth)
    schema: str  #: name of the published JSON Schema, ``schemas/<schema>.schema.json``
    checker: Checker | None  #: semantic checks after the structural ones
    description: str

    def check(self, model: BaseModel, path: str = "", folder: Path | None = None):
        """The kind's semantic diagnostics of ``model`` (none when it has no checker)."""
        if self.checker is None:
            return []
        return self.checker(model, path=path, folder=folder)


KINDS: dict[str, Kind] = {
    kind.name: kind
    for kind in (
        Kind("plan", Plan, "plan", check_plan, "a FOON plan: one demonstration, acyclic"),
        Kind("network", Plan, "plan", check_plan, "a merged FOON network (cycles allowed)"),
        Kind("domain", Domain, "domain", check_domain, "object classes, states, action schemas"),
        Kind("scene", Scene, "scene", check_scene, "a workbench scene: parts, cameras, robot"),
        Kind("detections", Detections, "detections", check_detections, "recognizer output"),
        Kind("program", Program, "program", None, "a plan compiled into motion primitives"),
        Kind("trace", Trace, "trace", None, "what an executor did, unit by unit"),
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
