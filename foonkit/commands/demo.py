"""``foonkit demo``: the main job end to end on the bundled example."""

from __future__ import annotations

from pathlib import Path

import typer

from ._common import check_out, examples, overwrite_option


def demo(
    out: Path = typer.Option(
        Path("out/demo"), "--out", "-o", metavar="FOLDER", help="Folder for the results."
    ),
    goal: str = typer.Option(
        "whipped cream", "--goal", help="Goal of the task-tree search ('label[:states]')."
    ),
    overwrite: bool = overwrite_option(),
) -> None:
    """Run the main job end to end on the bundled examples (IKEA demonstration, FOON)."""
    from ..pipeline import run_foon_demo, run_ikea_demo

    check_out(out, overwrite, folder=True)
    run_ikea_demo(out / "ikea")
    run_foon_demo(out / "foon", goal)


def register(app: typer.Typer) -> set[str]:
    app.command("demo", epilog=examples("foonkit demo", "foonkit demo -o results --overwrite"))(
        demo
    )
    return {"demo"}
