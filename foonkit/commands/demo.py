"""``foonkit demo``: the main job end to end on the bundled example."""

from __future__ import annotations

from pathlib import Path

import typer

from ..pipeline import run_foon_demo, run_ikea_demo


def demo(
    out: Path = typer.Option(Path("out/demo"), "--out", "-o", help="Folder for the results."),
    goal: str = typer.Option("whipped cream", "--goal", help="Goal of the task-tree search."),
) -> None:
    """Run the main job end to end on the bundled examples (IKEA demonstration, FOON)."""
    run_ikea_demo(out / "ikea")
    run_foon_demo(out / "foon", goal)


def register(app: typer.Typer) -> set[str]:
    app.command("demo")(demo)
    return {"demo"}
