"""Deterministic JSON Schema generation from the pydantic models.

The pydantic models are the source of truth; ``schemas/<name>.schema.json`` is generated,
checked in, and ``foonkit schema --check`` fails when it is stale.
"""

from __future__ import annotations

import difflib
import json
from functools import cache
from pathlib import Path

from .registry import SCHEMA_MODELS, model_for

SCHEMA_ID_BASE = "https://foonkit.dev/schemas"
SCHEMA_VERSION_OF = {"plan": "1.0"}


@cache
def json_schema(name: str) -> dict:
    """The JSON Schema of ``name`` with a versioned ``$id`` and sorted ``$defs``."""
    model = model_for(name)
    schema = model.model_json_schema(mode="validation")
    version = SCHEMA_VERSION_OF.get(name, "1.0")
    schema = {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": f"{SCHEMA_ID_BASE}/{name}/{version}/{name}.schema.json",
        **schema,
    }
    if "$defs" in schema:
        schema["$defs"] = dict(sorted(schema["$defs"].items()))
    return schema


def schema_text(name: str) -> str:
    """The exact bytes written to ``schemas/<name>.schema.json``."""
    return json.dumps(json_schema(name), indent=2, sort_keys=True, ensure_ascii=False) + "\n"


def schema_names() -> list[str]:
    return sorted(SCHEMA_MODELS)


def stale_schemas(folder: Path) -> dict[str, str]:
    """Schema name -> unified diff for each file in ``folder`` that differs from the models."""
    stale = {}
    for name in schema_names():
        path = folder / f"{name}.schema.json"
        want = schema_text(name)
        have = path.read_text(encoding="utf-8") if path.is_file() else ""
        if have != want:
            stale[name] = (
                "".join(
                    difflib.unified_diff(
                        have.splitlines(keepends=True),
                        want.splitlines(keepends=True),
                        fromfile=f"{path} (checked in)",
                        tofile=f"{path} (from the models)",
                    )
                )
                or f"{path} is missing\n"
            )
    return stale
