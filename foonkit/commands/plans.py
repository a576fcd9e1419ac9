"""Loading the plans a command works on, and reporting what reading them found.

Commands other than ``validate`` refuse inputs whose graph or values are broken (duplicate or
dangling ids, edges of the wrong kind, non-finite poses, non-unit quaternions): what they would
write or compute from them would be wrong. Other findings (a FOON unit without outputs, a cycle
in a plan, a state used before it is made) are summarised on stderr and the command goes on,
since real FOON corpora contain them.
"""

from __future__ import annotations

from pathlib import Path

import typer

from ..diagnostics import Severity
from ..errors import ValidationFailed
from ..io.load import load_plans
from ..schema import Plan
from ..validate import normalised, validate_plan

#: Findings that make a plan unusable as input to convert, merge, diff, retrieve or info.
BLOCKING = {"FK101", "FK102", "FK103", "FK201", "FK203"}


def load_input_plans(paths: list[Path], quiet: bool = False) -> list[Plan]:
    """Plans from the given files and folders, checked; read problems summarised on stderr."""
    loaded, problems, skipped = load_plans(paths)
    if skipped and not quiet:
        typer.echo(
            f"note: skipped {len(skipped)} file(s) in the folders that are not plans: "
            + ", ".join(skipped[:3])
            + (", ..." if len(skipped) > 3 else ""),
            err=True,
        )
    for path, plan in loaded:
        found = validate_plan(plan, path=path)
        blocking = [d for d in found if d.code in BLOCKING]
        if blocking:
            first = blocking[0]
            more = f" (and {len(blocking) - 1} more)" if len(blocking) > 1 else ""
            raise ValidationFailed(
                f"{first.code} {first.message}{more}; run 'foonkit validate' for the list",
                where=first.location(),
            )
        problems.extend(found)
    errors = sum(d.severity is Severity.ERROR for d in problems)
    warnings = sum(d.severity is Severity.WARNING for d in problems)
    if (errors or warnings) and not quiet:
        typer.echo(
            f"note: the input has {errors} error(s) and {warnings} warning(s) "
            "(kept what could be read; 'foonkit validate' lists them)",
            err=True,
        )
    return [normalised(plan) for _, plan in loaded]
