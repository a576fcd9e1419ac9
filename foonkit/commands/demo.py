"""``foonkit demo``: the main job end to end on the bundled example, and its report."""

from __future__ import annotations

from enum import Enum
from pathlib import Path

import typer

from ._common import check_out, examples, overwrite_option
from ._progress import is_quiet, progress_bar


class PoseSource(str, Enum):
    """Where the robot's part poses come from (the pybullet executor's pose sources)."""

    estimator = "estimator"
    simulation = "simulation"


def demo(
    out: Path = typer.Option(
        Path("out/demo"), "--out", "-o", metavar="FOLDER", help="Folder for every result."
    ),
    seed: int = typer.Option(
        1, "--seed", help="Seed of the robot cell's part placements (not the demonstration's)."
    ),
    pose_source: PoseSource = typer.Option(
        "estimator",
        "--pose-source",
        help="Where the robot's part poses come from: foonkit's recognizers on its setup camera "
        "(estimator), or the simulator's poses with noise (simulation).",
    ),
    goal: str = typer.Option(
        "whipped cream", "--goal", metavar="ITEM", help="FOON part: the task tree's goal."
    ),
    overwrite: bool = overwrite_option(),
) -> None:
    """Run the main job on the bundled example: recognize the demonstration video, build and
    check its plan, interpret the poses for the robot cell and execute the plan in pybullet;
    then merge the bundled FOON subgraphs and retrieve a task tree."""
    from ..errors import ExecutionFailed
    from ..io.atomic import staged_directory
    from ..pipeline import check_ikea_demo, run_foon_demo, run_ikea_demo

    check_out(out, overwrite, folder=True)
    say = (lambda line: None) if is_quiet() else (lambda line: typer.echo(line, err=True))
    check_ikea_demo(seed)
    # everything is written into a staging folder renamed to OUT at the end: a run that fails
    # on bad input or is killed leaves nothing; one whose robot fails keeps its results
    with staged_directory(out, overwrite=overwrite) as stage:
        # the FOON part is quick and checks --goal: a bad goal fails before the long work
        foon = run_foon_demo(stage / "foon", goal, progress=progress_bar)
        result = run_ikea_demo(
            stage,
            seed=seed,
            pose_source=pose_source.value,
            progress=progress_bar,
            say=say,
            final=out,
        )
    _print_ikea(result)
    _print_foon(foon, out / "foon")
    if not result.ok:
        failed = next(s for s in result.stages if not s.ok)
        raise ExecutionFailed(f"the {failed.name} stage failed: {failed.problem}")


def _value(value: object) -> str:
    from ..viz.report import number

    return number(value) if isinstance(value, float) else str(value)


def _print_ikea(result) -> None:
    typer.echo(f"IKEA demonstration {_from_here(result.recording)} -> {_from_here(result.out)}")
    width = max(len(s.name) for s in result.stages)
    for stage in result.stages:
        figures = ", ".join(f"{k} {_value(v)}" for k, v in stage.figures.items())
        verdict = "ok" if stage.ok else "FAILED"
        took = f"{stage.wall:.1f} s" if stage.wall >= 0.05 else "-"
        typer.echo(f"  {stage.name:<{width}}  {verdict:<6}  {took:>7}  {figures}")
        if stage.problem:
            typer.echo(f"  {'':<{width}}  {stage.problem}")
    total = sum(s.wall for s in result.stages)
    cpu = sum(s.cpu for s in result.stages)
    typer.echo(f"  total {total:.1f} s ({cpu:.1f} s CPU)")
    files = [f for s in result.stages for f in s.files]
    typer.echo("  files: " + ", ".join(files))
    verdict = "the robot assembled the table" if result.ok else "see the stage that failed"
    typer.echo(f"result: {verdict}; open {result.out / 'report.html'} for the pictures")


def _from_here(path: Path) -> Path:
    """``path`` relative to the working folder when it lies under it (shorter to read and to
    paste), else as it is."""
    try:
        return path.relative_to(Path.cwd())
    except ValueError:
        return path


#: How many of the FOON example's malformed lines the demo prints.
MALFORMED_SHOWN = 5


def _print_foon(foon: dict, out: Path) -> None:
    typer.echo(
        f"FOON: merged {foon['files']} subgraphs ({foon['units']} units, "
        f"{foon['read_problems']} read errors) into {foon['distinct']} distinct "
        f"units in {foon['seconds']:.1f} s"
    )
    for line in foon["malformed"][:MALFORMED_SHOWN]:
        typer.echo(f"  {line}")
    if foon["malformed"]:
        more = len(foon["malformed"]) - MALFORMED_SHOWN
        also = f"{more} more; " if more > 0 else ""
        typer.echo(
            f"  ({also}'foonkit validate {_from_here(Path(foon['folder']))}' lists every finding)"
        )
    if foon["errors"]:
        typer.echo(
            f"  {foon['errors']} validation error(s) in the network: "
            f"'foonkit validate {out / 'network.json'}' lists them"
        )
    typer.echo(
        f"  task tree for {foon['goal']!r} from the {foon['kitchen']} items {foon['recipe']} "
        f"starts with, {foon['tree_units']} units:"
    )
    for i, step in enumerate(foon["tree_steps"], 1):
        typer.echo(f"  {i:3d}. {step}")
    typer.echo(f"  files in {out}: " + ", ".join(foon["written"]))


def register(app: typer.Typer) -> set[str]:
    app.command(
        "demo",
        epilog=examples(
            "foonkit demo",
            "foonkit demo -o results --seed 3 --overwrite",
            "foonkit demo --pose-source simulation",
        ),
    )(demo)
    return {"demo"}
