"""Reading and writing program files (``kind: program``)."""

from __future__ import annotations

import json
from pathlib import Path

from pydantic import ValidationError

from ..errors import InputError
from ..io.atomic import write_text_atomic
from ..io.jsonfile import read_json
from ..io.plan_json import model_diagnostics, schema_diagnostics
from ..schema.program import Program


def program_from_data(data: object, where: str = "") -> Program:
    """The program model of ``data``; ``InputError`` naming the first problem."""
    problems = schema_diagnostics(data, "program", where)
    if not problems:
        try:
            return Program.model_validate(data)
        except ValidationError as exc:
            problems = model_diagnostics(exc, where)
    first = problems[0]
    raise InputError(f"{first.code} {first.message}", where=first.location())


def read_program(path: str | Path) -> Program:
    """Read and check a program file."""
    data, problems = read_json(Path(path))
    if data is None:
        first = problems[0]
        raise InputError(f"{first.code} {first.message}", where=first.location())
    return program_from_data(data, str(path))


def program_json(program: Program) -> str:
    """The program as canonical JSON text (sorted keys, one trailing newline)."""
    data = program.model_dump(mode="json", exclude_none=True)
    return json.dumps(data, indent=2, sort_keys=True) + "\n"


def write_program(program: Program, path: str | Path) -> None:
    """Write ``program`` atomically."""
    write_text_atomic(path, program_json(program))
