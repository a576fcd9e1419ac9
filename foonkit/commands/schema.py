"""``foonkit schema``: write or check the generated JSON Schemas."""

from __future__ import annotations

from pathlib import Path

import typer

from ._common import examples


def schema(
    check: bool = typer.Option(False, "--check", help="Exit 1 and show the diff if stale."),
    out: Path = typer.Option(
        None, "--out", "-o", metavar="FOLDER", help="Folder to write to (default: schemas/)."
    ),
) -> None:
    """Write schemas/<name>.schema.json from the models, or check that they are current."""
    from ..check.kinds import published_schemas
    from ..io.atomic import write_text_atomic
    from ..resources import schemas_dir
    from ..schema.export import schema_text, stale_schemas

    folder = out or schemas_dir()
    models = published_schemas()
    if check:
        stale = stale_schemas(folder, models)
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
        typer.echo(f"{len(models)} schema file(s) in {folder} are current.")
        return
    folder.mkdir(parents=True, exist_ok=True)
    for name, model in sorted(models.items()):
        write_text_atomic(folder / f"{name}.schema.json", schema_text(name, model))
        typer.echo(f"wrote {folder / f'{name}.schema.json'}")


EXAMPLES = examples("foonkit schema --check", "foonkit schema -o /tmp/schemas")


def register(app: typer.Typer) -> set[str]:
    app.command("schema", epilog=EXAMPLES)(schema)
    return {"schema"}
