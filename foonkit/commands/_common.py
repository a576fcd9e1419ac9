"""Helpers shared by the CLI commands: output formats, output checks, help examples, printing.

Command modules import only light modules at the top (typer, this one): ``foonkit --help``
and small commands must start fast, so each command imports the stages it uses when it runs.
"""

from __future__ import annotations

import json
import sys
from enum import Enum
from pathlib import Path

import typer


class OutputFormat(str, Enum):
    text = "text"
    json = "json"


FORMAT_OPTION = typer.Option(OutputFormat.text, "--format", help="text or json.")
OVERWRITE_HELP = "Replace the output if it exists (it is never replaced otherwise)."


def overwrite_option():
    return typer.Option(False, "--overwrite", help=OVERWRITE_HELP)


def check_out(out: Path, overwrite: bool, folder: bool = False) -> None:
    """Refuse an output that exists (without ``--overwrite``) or is not a plain file/folder,
    before any work starts."""
    from ..io.atomic import check_output

    check_output(out, overwrite, folder=folder)


def examples(*lines: str) -> str:
    """A help epilog listing example command lines, kept as written (no re-wrapping)."""
    return "\b\nExamples:\n" + "\n".join(f"  {line}" for line in lines)


def print_json(data: object) -> None:
    """Machine-readable output: sorted keys, one document on stdout."""
    typer.echo(json.dumps(data, indent=2, sort_keys=True, ensure_ascii=False, allow_nan=False))


def print_table(header: list[str], rows: list[list[object]], stream=None) -> None:
    """A plain text table: columns padded to their widest cell, numbers right-aligned."""
    cells = [[_cell(v) for v in row] for row in rows]
    widths = [max(len(h), *(len(r[i]) for r in cells)) for i, h in enumerate(header)]
    numeric = [all(_is_number(row[i]) for row in rows) and rows for i in range(len(header))]
    stream = stream or sys.stdout

    def line(values):
        parts = [
            v.rjust(w) if numeric[i] else v.ljust(w)
            for i, (v, w) in enumerate(zip(values, widths, strict=True))
        ]
        print("  ".join(parts).rstrip(), file=stream)

    line(header)
    for row in cells:
        line(row)


def _cell(value: object) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.3f}"
    return str(value)


def _is_number(value: object) -> bool:
    return value is None or (isinstance(value, (int, float)) and not isinstance(value, bool))


def backend_options(kind: str, name: str, given: dict) -> dict:
    """The options in ``given`` that were set, checked against what backend ``name`` takes."""
    from ..errors import InputError
    from ..plugins import load_backend

    cls = load_backend(kind, name)
    chosen = {k: v for k, v in given.items() if v is not None}
    unknown = sorted(set(chosen) - set(cls.options))
    if unknown:
        flags = ", ".join("--" + k.replace("_", "-") for k in unknown)
        raise InputError(f"{kind} {name!r} takes no {flags}")
    return chosen
