"""``foonkit execute``: run a plan (compiled on the fly) or a program on an executor."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from ..errors import InputError
from ._common import fail


def _read_program(path: Path, scene: Path | None, domain: str | None):
    """A program file as it is, or a plan file compiled for ``scene``."""
    from ..compile import bundled_scene_for, compile_plan, read_program
    from ..io.plan_json import load_plan_json

    try:
        kind = json.loads(path.read_text(encoding="utf-8")).get("kind")
    except FileNotFoundError:
        raise InputError("no such plan or program file", where=str(path)) from None
    except (OSError, ValueError, AttributeError):
        kind = None  # let the plan reader report what is wrong
    if kind == "program":
        return read_program(path)
    plan = load_plan_json(path)
    scene_path = scene if scene is not None else bundled_scene_for(plan)
    return compile_plan(plan, scene_path, domain=domain, plan_path=str(path))


def execute(
    plan: Path = typer.Argument(..., help="Plan (.json) or program (foonkit compile) to run."),
    out: Path = typer.Option(..., "--out", "-o", help="Trace file to write (.json)."),
    sim: str = typer.Option(
        "pybullet", "--sim", help="Executor backend: pybullet, dryrun ('foonkit executors')."
    ),
    scene: Path = typer.Option(
        None, "--scene", help="Scene file of the cell (default: the furniture's bundled scene)."
    ),
    domain: str = typer.Option(None, "--domain", help="Domain name or file for a plan."),
    seed: int = typer.Option(0, "--seed", help="Seed of part placements and sensing noise."),
    gui: bool = typer.Option(False, "--gui", help="Show the simulation in a window."),
    skip_unsupported: bool = typer.Option(
        False, "--skip-unsupported", help="Pass over actions the executor cannot perform."
    ),
    planner: str = typer.Option(None, "--planner", help="Motion planner: rrtconnect or ompl."),
    pose_source: str = typer.Option(
        None, "--pose-source", help="Where part poses come from: auto, simulation, estimator."
    ),
    pose_noise: str = typer.Option(
        None,
        "--pose-noise",
        help="Noise of simulated pose observations: METRES,RADIANS (standard deviations).",
    ),
) -> None:
    """Execute a plan unit by unit and write the trace, with final_state.json beside it.

    Exit codes: 0 the assembly succeeded, 1 a unit failed or a part ended out of tolerance
    (the message names the unit and why), 2 usage or input error.
    """
    from ..compile.assembly import write_final_state
    from ..geometry import pose_to_matrix
    from ..io.atomic import write_text_atomic
    from ..plugins import executor as make_executor
    from ..plugins import load_backend, run_program

    if out.suffix.lower() != ".json":
        raise InputError(f"expected -o to name a .json file, found {out.name!r}", where=str(out))
    if not out.parent.is_dir() and str(out.parent):
        raise InputError(f"output folder {str(out.parent)!r} does not exist", where=str(out))
    program = _read_program(plan, scene, domain)
    cls = load_backend("executor", sim)
    given = {"gui": gui or None, "planner": planner, "pose_source": pose_source}
    given["pose_noise"] = pose_noise
    unknown = sorted(k for k, v in given.items() if v is not None and k not in cls.options)
    if unknown:
        flags = ", ".join("--" + k.replace("_", "-") for k in unknown)
        raise InputError(f"executor {sim!r} takes no {flags}")
    options = {k: v for k, v in given.items() if v is not None}
    if "seed" in cls.options:
        options["seed"] = seed
    backend = make_executor(sim, **options)

    def on_unit(done, total, unit, outcome) -> None:
        part = unit.roles.get("part", "")
        message = f": {outcome.message}" if outcome.message else ""
        typer.echo(
            f"[{done}/{total}] {unit.unit} {unit.action} {part}: {outcome.status.value}{message}",
            err=True,
        )

    trace = run_program(
        backend,
        program,
        scene=scene,
        skip_unsupported=skip_unsupported,
        source=str(plan),
        seed=seed,
        on_unit=on_unit,
    )
    final_path = out.parent / "final_state.json"
    final = {k: pose_to_matrix(p) for k, p in backend.final_state().items()}
    write_final_state(final, final_path)
    trace.final_state = final_path.name
    data = trace.model_dump(mode="json", exclude_none=True)
    write_text_atomic(out, json.dumps(data, indent=2, sort_keys=True) + "\n")
    worst = max(trace.parts, key=lambda p: p.position_error, default=None)
    summary = f"; worst part {worst.part}: {worst.position_error * 1000:.1f} mm" if worst else ""
    if not trace.success:
        fail(f"execution failed: {trace.message}{summary} (trace: {out})", code=1)
    typer.echo(f"wrote {out} and {final_path}: success, {len(trace.units)} units{summary}")


def register(app: typer.Typer) -> set[str]:
    app.command("execute")(execute)
    return {"execute"}
