"""Reading and writing program files (``kind: program``)."""

from __future__ import annotations

import json
from pathlib import Path

from ..check.load import load_document
from ..io.atomic import write_text_atomic
from ..schema.program import Program


def read_program(path: str | Path) -> Program:
    """Read and check a program file; raises naming its first problem."""
    return load_document(path, "program")


def program_json(program: Program) -> str:
    """The program as canonical JSON text (sorted keys, one trailing newline)."""
    data = program.model_dump(mode="json", exclude_none=True)
    return json.dumps(data, indent=2, sort_keys=True) + "\n"


def write_program(program: Program, path: str | Path) -> None:
    """Write ``program`` atomically."""
    write_text_atomic(path, program_json(program))
