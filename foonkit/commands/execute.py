"""``foonkit execute``: run a plan (compiled on the fly) or a program on an executor."""

from __future__ import annotations

from pathlib import Path

import typer

from ._common import backend_options, check_out, examples, overwrite_option
from ._progress import is_quiet, progress_bar


def program_scene(program, path: Path) -> Path | None:
    """The scene file the program at ``path`` names, when foonkit may read it without being
    told: a bundled scene, or a file inside the program's folder (a program from elsewhere
    must not make foonkit read whatever file it names); None when it names none."""
    from ..errors import InputError
    from ..io.paths import inside
    from ..resources import examples_dir

    if not program.scene:
        return None
    given = Path(program.scene)
    bundled = examples_dir().resolve()
    if given.is_absolute() and given.resolve().is_relative_to(bundled) and given.is_file():
        return given
    file, outside = inside(path.parent, program.scene)
    if outside is not None:
        raise InputError(
            f"the program's scene: {outside}; pass --scene FILE to use that scene",
            where=str(path),
        )
    return file


def read_program_or_plan(path: Path, scene: Path | None, domain: str | None):
    """A program file as it is, or a plan file compiled for ``scene`` (default: the bundled
    scene of the plan's furniture)."""
    from ..check.load import load_document
    from ..compile import bundled_scene_for, compile_plan

    document = load_document(path)
    if document.kind == "program":
        return document
    if document.kind not in ("plan", "network"):
        from ..errors import InputError

        raise InputError(f"expected a plan or a program, found a {document.kind}", where=str(path))
    scene_path = scene if scene is not None else bundled_scene_for(document)
    return compile_plan(document, scene_path, domain=domain, plan_path=str(path))


def execute(
    plan: Path = typer.Argument(
        ..., metavar="PLAN|PROGRAM", help="Plan (.json) or program ('foonkit compile') to run."
    ),
    out: Path = typer.Option(
        ...,
        "--out",
        "-o",
        metavar="FILE",
        help="Trace file to write (.json); final_state.json is written beside it.",
    ),
    sim: str = typer.Option(
        "pybullet", "--sim", metavar="NAME", help="Executor backend ('foonkit executors')."
    ),
    scene: Path = typer.Option(
        None,
        "--scene",
        metavar="FILE",
        help="Scene file of the cell (default: the furniture's bundled scene).",
    ),
    domain: str = typer.Option(
        None, "--domain", metavar="NAME|PATH", help="Domain of a plan (default: the plan's)."
    ),
    seed: int = typer.Option(0, "--seed", help="Seed of part placements and sensing noise."),
    gui: bool = typer.Option(False, "--gui", help="Show the simulation in a window."),
    skip_unsupported: bool = typer.Option(
        False, "--skip-unsupported", help="Pass over actions the executor cannot perform."
    ),
    planner: str = typer.Option(
        None, "--planner", metavar="NAME", help="Motion planner: rrtconnect or ompl."
    ),
    pose_source: str = typer.Option(
        None,
        "--pose-source",
        metavar="NAME",
        help="Where part poses come from: simulation (default) or estimator.",
    ),
    pose_noise: str = typer.Option(
        None,
        "--pose-noise",
        metavar="METRES,RADIANS",
        help="Noise of simulated pose observations (standard deviations).",
    ),
    record: Path = typer.Option(
        None,
        "--record",
        metavar="DIR",
        help="Write a motion record here: motion.json (joints and part poses over simulated "
        "time, 'foonkit view' shows it), robot.urdf and setup camera snapshots per unit.",
    ),
    overwrite: bool = overwrite_option(),
) -> None:
    """Execute a plan unit by unit and write the trace, with final_state.json beside it.

    Exit codes: 0 the assembly succeeded, 1 a unit failed or a part ended out of tolerance
    (the message names the unit and why), 2 usage or input error.
    """
    from ..compile.assembly import FINAL_STATE, write_execution
    from ..errors import ExecutionFailed, InputError
    from ..plugins import executor as make_executor
    from ..plugins import load_backend, run_program

    if out.suffix.lower() != ".json":
        raise InputError(f"expected -o to name a .json file, found {out.name!r}", where=str(out))
    final_path = out.parent / FINAL_STATE
    if final_path == out:
        raise InputError(f"the trace cannot be named {FINAL_STATE}", where=str(out))
    check_out(out, overwrite)
    check_out(final_path, overwrite)
    if record is not None:
        check_out(record, overwrite, folder=True)
    program = read_program_or_plan(plan, scene, domain)
    if scene is None:
        scene = program_scene(program, plan)  # the program's own scene, where it may be read
    given = {"gui": gui or None, "planner": planner, "pose_source": pose_source}
    given["pose_noise"] = pose_noise
    given["record"] = str(record) if record is not None else None
    options = backend_options("executor", sim, given)
    if "seed" in load_backend("executor", sim).options:
        options["seed"] = seed
    backend = make_executor(sim, **options)

    with progress_bar(f"{sim}: {plan.name}", total=len(program.units)) as bar:

        def on_unit(done, total, unit, outcome) -> None:
            part = unit.roles.get("part", "")
            message = f": {outcome.message}" if outcome.message else ""
            if not is_quiet():
                bar.log(f"[{done}/{total}] {unit.unit} {unit.action} {part}: "
                        f"{outcome.status.value}{message}")  # fmt: skip
            bar(done, total)

        trace = run_program(
            backend,
            program,
            scene=scene,
            skip_unsupported=skip_unsupported,
            source=str(plan),
            seed=seed,
            on_unit=on_unit,
        )
    write_execution(trace, backend.final_state(), out)
    worst = max(trace.parts, key=lambda p: p.position_error, default=None)
    summary = f"; worst part {worst.part}: {worst.position_error * 1000:.1f} mm" if worst else ""
    if not trace.success:
        raise ExecutionFailed(f"execution failed: {trace.message}{summary} (trace: {out})")
    typer.echo(f"wrote {out} and {final_path}: success, {len(trace.units)} units{summary}")


EXAMPLES = examples(
    "foonkit execute plan.json --sim pybullet -o trace.json",
    "foonkit execute program.json --sim dryrun -o trace.json",
    "foonkit execute plan.json --seed 3 --planner ompl -o run3/trace.json",
    "foonkit execute plan.json -o out/trace.json --record out/record",
)


def register(app: typer.Typer) -> set[str]:
    app.command("execute", epilog=EXAMPLES)(execute)
    return {"execute"}
