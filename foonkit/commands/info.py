"""``foonkit info``: counts of units, objects and actions, and distinct counts per level."""

from __future__ import annotations

from pathlib import Path

import typer

from ..graph.identity import plan_counts
from ._common import OutputFormat, print_json
from .plans import load_input_plans


def info(
    paths: list[Path] = typer.Argument(..., help="Plans, FOON files or folders."),
    output: OutputFormat = typer.Option(OutputFormat.text, "--format", help="text or json."),
) -> None:
    """Count units, objects and actions, and the distinct ones at FOON levels 1, 2 and 3."""
    plans = load_input_plans(paths)
    counts = plan_counts(plans)
    if output is OutputFormat.json:
        print_json(counts)
        return
    typer.echo(f"files    {counts['files']}")
    typer.echo(f"units    {counts['units']}")
    typer.echo(f"objects  {counts['objects']}")
    typer.echo(f"actions  {counts['actions']}")
    typer.echo("distinct after dedupe:")
    for level, c in counts["levels"].items():
        typer.echo(f"  level {level}: {c['units']} units, {c['objects']} objects")


def register(app: typer.Typer) -> set[str]:
    app.command("info")(info)
    return {"info"}
