"""``foonkit recognizers`` and ``foonkit executors``: the installed backends and whether each
can run on this machine."""

from __future__ import annotations

import typer

from ._common import OutputFormat, examples, print_json


def _list(kind: str, output: OutputFormat) -> None:
    from ..plugins import describe  # entry-point discovery only when the backends are listed

    infos = describe(kind)
    if output is OutputFormat.json:
        print_json(
            [
                {
                    "name": i.name,
                    "target": i.target,
                    "distribution": i.distribution,
                    "summary": i.summary,
                    "available": i.available,
                    "reason": i.reason,
                }
                for i in infos
            ]
        )
        return
    if not infos:
        typer.echo(f"no {kind}s installed")
        return
    width = max(len(i.name) for i in infos)
    for i in infos:
        state = "ready" if i.available else f"unavailable: {i.reason}"
        origin = f" [{i.distribution}]" if i.distribution and i.distribution != "foonkit" else ""
        typer.echo(f"{i.name:<{width}}  {state}{origin}")
        if i.summary:
            typer.echo(f"{'':<{width}}  {i.summary}")


def recognizers(
    output: OutputFormat = typer.Option(OutputFormat.text, "--format", help="text or json."),
) -> None:
    """List the recognizer backends (recording -> detections) and whether each can run here."""
    _list("recognizer", output)


def executors(
    output: OutputFormat = typer.Option(OutputFormat.text, "--format", help="text or json."),
) -> None:
    """List the executor backends (program -> trace) and whether each can run here."""
    _list("executor", output)


def register(app: typer.Typer) -> set[str]:
    app.command(
        "recognizers", epilog=examples("foonkit recognizers", "foonkit recognizers --format json")
    )(recognizers)
    app.command(
        "executors", epilog=examples("foonkit executors", "foonkit executors --format json")
    )(executors)
    return {"recognizers", "executors"}
