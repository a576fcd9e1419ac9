"""Commands this version of foonkit lists but does not have yet. They appear in
``foonkit --help`` and exit 2 with a one-line message, so scripts fail clearly."""

from __future__ import annotations

import typer

from ..errors import NotImplementedYet

PLANNED: dict[str, str] = {
    "compile": "Compile a plan and scene into motion primitives.",
    "execute": "Execute a plan in simulation (pybullet) or as a dry run.",
}


def _placeholder(name: str):
    def command(
        args: list[str] = typer.Argument(None, help="not yet available"),
    ) -> None:
        raise NotImplementedYet(f"'foonkit {name}' is not available in this version of foonkit")

    return command


def register(app: typer.Typer, skip: set[str]) -> None:
    """Add a placeholder for each planned command that no module registered."""
    for name, help_text in PLANNED.items():
        if name in skip:
            continue
        app.command(
            name,
            help=f"{help_text} (not available in this version)",
            context_settings={"allow_extra_args": True, "ignore_unknown_options": True},
        )(_placeholder(name))
