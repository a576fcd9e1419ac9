"""Loading the plans a command works on, and reporting what reading them found."""

from __future__ import annotations

from pathlib import Path

import typer

from ..diagnostics import Severity
from ..io.load import load_plans
from ..schema import Plan
from ..validate import normalised


def load_input_plans(paths: list[Path], quiet: bool = False) -> list[Plan]:
    """Plans from the given files and folders; read problems are summarised on stderr."""
    plans, problems = load_plans(paths)
    errors = sum(d.severity is Severity.ERROR for d in problems)
    warnings = sum(d.severity is Severity.WARNING for d in problems)
    if (errors or warnings) and not quiet:
        typer.echo(
            f"note: reading found {errors} error(s) and {warnings} warning(s) in the input "
            "(kept what could be read; 'foonkit validate' lists them)",
            err=True,
        )
    return [normalised(p) for p in plans]
