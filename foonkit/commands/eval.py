"""``foonkit eval actions``, ``foonkit eval plans`` and ``foonkit eval recognizer``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import typer

from ..errors import InputError
from ._common import OutputFormat, print_json

eval_app = typer.Typer(
    help="Evaluate action recognition or built plans against ground truth.", no_args_is_help=True
)


def _segments(track) -> list[tuple[str, int, int]]:
    starts, ends, lab = track.runs()
    return [
        (track.labels[int(c)], int(s), int(e)) for s, e, c in zip(starts, ends, lab, strict=False)
    ]


@eval_app.command("actions")
def actions(
    gt: Path = typer.Option(..., "--gt", help="ground truth: IKEA ASM segments JSON or detections"),
    pred: Path = typer.Option(
        ..., "--pred", help="predictions: IKEA ASM CSV(.gz)/JSON or detections"
    ),
    official: bool = typer.Option(
        True,
        "--official/--plain",
        help="IKEA ASM's last-frame-NA rasterisation and one-frame-run rule",
    ),
    fmt: OutputFormat = typer.Option(OutputFormat.text, "--format", help="text or json"),
) -> None:
    """Frame top-1/top-3 accuracy, macro recall and mAP (IKEA ASM protocol, percent)."""
    from ..io.detections import read_any
    from ..io.ikea_asm import ACTION_CLASSES
    from ..metrics.actions import action_metrics

    gt_tracks = read_any(gt)
    pred_tracks = read_any(pred)
    labels = {lab for t in [*gt_tracks.values(), *pred_tracks.values()] for lab in t.labels}
    classes = ACTION_CLASSES if labels <= set(ACTION_CLASSES) else sorted(labels)
    result = action_metrics(
        {v: _segments(t) for v, t in gt_tracks.items()}, pred_tracks, classes, official=official
    )
    if fmt is OutputFormat.json:
        print_json(result)
        return
    typer.echo(f"videos        {len(result['videos'])}")
    for key in ("top1", "top3", "macro_recall", "mAP"):
        typer.echo(f"{key:<13} {result[key]:.2f}")
    typer.echo(
        "rasterisation " + ("official (last frame of each segment = NA)" if official else "plain")
    )


def _plan_files(path: Path) -> dict[str, Path]:
    if path.is_file():
        return {path.stem: path}
    if path.is_dir():
        files = sorted(p for p in path.rglob("*.json") if p.is_file())
        return {str(p.relative_to(path).with_suffix("")): p for p in files}
    raise InputError("no such file or folder", where=str(path))


@eval_app.command("plans")
def plans(
    ref: Path = typer.Option(..., "--ref", help="reference plan file or folder"),
    pred: Path = typer.Option(..., "--pred", help="built plan file or folder"),
    ged_max_nodes: int = typer.Option(30, "--ged-max-nodes", help="skip GED above this many nodes"),
    fmt: OutputFormat = typer.Option(OutputFormat.text, "--format", help="text or json"),
) -> None:
    """Unit precision/recall/F1, segmental edit score and normalised GED, per plan and mean."""
    from ..io.plan_json import load_plan_json
    from ..metrics.plans import compare_plans

    refs, preds = _plan_files(ref), _plan_files(pred)
    if ref.is_file() and pred.is_file():
        pairs = [(ref.stem, ref, pred)]
    else:
        pairs = [(name, refs[name], preds[name]) for name in refs if name in preds]
    if not pairs:
        raise InputError(
            f"no plans matched by name between {ref} ({len(refs)}) and {pred} ({len(preds)})"
        )
    rows = []
    for name, rp, pp in pairs:
        row = compare_plans(load_plan_json(rp), load_plan_json(pp), ged_max_nodes=ged_max_nodes)
        rows.append({"name": name, **row})
    geds = [r["ged"] for r in rows if r["ged"] is not None]
    result = {
        "unit_precision": float(np.mean([r["unit_precision"] for r in rows])),
        "unit_recall": float(np.mean([r["unit_recall"] for r in rows])),
        "unit_f1": float(np.mean([r["unit_f1"] for r in rows])),
        "edit_score": float(np.mean([r["edit_score"] for r in rows])),
        "ged": float(np.mean(geds)) if geds else None,
        "ged_plans": len(geds),
        "plans": rows,
        "unmatched_ref": sorted(set(refs) - set(preds)) if not ref.is_file() else [],
        "unmatched_pred": sorted(set(preds) - set(refs)) if not pred.is_file() else [],
    }
    if fmt is OutputFormat.json:
        print_json(result)
        return
    typer.echo(f"plans         {len(rows)}")
    for key in ("unit_precision", "unit_recall", "unit_f1", "edit_score"):
        typer.echo(f"{key:<14}{result[key]:.3f}")
    typer.echo(
        f"ged           {'n/a' if result['ged'] is None else format(result['ged'], '.3f')} "
        f"({len(geds)} plan(s) within the size cutoff)"
    )


@eval_app.command("recognizer")
def recognizer(
    data: Path = typer.Option(
        ..., "--data", help="dataset from 'foonkit synth --count' (or a folder of them)"
    ),
    split: str = typer.Option("test", "--split", help="train, val, test or all"),
    name: str = typer.Option("hfswin", "--recognizer", "-r", help="recognizer backend"),
    weights: Path = typer.Option(
        None, "--weights", help="model weights; default: the bundled model"
    ),
    fps: float = typer.Option(None, "--fps", help="recognize at this frame rate (frames skipped)"),
    device: str = typer.Option(None, "--device", help="cpu or cuda (default: cpu)"),
    head: str = typer.Option(None, "--head", help="hfswin: temporal (default) or frame"),
    official: bool = typer.Option(
        False, "--official/--plain", help="IKEA ASM's last-frame-NA rasterisation for actions"
    ),
    fmt: OutputFormat = typer.Option(OutputFormat.text, "--format", help="text or json"),
) -> None:
    """Recognize every recording of a split and score it: actions (top-1, top-3, macro recall,
    mAP), segmentation (mean accuracy, mIoU) and the plan after build (unit F1, edit score)."""
    import time

    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

    from ..io.dataset import dataset_recordings
    from ..metrics.recognizer import score_recording, summarise
    from ..plugins import recognizer as make_recognizer
    from .recognize import _backend_options

    recordings = dataset_recordings(data, split)
    if not recordings:
        raise InputError(f"the {split!r} split is empty", where=str(data))
    given = {"weights": weights, "fps": fps, "device": device, "head": head}
    backend = make_recognizer(name, **_backend_options("recognizer", name, given))
    backend.require()
    rows, seconds = [], 0.0
    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn())
    with Progress(*columns, console=Console(stderr=True), transient=True) as bar:
        task = bar.add_task(f"{name} on {len(recordings)} recordings", total=len(recordings))
        for rec in recordings:
            started = time.perf_counter()
            det = backend.recognize(rec)
            seconds += time.perf_counter() - started
            rows.append(score_recording(rec, det, official=official))
            bar.advance(task)
    result = summarise(rows)
    result["recognize_seconds"] = seconds
    result["frames_per_s"] = result["frames"] / seconds if seconds > 0 else None
    result["split"] = split
    if fmt is OutputFormat.json:
        print_json(result)
        return
    typer.echo(f"recordings    {result['recordings']} ({split}), {result['frames']} frames")
    for key in ("top1", "top3", "macro_recall", "mAP"):
        typer.echo(f"{key:<14}{result[key]:.2f}")
    typer.echo(f"mean_accuracy {result['mean_accuracy']:.3f}")
    typer.echo(f"mIoU          {result['mIoU']:.3f}")
    typer.echo(f"unit_f1       {result['unit_f1']:.3f}")
    typer.echo(f"edit_score    {result['edit_score']:.3f}")
    typer.echo(f"domain        {result['domain_accuracy'] * 100:.0f} % named correctly")
    rate = result["frames_per_s"]
    typer.echo(f"speed         {rate:.1f} frames/s" if rate else "speed         n/a")


def register(app: typer.Typer) -> set[str]:
    app.add_typer(eval_app, name="eval")
    return {"eval"}
