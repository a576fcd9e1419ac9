"""``foonkit convert`` and ``foonkit merge``: change format, or merge many plans into one."""

from __future__ import annotations

from pathlib import Path

import typer

from ..graph.identity import check_level
from ..graph.merge import merge_plans
from ..io.formats import FORMATS, dropped_by, write_plan
from .plans import load_input_plans

OUT_HELP = "Output file; its extension picks the format: " + ", ".join(
    f"{ext} ({desc})" for ext, desc in FORMATS.items()
)


def _write(plan, out: Path) -> None:
    write_plan(plan, out)
    dropped = dropped_by(plan, out)
    if dropped:
        typer.echo(
            f"note: FOON text has no place for the plan's {', '.join(dropped)}; "
            "they are not in " + str(out),
            err=True,
        )
    typer.echo(f"wrote {out}: {len(plan.units)} units, {len(plan.objects)} objects")


def convert(
    inputs: list[Path] = typer.Argument(..., help="Plans, FOON files or folders."),
    out: Path = typer.Option(..., "--out", "-o", help=OUT_HELP),
    level: int = typer.Option(3, "--level", help="Identity level used when merging (1, 2, 3)."),
) -> None:
    """Convert a plan to another format; several inputs or a folder are merged into one."""
    check_level(level)
    plans = load_input_plans(inputs)
    if len(plans) == 1:
        plan = plans[0]
    else:
        plan = merge_plans(plans, level=level)
    _write(plan, out)


def merge(
    inputs: list[Path] = typer.Argument(..., help="Plans, FOON files or folders to merge."),
    out: Path = typer.Option(..., "--out", "-o", help=OUT_HELP),
    level: int = typer.Option(
        3, "--level", help="Identity level: 1 label, 2 +states, 3 +contents."
    ),
) -> None:
    """Merge plans into one network, removing duplicate units at the given level."""
    check_level(level)
    _write(merge_plans(load_input_plans(inputs), level=level), out)


def register(app: typer.Typer) -> set[str]:
    app.command("convert")(convert)
    app.command("merge")(merge)
    return {"convert", "merge"}
