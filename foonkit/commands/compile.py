"""``foonkit compile``: a plan and a scene into a program of motion primitives."""

from __future__ import annotations

from pathlib import Path

import typer

from ._common import check_out, examples, overwrite_option


def compile_command(
    plan: Path = typer.Argument(..., metavar="PLAN", help="Plan file (.json)."),
    out: Path = typer.Option(
        ..., "--out", "-o", metavar="FILE", help="Program file to write (.json)."
    ),
    scene: Path = typer.Option(
        None,
        "--scene",
        metavar="FILE",
        help="Scene file of the cell (default: the furniture's bundled scene).",
    ),
    domain: str = typer.Option(
        None,
        "--domain",
        metavar="NAME|PATH",
        help="Domain (default: the plan's, else the furniture's).",
    ),
    overwrite: bool = overwrite_option(),
) -> None:
    """Compile a plan into motion primitives with target poses in the cell's world frame."""
    from ..check.load import load_document
    from ..compile import bundled_scene_for, compile_plan, write_program
    from ..errors import InputError

    if out.suffix.lower() != ".json":
        raise InputError(f"expected -o to name a .json file, found {out.name!r}", where=str(out))
    check_out(out, overwrite)
    doc = load_document(plan, "plan")
    scene_path = scene if scene is not None else bundled_scene_for(doc)
    program = compile_plan(doc, scene_path, domain=domain, plan_path=str(plan))
    write_program(program, out)
    count = sum(len(u.primitives) for u in program.units)
    typer.echo(f"wrote {out}: {len(program.units)} units, {count} primitives ({program.domain})")


EXAMPLES = examples(
    "foonkit compile plan.json -o program.json",
    "foonkit compile plan.json --scene my_cell/scene.json -o program.json",
)


def register(app: typer.Typer) -> set[str]:
    app.command("compile", epilog=EXAMPLES)(compile_command)
    return {"compile"}
