"""``foonkit train NAME``: train a recognizer backend on synthetic recordings."""

from __future__ import annotations

from pathlib import Path

import typer

from ._common import check_out, examples, overwrite_option
from ._progress import progress_bar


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
    title = f"training {name} ({config})"
    with progress_bar(title) as bar:

        def report(step: int, total: int, figures: dict) -> None:
            bar.describe("  ".join([title, *(_figure(k, v) for k, v in figures.items())]))
            bar(step, total)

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
    shown = ", ".join(_figure(k, v) for k, v in summary.items())
    typer.echo(f"wrote {out}" + (f": {shown}" if shown else ""))


def _figure(key: str, value: object) -> str:
    return f"{key} {value:.4g}" if isinstance(value, float) else f"{key} {value}"


EXAMPLES = examples(
    "foonkit synth --count 40 -o data && foonkit train hfswin --data data -o hfswin.safetensors",
    "foonkit train pose --data data --config full --device cuda -o pose.safetensors",
)


def register(app: typer.Typer) -> set[str]:
    app.command("train", epilog=EXAMPLES)(train)
    return {"train"}
