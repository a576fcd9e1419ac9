"""Commands that later issues bring. They appear in ``foonkit --help`` and exit 2 saying which
issue brings them."""

from __future__ import annotations

import typer

from ..errors import NotImplementedYet

PLANNED: dict[str, tuple[str, str]] = {
    "build": ("[build]", "Build a plan from detections (segment, decode with the domain)."),
    "eval": ("[build]", "Evaluate action recognition or built plans against ground truth."),
    "synth": ("[synth]", "Render synthetic IKEA demonstrations with ground truth."),
    "train": ("[vision]", "Train a recognizer or the pose estimator."),
    "recognize": ("[vision]", "Run a recognizer on a recording to get detections."),
    "view": ("[execute]", "Open a recording, plan or trace in rerun."),
    "demo": ("[demo]", "Run the whole IKEA pipeline on the bundled example."),
}


def _placeholder(name: str, issue: str):
    def command(
        args: list[str] = typer.Argument(None, help="not yet available"),
    ) -> None:
        raise NotImplementedYet(
            f"'foonkit {name}' is not available yet: the {issue} issue brings it"
        )

    return command


def register(app: typer.Typer, skip: set[str]) -> None:
    """Add a placeholder for each planned command that no module registered yet."""
    for name, (issue, help_text) in PLANNED.items():
        if name in skip:
            continue
        app.command(
            name,
            help=f"{help_text} (not available yet: {issue})",
            context_settings={"allow_extra_args": True, "ignore_unknown_options": True},
        )(_placeholder(name, issue))
