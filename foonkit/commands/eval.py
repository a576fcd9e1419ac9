"""``foonkit eval actions`` and ``foonkit eval plans``."""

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
    """Unit precision/recall/F1, segmental edit score and normalised GED, per plan and mean;
    whether each built plan reaches its domain's goal (the domain its metadata names)."""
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
        built = load_plan_json(pp)
        row = compare_plans(
            load_plan_json(rp), built, ged_max_nodes=ged_max_nodes, domain=_plan_domain(built)
        )
        rows.append({"name": name, **row})
    goals = [r for r in rows if r["reaches_goal"] is not None]
    geds = [r["ged"] for r in rows if r["ged"] is not None]
    result = {
        "unit_precision": float(np.mean([r["unit_precision"] for r in rows])),
        "unit_recall": float(np.mean([r["unit_recall"] for r in rows])),
        "unit_f1": float(np.mean([r["unit_f1"] for r in rows])),
        "edit_score": float(np.mean([r["edit_score"] for r in rows])),
        "ged": float(np.mean(geds)) if geds else None,
        "ged_plans": len(geds),
        "reach_goal": sum(r["reaches_goal"] for r in goals),
        "goal_plans": len(goals),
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
    typer.echo(f"goal          {result['reach_goal']} of {len(goals)} plan(s) reach their goal")
    for r in goals:
        if not r["reaches_goal"]:
            typer.echo(f"  {r['name']}: {'; '.join(r['goal_missing'])}")


def _plan_domain(plan):
    """The domain a plan's metadata names, when foonkit can load it (else None)."""
    from ..domains import load_domain
    from ..errors import FoonkitError

    if plan.metadata is None or not plan.metadata.domain:
        return None
    try:
        return load_domain(plan.metadata.domain)
    except FoonkitError:
        return None


def register(app: typer.Typer) -> set[str]:
    app.add_typer(eval_app, name="eval")
    return {"eval"}
