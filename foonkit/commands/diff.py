"""``foonkit diff``: what changes from one plan to another."""

from __future__ import annotations

from pathlib import Path

import typer

from ..graph.diff import TOLERANCE, diff_plans
from ..graph.identity import check_level
from ..graph.merge import merge_plans
from ._common import OutputFormat, print_json
from .plans import load_input_plans


def _one(path: Path, level: int):
    plans = load_input_plans([path], quiet=True)
    return plans[0] if len(plans) == 1 else merge_plans(plans, level=level)


def diff(
    a: Path = typer.Argument(..., help="The old plan (a file or folder)."),
    b: Path = typer.Argument(..., help="The new plan (a file or folder)."),
    level: int = typer.Option(3, "--level", help="Identity level units are matched at."),
    output: OutputFormat = typer.Option(OutputFormat.text, "--format", help="text or json."),
    tolerance: float = typer.Option(
        TOLERANCE, "--tolerance", help="Numbers (poses, confidences) closer than this are the same."
    ),
) -> None:
    """List added (+), removed (-) and changed (~) units; exit 0 same, 1 different, 2 error."""
    check_level(level)
    result = diff_plans(_one(a, level), _one(b, level), level=level, tolerance=tolerance)
    if output is OutputFormat.json:
        print_json(result.to_json())
    else:
        typer.echo(result.render(), nl=False)
    raise typer.Exit(0 if result.same else 1)


def register(app: typer.Typer) -> set[str]:
    app.command("diff")(diff)
    return {"diff"}
