"""``foonkit view``: plans, detections, programs, traces, motion records and recordings in
rerun."""

from __future__ import annotations

from pathlib import Path

import typer

from ._common import check_out, examples, overwrite_option


def view(
    paths: list[Path] = typer.Argument(
        ...,
        metavar="FILE",
        help="Plans, detections, programs, traces or motion records (.json), recording "
        "folders, or folders holding a motion.json ('foonkit execute --record').",
    ),
    out: Path = typer.Option(
        None, "--out", "-o", metavar="FILE", help="Write a rerun recording (.rrd) here."
    ),
    every: int = typer.Option(1, "--every", min=1, help="Log every n-th frame of a recording."),
    allow_outside_files: bool = typer.Option(
        False,
        "--allow-outside-files",
        help="Let a motion record name files outside its folder (its robot URDF, snapshots, "
        "furniture file); by default only files inside it (and bundled ones) are read.",
    ),
    overwrite: bool = overwrite_option(),
) -> None:
    """Show documents in the rerun viewer, or write them to an .rrd file.

    Recordings and detections are on the 'frame' timeline, programs, traces and plan units on
    'step', a motion record on 'time' (simulated seconds): the robot, the parts and the units;
    with one plan beside it, the plan's graph highlights the unit being executed.
    """
    from ..errors import InputError
    from ..io.atomic import atomic_path
    from ..viz.rerun_docs import write_view

    if out is None:
        for line in write_view(paths, None, every, allow_outside_files):
            typer.echo(line)
        return
    if out.suffix.lower() != ".rrd":
        raise InputError(f"expected -o to name a .rrd file, found {out.name!r}", where=str(out))
    check_out(out, overwrite)
    with atomic_path(out) as tmp:
        said = write_view(paths, tmp, every, allow_outside_files)
    for line in said:
        typer.echo(line)
    typer.echo(f"wrote {out} (open it with 'rerun {out}')")


EXAMPLES = examples(
    "foonkit view examples/ikea/demo examples/ikea/demo/plan.json -o demo.rrd",
    "foonkit view detections.json trace.json",
    "foonkit view plan.json out/trace.json out/record/motion.json -o execution.rrd",
)


def register(app: typer.Typer) -> set[str]:
    app.command("view", epilog=EXAMPLES)(view)
    return {"view"}
