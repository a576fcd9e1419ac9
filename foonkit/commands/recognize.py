"""``foonkit recognize``: run a recognizer (and optionally the pose estimator) on a recording."""

from __future__ import annotations

import time
from pathlib import Path

import typer

from ._common import backend_options, check_out, examples, overwrite_option
from ._progress import progress_bar


def recognize(
    recording: Path = typer.Argument(
        ..., metavar="RECORDING", help="Recording folder (camera.json, rgb/, depth/)."
    ),
    out: Path = typer.Option(
        ..., "--out", "-o", metavar="FILE", help="Detections file to write (.json)."
    ),
    recognizer: str = typer.Option(
        "hfswin",
        "--recognizer",
        "-r",
        help="Recognizer backend ('foonkit recognizers' lists them).",
    ),
    weights: Path = typer.Option(
        None,
        "--weights",
        metavar="FILE",
        help="Model weights (.safetensors); default: the bundled model.",
    ),
    fps: float = typer.Option(None, "--fps", help="Recognize at this frame rate (frames skipped)."),
    device: str = typer.Option(None, "--device", help="cpu or cuda (default: cpu)."),
    pose: bool = typer.Option(False, "--pose", help="Add 6-DoF part poses to the detections."),
    pose_model: str = typer.Option(
        "pose", "--pose-model", help="Pose estimator backend used with --pose."
    ),
    pose_weights: Path = typer.Option(
        None, "--pose-weights", help="Pose model weights; default: the bundled model."
    ),
    masks: str = typer.Option(
        None, "--masks", help="With --pose: where part masks come from (truth or the recognizer)."
    ),
    overwrite: bool = overwrite_option(),
) -> None:
    """Turn a recording into detections: per-frame actions, part masks and, with --pose, poses."""
    from ..check.detections import check_detections
    from ..check.load import raise_first
    from ..errors import InputError
    from ..io.detections import write_detections
    from ..plugins import recognizer as make_recognizer

    if out.suffix.lower() != ".json":
        raise InputError(f"expected -o to name a .json file, found {out.name!r}", where=str(out))
    if not recording.exists():
        raise InputError("no such recording", where=str(recording))
    check_out(out, overwrite)
    chain = [
        (recognizer, {"weights": weights, "fps": fps, "device": device}),
    ]
    if pose:
        chain.append((pose_model, {"weights": pose_weights, "device": device, "masks": masks}))
    elif masks is not None or pose_weights is not None:
        raise InputError("--masks and --pose-weights need --pose")
    backends = []
    for name, given in chain:
        backend = make_recognizer(name, **backend_options("recognizer", name, given))
        backend.require()
        backends.append(backend)
    detections = None
    started = time.perf_counter()
    for backend in backends:
        with progress_bar(f"{backend.name}: {recording.name}") as bar:
            detections = backend.recognize(recording, detections=detections, progress=bar)
    seconds = time.perf_counter() - started
    raise_first(check_detections(detections, path=str(out)))
    write_detections(detections, out)
    frames = len(detections.frames or detections.segments or [])
    rate = f", {frames / seconds:.1f} frames/s" if seconds > 0 and frames else ""
    typer.echo(f"wrote {out}: {frames} frames by {' + '.join(b.name for b in backends)}{rate}")


EXAMPLES = examples(
    "foonkit recognize examples/ikea/demo -o detections.json",
    "foonkit recognize rec --pose -o detections.json",
    "foonkit recognize rec -r annotations -o truth.json",
)


def register(app: typer.Typer) -> set[str]:
    app.command("recognize", epilog=EXAMPLES)(recognize)
    return {"recognize"}
