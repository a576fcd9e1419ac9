"""``foonkit schema``: write or check the generated JSON Schemas."""

from __future__ import annotations

from pathlib import Path

import typer

from ..io.atomic import write_text_atomic
from ..schema.export import schema_names, schema_text, stale_schemas


def default_schema_dir() -> Path:
    """``schemas/`` of the source checkout when run from one, else ``./schemas``."""
    checkout = Path(__file__).resolve().parents[2] / "schemas"
    return checkout if checkout.is_dir() else Path("schemas")


def schema(
    check: bool = typer.Option(False, "--check", help="Exit 1 and show the diff if stale."),
    out: Path = typer.Option(None, "--out", "-o", help="Folder to write to (default: schemas/)."),
) -> None:
    """Write schemas/<name>.schema.json from the models, or check that they are current."""
    folder = out or default_schema_dir()
    if check:
        stale = stale_schemas(folder)
        for diff in stale.values():
            typer.echo(diff, nl=False)
        if stale:
            typer.echo(
                f"error: {len(stale)} stale schema file(s) in {folder}: "
                + ", ".join(stale)
                + "; run 'foonkit schema' to regenerate",
                err=True,
            )
            raise typer.Exit(1)
        typer.echo(f"{len(schema_names())} schema file(s) in {folder} are current.")
        return
    folder.mkdir(parents=True, exist_ok=True)
    for name in schema_names():
        write_text_atomic(folder / f"{name}.schema.json", schema_text(name))
        typer.echo(f"wrote {folder / f'{name}.schema.json'}")


def register(app: typer.Typer) -> set[str]:
    app.command("schema")(schema)
    return {"schema"}
