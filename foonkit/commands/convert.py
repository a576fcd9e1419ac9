"""``foonkit convert`` and ``foonkit merge``: change format, or merge many plans into one."""

from __future__ import annotations

from pathlib import Path

import typer

from ..viz.plan_files import FORMATS
from ._common import check_out, examples, overwrite_option

OUT_HELP = "Output file; its extension picks the format: " + ", ".join(
    f"{ext} ({desc})" for ext, desc in FORMATS.items()
)
LEVEL_HELP = "FOON identity level units are matched at: 1 labels, 2 +states, 3 +contents."


def _write(plan, out: Path) -> None:
    from ..io.formats import dropped_by
    from ..viz.plan_files import write_plan_file

    write_plan_file(plan, out)
    dropped = dropped_by(plan, out)
    if dropped:
        typer.echo(
            f"note: FOON text has no place for the plan's {', '.join(dropped)}; "
            "they are not in " + str(out),
            err=True,
        )
    typer.echo(f"wrote {out}: {len(plan.units)} units, {len(plan.objects)} objects")


def convert(
    inputs: list[Path] = typer.Argument(..., metavar="INPUT", help="Plans, FOON files or folders."),
    out: Path = typer.Option(..., "--out", "-o", metavar="FILE", help=OUT_HELP),
    level: int = typer.Option(3, "--level", min=1, max=3, help=LEVEL_HELP + " (when merging)"),
    overwrite: bool = overwrite_option(),
) -> None:
    """Convert a plan to another format; several inputs or a folder are merged into one."""
    from ..graph.merge import merge_plans
    from ..viz.plan_files import check_plan_format as check_format
    from .plans import load_input_plans

    check_format(out)
    check_out(out, overwrite)
    plans = load_input_plans(inputs)
    _write(plans[0] if len(plans) == 1 else merge_plans(plans, level=level), out)


def merge(
    inputs: list[Path] = typer.Argument(
        ..., metavar="INPUT", help="Plans, FOON files or folders to merge."
    ),
    out: Path = typer.Option(..., "--out", "-o", metavar="FILE", help=OUT_HELP),
    level: int = typer.Option(3, "--level", min=1, max=3, help=LEVEL_HELP),
    overwrite: bool = overwrite_option(),
) -> None:
    """Merge plans into one network, removing duplicate units at the given level."""
    from ..graph.merge import merge_plans
    from ..viz.plan_files import check_plan_format as check_format
    from .plans import load_input_plans

    check_format(out)
    check_out(out, overwrite)
    _write(merge_plans(load_input_plans(inputs), level=level), out)


def register(app: typer.Typer) -> set[str]:
    app.command(
        "convert",
        epilog=examples(
            "foonkit convert recipe.txt -o recipe.json",
            "foonkit convert plan.json -o plan.svg",
            "foonkit convert plan.json -o plan.html",
            "foonkit convert examples/foon/subgraphs -o network.txt",
        ),
    )(convert)
    app.command(
        "merge",
        epilog=examples(
            "foonkit merge examples/foon/subgraphs -o network.json",
            "foonkit merge a.json b.txt --level 2 -o merged.json",
        ),
    )(merge)
    return {"convert", "merge"}
