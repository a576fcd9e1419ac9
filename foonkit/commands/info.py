"""``foonkit info``: counts of units, objects and actions, and distinct counts per level."""

from __future__ import annotations

from pathlib import Path

import typer

from ._common import FORMAT_OPTION, OutputFormat, examples, print_json, print_table


def info(
    paths: list[Path] = typer.Argument(..., metavar="PATH", help="Plans, FOON files or folders."),
    output: OutputFormat = FORMAT_OPTION,
) -> None:
    """Count units, objects and actions, and the distinct ones at FOON levels 1, 2 and 3."""
    from ..graph.identity import plan_counts
    from .plans import load_input_plans

    plans = load_input_plans(paths)
    counts = plan_counts(plans)
    if output is OutputFormat.json:
        print_json(counts)
        return
    typer.echo(
        f"{counts['files']} file(s): {counts['units']} units, {counts['objects']} objects, "
        f"{counts['actions']} actions"
    )
    typer.echo("distinct after removing duplicates, per FOON identity level:")
    rows = [[level, c["units"], c["objects"]] for level, c in counts["levels"].items()]
    print_table(["level", "units", "objects"], rows)


EXAMPLES = examples("foonkit info examples/foon/subgraphs", "foonkit info --format json plan.json")


def register(app: typer.Typer) -> set[str]:
    app.command("info", epilog=EXAMPLES)(info)
    return {"info"}
