"""``foonkit compile``: a plan and a scene into a program of motion primitives."""

from __future__ import annotations

from pathlib import Path

import typer

from ..errors import InputError


def compile_command(
    plan: Path = typer.Argument(..., help="Plan file (.json)."),
    out: Path = typer.Option(..., "--out", "-o", help="Program file to write (.json)."),
    scene: Path = typer.Option(
        None, "--scene", help="Scene file of the cell (default: the furniture's bundled scene)."
    ),
    domain: str = typer.Option(
        None, "--domain", help="Domain name or file (default: the plan's, else the furniture's)."
    ),
) -> None:
    """Compile a plan into motion primitives with target poses in the cell's world frame."""
    from ..compile import bundled_scene_for, compile_plan, write_program
    from ..io.plan_json import load_plan_json

    if out.suffix.lower() != ".json":
        raise InputError(f"expected -o to name a .json file, found {out.name!r}", where=str(out))
    doc = load_plan_json(plan)
    scene_path = scene if scene is not None else bundled_scene_for(doc)
    program = compile_plan(doc, scene_path, domain=domain, plan_path=str(plan))
    write_program(program, out)
    count = sum(len(u.primitives) for u in program.units)
    typer.echo(f"wrote {out}: {len(program.units)} units, {count} primitives ({program.domain})")


def register(app: typer.Typer) -> set[str]:
    app.command("compile")(compile_command)
    return {"compile"}
