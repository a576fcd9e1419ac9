"""Helpers shared by the CLI commands: output formats and printing."""

from __future__ import annotations

import json
import sys
from enum import Enum

import typer

from ..diagnostics import Diagnostic


class OutputFormat(str, Enum):
    text = "text"
    json = "json"


def print_json(data: object) -> None:
    """Machine-readable output: sorted keys, one document on stdout."""
    typer.echo(json.dumps(data, indent=2, sort_keys=True, ensure_ascii=False))


def print_diagnostics(diagnostics: list[Diagnostic], stream=None) -> None:
    stream = stream or sys.stdout
    for d in diagnostics:
        print(d.render(), file=stream)


def fail(message: str, code: int = 2) -> None:
    """One readable line on stderr, then exit with ``code``."""
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(code)
