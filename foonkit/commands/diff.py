"""``foonkit diff``: what changes from one plan to another."""

from __future__ import annotations

from pathlib import Path

import typer

from ..graph.diff import TOLERANCE
from ._common import FORMAT_OPTION, OutputFormat, examples, print_json


def diff(
    a: Path = typer.Argument(..., metavar="OLD", help="The old plan (a file or folder)."),
    b: Path = typer.Argument(..., metavar="NEW", help="The new plan (a file or folder)."),
    level: int = typer.Option(
        3, "--level", min=1, max=3, help="Identity level units are matched at (1, 2, 3)."
    ),
    structure: bool = typer.Option(
        False,
        "--structure",
        help="Compare the structure only: labels, roles and states (not spans, times, "
        "confidences, poses, motion flags or params).",
    ),
    output: OutputFormat = FORMAT_OPTION,
    tolerance: float = typer.Option(
        TOLERANCE,
        "--tolerance",
        min=0.0,
        help="Numbers (poses, confidences) closer than this are the same.",
    ),
) -> None:
    """List added (+), removed (-) and changed (~) units; exit 0 same, 1 different, 2 error."""
    from ..graph.diff import diff_plans
    from ..graph.merge import merge_plans
    from .plans import load_input_plans

    def one(path: Path):
        plans = load_input_plans([path], quiet=True)
        return plans[0] if len(plans) == 1 else merge_plans(plans, level=level)

    result = diff_plans(one(a), one(b), level=level, tolerance=tolerance, structure=structure)
    if output is OutputFormat.json:
        print_json(result.to_json())
    else:
        typer.echo(result.render(), nl=False)
    raise typer.Exit(0 if result.same else 1)


EXAMPLES = examples(
    "foonkit diff truth.json built.json",
    "foonkit diff --structure truth.json built.json",
    "foonkit diff --format json a.json b.json",
)


def register(app: typer.Typer) -> set[str]:
    app.command("diff", epilog=EXAMPLES)(diff)
    return {"diff"}
