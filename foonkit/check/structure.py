"""Structural checks, the same for every document kind: the pydantic model, validated strictly
as JSON (a string is never read as a number, an array only where the schema has one), which
accepts exactly what the published JSON Schema accepts; when it refuses a document, jsonschema
(independent of pydantic) says where and why (FK004), or pydantic does (FK005).

Valid documents never load jsonschema: checking a small file starts fast, and a large one is
validated once. For ``anyOf`` failures (optional fields) the most specific sub-error is
reported, so the message names the field that is wrong rather than "not valid under any of
the schemas".
"""

from __future__ import annotations

import json
from functools import cache

from pydantic import BaseModel, ValidationError

from ..diagnostics import Diagnostic, diag, json_pointer
from ..schema.export import json_schema


@cache
def _validator(name: str, model: type[BaseModel]):
    import jsonschema  # only to explain a document the model refused

    schema = json_schema(name, model)
    return jsonschema.validators.validator_for(schema)(schema)


def _short(message: str, limit: int = 200) -> str:
    return message if len(message) <= limit else message[: limit - 3] + "..."


def _most_specific(error):
    """The deepest sub-error of an ``anyOf`` failure, skipping the "or null" branch."""
    while error.context:
        candidates = [
            e for e in error.context if not (e.validator == "type" and e.validator_value == "null")
        ]
        if not candidates:
            break
        error = max(candidates, key=lambda e: len(e.absolute_path))
    return error


def schema_diagnostics(
    data: object, name: str, model: type[BaseModel], path: str = ""
) -> list[Diagnostic]:
    """JSON Schema errors of ``data`` against schema ``name`` (made from ``model``), one FK004
    diagnostic each."""
    out = []
    errors = sorted(_validator(name, model).iter_errors(data), key=lambda e: list(map(str, e.path)))
    for error in errors:
        error = _most_specific(error)
        found = _short(repr(error.instance), 80)
        message = (
            error.message
            if len(found) >= 60 or found in error.message
            else f"{error.message} (found {found})"
        )
        out.append(
            diag(
                "FK004",
                f"{name} schema: {_short(message)}",
                pointer=json_pointer(error.absolute_path),
                path=path,
            )
        )
    return out


def model_diagnostics(exc: ValidationError, path: str = "") -> list[Diagnostic]:
    """One FK005 diagnostic per pydantic error."""
    return [
        diag(
            "FK005",
            f"{err['msg']} (found {_short(repr(err.get('input')), 80)})",
            pointer=json_pointer(err["loc"]),
            path=path,
        )
        for err in exc.errors()
    ]


def structured(
    data: object, name: str, model: type[BaseModel], path: str = "", text: str | None = None
) -> tuple[BaseModel | None, list[Diagnostic]]:
    """``data`` (parsed from ``text`` when given) built into ``model`` and checked like the
    published schema ``name``; None with the diagnostics when it is not valid."""
    if text is None:
        text = json.dumps(data, ensure_ascii=False)
    try:
        return model.model_validate_json(text, strict=True), []
    except ValidationError as exc:
        return None, schema_diagnostics(data, name, model, path) or model_diagnostics(exc, path)
