"""Which model each published schema is generated from.

Each entry: schema name -> (import path of the model, short description). Later stages add
theirs here (detections, domain, scene, trace); ``foonkit schema`` writes one file per entry.
"""

from __future__ import annotations

import importlib

SCHEMA_MODELS: dict[str, tuple[str, str]] = {
    "plan": ("foonkit.schema.plan:Plan", "a FOON plan or network"),
    "detections": ("foonkit.schema.detections:Detections", "recognizer output per frame or run"),
    "domain": ("foonkit.schema.domain:Domain", "object classes, states and action schemas"),
    "scene": ("foonkit.schema.scene:Scene", "a workbench scene: parts, cameras, lighting, robot"),
    "program": ("foonkit.schema.program:Program", "a plan compiled into motion primitives"),
    "trace": ("foonkit.schema.trace:Trace", "what an executor did, unit by unit"),
}


def model_for(name: str):
    """The pydantic model class behind schema ``name``."""
    from ..errors import UnknownName

    if name not in SCHEMA_MODELS:
        raise UnknownName("schema", name, SCHEMA_MODELS)
    module, _, attr = SCHEMA_MODELS[name][0].partition(":")
    return getattr(importlib.import_module(module), attr)
