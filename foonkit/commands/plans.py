"""Loading the plans a command works on, and reporting what reading them found.

The policy (which findings block a command) is ``foonkit.check.load_plans``; this prints its
notes: files skipped in folders, and a summary of the findings the command goes on with.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import typer

if TYPE_CHECKING:
    from ..schema import Plan


def load_input_plans(paths: list[Path], quiet: bool = False) -> list[Plan]:
    """Plans from the given files and folders, checked; read problems summarised on stderr."""
    from ..check.load import load_plans

    loaded = load_plans(paths)
    if loaded.skipped and not quiet:
        typer.echo(
            f"note: skipped {len(loaded.skipped)} file(s) in the folders that are not plans: "
            + ", ".join(loaded.skipped[:3])
            + (", ..." if len(loaded.skipped) > 3 else ""),
            err=True,
        )
    if (loaded.errors or loaded.warnings) and not quiet:
        typer.echo(
            f"note: the input has {loaded.errors} error(s) and {loaded.warnings} warning(s) "
            "(kept what could be read; 'foonkit validate' lists them)",
            err=True,
        )
    return loaded.plans
