"""Plan JSON files: structural checking (JSON Schema and pydantic) and canonical writing.

Canonical form: keys sorted, object and action nodes sorted by id (natural order: ``o2``
before ``o10``), units kept in the plan's order (it is the execution order), default values
left out, two-space indent, ``\\n`` line ends. The same plan always gives the same bytes.
"""

from __future__ import annotations

import json
import re
from functools import cache
from pathlib import Path

import jsonschema
from pydantic import ValidationError

from ..diagnostics import Diagnostic, diag
from ..errors import InputError
from ..schema import Plan
from .atomic import write_text_atomic
from .jsonfile import read_json


def natural_key(text: str) -> tuple:
    """Sort key that orders embedded numbers numerically: o2 < o10."""
    return tuple(int(part) if part.isdigit() else part for part in re.split(r"(\d+)", text))


def pointer(parts) -> str:
    """JSON pointer from path parts (RFC 6901 escaping)."""
    return "".join("/" + str(p).replace("~", "~0").replace("/", "~1") for p in parts)


@cache
def _validator(name: str) -> jsonschema.protocols.Validator:
    from ..schema.export import json_schema

    schema = json_schema(name)
    cls = jsonschema.validators.validator_for(schema)
    return cls(schema)


def schema_diagnostics(data: object, name: str = "plan", path: str = "") -> list[Diagnostic]:
    """JSON Schema errors (independent of pydantic), one FK004 diagnostic each.

    For ``anyOf`` failures (optional fields) the most specific sub-error is reported, so the
    message names the field that is wrong rather than "not valid under any of the schemas".
    """
    out = []
    errors = sorted(_validator(name).iter_errors(data), key=lambda e: list(map(str, e.path)))
    for error in errors:
        error = _most_specific(error)
        found = repr(error.instance)
        message = (
            error.message
            if len(found) > 60 or found in error.message
            else (f"{error.message} (found {found})")
        )
        out.append(
            diag(
                "FK004",
                f"{name} schema: {_short(message)}",
                pointer=pointer(error.absolute_path),
                path=path,
            )
        )
    return out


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


def _short(message: str, limit: int = 200) -> str:
    return message if len(message) <= limit else message[: limit - 3] + "..."


def model_diagnostics(exc: ValidationError, path: str = "") -> list[Diagnostic]:
    return [
        diag(
            "FK005",
            f"{err['msg']} (found {_short(repr(err.get('input')), 80)})",
            pointer=pointer(err["loc"]),
            path=path,
        )
        for err in exc.errors()
    ]


def plan_from_data(data: object, path: str = "") -> tuple[Plan | None, list[Diagnostic]]:
    """Check ``data`` against the plan schema and build the model; None when it fails."""
    problems = schema_diagnostics(data, "plan", path)
    if problems:
        return None, problems
    try:
        return Plan.model_validate(data), []
    except ValidationError as exc:
        return None, model_diagnostics(exc, path)


def read_plan_json(path: str | Path) -> tuple[Plan | None, list[Diagnostic]]:
    """Read a plan JSON file; None with diagnostics when it cannot be read or is malformed."""
    path = Path(path)
    data, problems = read_json(path)
    if data is None:
        return None, problems
    return plan_from_data(data, str(path))


def load_plan_json(path: str | Path) -> Plan:
    """Read a plan JSON file or raise ``InputError`` naming the first problem."""
    plan, problems = read_plan_json(path)
    if plan is None:
        first = problems[0]
        raise InputError(f"{first.code} {first.message}", where=first.location())
    return plan


def canonical_plan(plan: Plan) -> Plan:
    """The same plan with objects and actions sorted by natural id (units keep their order)."""
    return plan.model_copy(
        update={
            "objects": sorted(plan.objects, key=lambda n: natural_key(n.id)),
            "actions": sorted(plan.actions, key=lambda n: natural_key(n.id)),
        }
    )


def plan_to_data(plan: Plan) -> dict:
    data = canonical_plan(plan).model_dump(mode="json", exclude_defaults=True)
    return {"schema_version": plan.schema_version, "kind": plan.kind, **data}


def plan_to_json(plan: Plan) -> str:
    """Canonical JSON text of a plan."""
    return json.dumps(plan_to_data(plan), indent=2, sort_keys=True, ensure_ascii=False) + "\n"


def write_plan_json(plan: Plan, path: str | Path) -> None:
    write_text_atomic(path, plan_to_json(plan))
