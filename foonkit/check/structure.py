"""Structural checks, the same for every document kind: the pydantic model, validated strictly
as JSON (a string is never read as a number, an array only where the schema has one), which
accepts exactly what the published JSON Schema accepts; when it refuses a document, jsonschema
(independent of pydantic) says where and why (FK004), or pydantic does (FK005).

Valid documents never load jsonschema: checking a small file starts fast, and a large one is
validated once. For ``anyOf`` failures (optional fields) the most specific sub-error is
reported, so the message names the field that is wrong rather than "not valid under any of
the schemas". Documents over ``EXPLAIN_BYTES`` are explained by pydantic alone (jsonschema
would take minutes over a million frames). Every message is one line, and a value it quotes
is cut short before it is turned into text (a huge or deeply nested value costs nothing).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from functools import cache
from itertools import islice

from pydantic import BaseModel, ValidationError

from ..diagnostics import Diagnostic, diag, json_pointer
from ..io.limits import MAX_DEPTH
from ..io.quote import found_text
from ..schema.export import json_schema

#: Documents larger than this (bytes of JSON) are explained by pydantic's errors only.
EXPLAIN_BYTES = 1 << 20
#: At most this many structural errors are reported per document.
MAX_ERRORS = 20


@cache
def _validator(name: str, model: type[BaseModel]):
    import jsonschema  # only to explain a document the model refused

    schema = json_schema(name, model)
    return jsonschema.validators.validator_for(schema)(schema)


def _short(message: str, limit: int = 200) -> str:
    message = " ".join(message.split())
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
    diagnostic each (at most ``MAX_ERRORS``)."""
    out = []
    first = islice(_validator(name, model).iter_errors(data), MAX_ERRORS)
    for error in sorted(first, key=lambda e: list(map(str, e.path))):
        error = _most_specific(error)
        found = found_text(error.instance)
        message = _short(error.message, 120)
        if len(found) < 60 and found not in message:
            message = f"{message} (found {found})"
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
    """One FK005 diagnostic per pydantic error (at most ``MAX_ERRORS``)."""
    out = []
    for err in exc.errors(include_url=False)[:MAX_ERRORS]:
        if err["type"] == "json_invalid" and "recursion limit" in err["msg"]:
            message = f"expected JSON nested at most {MAX_DEPTH} levels deep, found deeper"
            out.append(diag("FK003", message, path=path))
            continue
        out.append(
            diag(
                "FK005",
                f"{_short(err['msg'], 120)} (found {found_text(err.get('input'))})",
                pointer=json_pointer(err["loc"]),
                path=path,
            )
        )
    return out


def structured(
    data: object,
    name: str,
    model: type[BaseModel],
    path: str = "",
    text: str | None = None,
    full_data: Callable[[], object] | None = None,
) -> tuple[BaseModel | None, list[Diagnostic]]:
    """``data`` (parsed from ``text``, when given) built into ``model`` and checked like the
    published schema ``name``; None with the diagnostics when it is not valid. ``full_data``
    gives the parsed document when ``data`` is only a first look at it (``scan_json``)."""
    if text is None:
        text = json.dumps(data, ensure_ascii=False)
    try:
        return model.model_validate_json(text, strict=True), []
    except ValidationError as exc:
        problems = model_diagnostics(exc, path)
        if len(text) > EXPLAIN_BYTES or any(p.code == "FK003" for p in problems):
            return None, problems
        if full_data is not None:
            data = full_data()
        return None, schema_diagnostics(data, name, model, path) or problems
