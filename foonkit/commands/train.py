"""``foonkit train NAME``: train a recognizer backend on synthetic recordings."""

from __future__ import annotations

from pathlib import Path

import typer

from ._common import check_out, examples, overwrite_option


def train(
    name: str = typer.Argument(..., help="Recognizer to train (e.g. hfswin, pose)."),
    data: Path = typer.Option(
        ..., "--data", metavar="FOLDER", help="Dataset folder from 'foonkit synth --count'."
    ),
    out: Path = typer.Option(
        ..., "--out", "-o", metavar="FILE", help="Weights file to write (.safetensors)."
    ),
    config: str = typer.Option(None, "--config", help="Model configuration (default: small)."),
    epochs: int = typer.Option(None, "--epochs", help="Training epochs (default: the config's)."),
    seed: int = typer.Option(0, "--seed", help="Random seed; the same seed gives the same model."),
    resume: bool = typer.Option(False, "--resume", help="Continue from the checkpoint beside -o."),
    device: str = typer.Option("cpu", "--device", help="cpu or cuda."),
    overwrite: bool = overwrite_option(),
) -> None:
    """Train a recognizer's model and write it as safetensors (config and classes inside)."""
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeRemainingColumn,
    )

    from ..errors import InputError, UnknownName
    from ..plugins import Trainable, load_backend

    cls = load_backend("recognizer", name)
    if not issubclass(cls, Trainable):
        raise InputError(f"recognizer {name!r} has no model to train")
    cls(**{}).require()
    if config is None:
        config = "small" if "small" in cls.configs else cls.configs[0]
    if config not in cls.configs:
        raise UnknownName(f"{name} config", config, cls.configs)
    if out.suffix.lower() != ".safetensors":
        raise InputError(f"expected -o to name a .safetensors file, found {out.name!r}")
    if epochs is not None and epochs < 1:
        raise InputError(f"expected --epochs of at least 1, found {epochs}")
    if not resume:
        check_out(out, overwrite)
    console = Console(stderr=True)
    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[figures]}"),
        TimeRemainingColumn(),
    )
    with Progress(*columns, console=console, transient=True) as bar:
        task = bar.add_task(f"training {name} ({config})", total=None, figures="")

        def report(step: int, total: int, figures: dict) -> None:
            shown = "  ".join(
                f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}" for k, v in figures.items()
            )
            bar.update(task, completed=step, total=total, figures=shown)

        summary = cls.train(
            data,
            out,
            config=config,
            epochs=epochs,
            seed=seed,
            resume=resume,
            device=device,
            progress=report,
        )
    shown = ", ".join(
        f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}" for k, v in summary.items()
    )
    typer.echo(f"wrote {out}" + (f": {shown}" if shown else ""))


EXAMPLES = examples(
    "foonkit synth --count 40 -o data && foonkit train hfswin --data data -o hfswin.safetensors",
    "foonkit train pose --data data --config full --device cuda -o pose.safetensors",
)


def register(app: typer.Typer) -> set[str]:
    app.command("train", epilog=EXAMPLES)(train)
    return {"train"}
