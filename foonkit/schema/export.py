"""Deterministic JSON Schema generation from the pydantic models.

The pydantic models are the source of truth; ``schemas/<name>.schema.json`` is generated,
checked in, and ``foonkit schema --check`` fails when it is stale. Which model each published
schema comes from is the table of document kinds (``foonkit.check.kinds``).
"""

from __future__ import annotations

import difflib
import json
from collections.abc import Mapping
from functools import cache
from pathlib import Path

from pydantic import BaseModel

SCHEMA_ID_BASE = "https://foonkit.dev/schemas"
SCHEMA_VERSION = "1.0"


@cache
def json_schema(name: str, model: type[BaseModel]) -> dict:
    """The JSON Schema of ``model`` published as ``name``, with a versioned ``$id`` and sorted
    ``$defs``."""
    schema = model.model_json_schema(mode="validation")
    schema = {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": f"{SCHEMA_ID_BASE}/{name}/{SCHEMA_VERSION}/{name}.schema.json",
        **schema,
    }
    if "$defs" in schema:
        schema["$defs"] = dict(sorted(schema["$defs"].items()))
    return schema


def schema_text(name: str, model: type[BaseModel]) -> str:
    """The exact bytes written to ``schemas/<name>.schema.json``."""
    return json.dumps(json_schema(name, model), indent=2, sort_keys=True, ensure_ascii=False) + "\n"


def stale_schemas(folder: Path, models: Mapping[str, type[BaseModel]]) -> dict[str, str]:
    """Schema name -> unified diff for each file in ``folder`` that differs from its model."""
    stale = {}
    for name, model in sorted(models.items()):
        path = folder / f"{name}.schema.json"
        want = schema_text(name, model)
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
