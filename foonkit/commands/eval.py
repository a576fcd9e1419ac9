"""``foonkit eval actions``, ``plans``, ``recognizer`` and ``pose``: scores against ground
truth."""

from __future__ import annotations

from pathlib import Path

import typer

from ._common import (
    FORMAT_OPTION,
    OutputFormat,
    backend_options,
    examples,
    print_json,
    print_table,
)
from ._progress import progress_bar

eval_app = typer.Typer(
    help="Evaluate action recognition, built plans or part poses against ground truth.",
    epilog=examples(
        "foonkit eval plans --ref rec/plan.json --pred plan.json",
        "foonkit eval actions --gt gt_segments.json --pred p3d_pred.csv.gz",
        "foonkit eval pose --data examples/ikea/demo",
        "foonkit eval recognizer --data data/",
    ),
    no_args_is_help=True,
    rich_markup_mode=None,
)


def _check_action_inputs(gt_tracks: dict, pred_tracks: dict, gt: Path, pred: Path) -> None:
    """Ground truth has one label a frame; predictions carry class scores. An input of the
    other kind on either side means the two are swapped or wrong: say so before scoring."""
    from ..errors import InputError

    def soft(track) -> bool:
        probs = track.frame_probs if track.frame_probs is not None else track.probs
        return probs is not None and bool(((probs > 0) & (probs < 1)).any())

    if any(soft(t) for t in gt_tracks.values()):
        raise InputError(
            "expected ground truth (one label per frame) for --gt, found class scores; "
            "are --gt and --pred swapped?",
            where=str(gt),
        )
    if not any(t.has_scores for t in pred_tracks.values()):
        raise InputError(
            "expected predictions with class scores for --pred, found labels only (ground "
            "truth?); are --gt and --pred swapped?",
            where=str(pred),
        )


@eval_app.command(
    "actions",
    epilog=examples(
        "foonkit eval actions --gt gt_segments.json --pred p3d_pred.csv.gz",
        "foonkit eval actions --gt rec/annotations.json --pred detections.json --format json",
    ),
)
def actions(
    gt: Path = typer.Option(
        ..., "--gt", metavar="FILE", help="ground truth: IKEA ASM segments JSON or detections"
    ),
    pred: Path = typer.Option(
        ..., "--pred", metavar="FILE", help="predictions: IKEA ASM CSV(.gz)/JSON or detections"
    ),
    official: bool = typer.Option(
        True,
        "--official/--plain",
        help="IKEA ASM's last-frame-NA rasterisation and one-frame-run rule",
    ),
    fmt: OutputFormat = FORMAT_OPTION,
) -> None:
    """Frame top-1/top-3 accuracy, macro recall and mAP (IKEA ASM protocol, percent)."""
    from ..check.load import load_tracks
    from ..io.ikea_asm import ACTION_CLASSES
    from ..metrics.actions import action_metrics, track_segments

    gt_tracks = load_tracks(gt)
    pred_tracks = load_tracks(pred)
    _check_action_inputs(gt_tracks, pred_tracks, gt, pred)
    labels = {lab for t in [*gt_tracks.values(), *pred_tracks.values()] for lab in t.labels}
    classes = ACTION_CLASSES if labels <= set(ACTION_CLASSES) else sorted(labels)
    result = action_metrics(
        {v: track_segments(t) for v, t in gt_tracks.items()},
        pred_tracks,
        classes,
        official=official,
    )
    if fmt is OutputFormat.json:
        print_json(result)
        return
    print_table(
        ["videos", "top-1 %", "top-3 %", "macro recall %", "mAP %"],
        [[len(result["videos"]), result["top1"], result["top3"], result["macro_recall"],
          result["mAP"]]],
    )  # fmt: skip
    typer.echo(
        "rasterisation: "
        + ("official (the last frame of each segment counts as NA)" if official else "plain")
    )


def _plan_files(path: Path) -> dict[str, Path]:
    from ..errors import InputError

    if path.is_file():
        return {path.stem: path}
    if path.is_dir():
        files = sorted(p for p in path.rglob("*.json") if p.is_file())
        return {str(p.relative_to(path).with_suffix("")): p for p in files}
    raise InputError("no such file or folder", where=str(path))


def _check_plan_inputs(ref_plan, pred_plan, ref: Path, pred: Path) -> None:
    """A reference that a decoder built, against a prediction that is ground truth, is the
    two swapped."""
    from ..errors import InputError

    built = "decode" in ref_plan.metadata.extra
    truth = "ground truth" in (pred_plan.metadata.recognizer or "")
    if built and truth:
        raise InputError(
            "the reference was built by 'foonkit build' and the prediction is ground truth; "
            "are --ref and --pred swapped?",
            where=f"{ref}, {pred}",
        )


@eval_app.command(
    "plans",
    epilog=examples(
        "foonkit eval plans --ref rec/plan.json --pred plan.json",
        "foonkit eval plans --ref truth/ --pred built/ --per-plan",
    ),
)
def plans(
    ref: Path = typer.Option(
        ..., "--ref", metavar="FILE|FOLDER", help="reference plan file or folder"
    ),
    pred: Path = typer.Option(
        ..., "--pred", metavar="FILE|FOLDER", help="built plan file or folder"
    ),
    ged_max_nodes: int = typer.Option(
        30,
        "--ged-max-nodes",
        min=0,
        help="compute GED only for plans up to this many nodes (0: none)",
    ),
    per_plan: bool = typer.Option(
        False, "--per-plan", help="list every plan's figures (always listed up to 20 plans)"
    ),
    fmt: OutputFormat = FORMAT_OPTION,
) -> None:
    """Unit precision/recall/F1, segmental edit score and normalised graph edit distance, per
    plan and mean (higher is better, except GED: 0 = the same graph), and whether each built
    plan reaches its domain's goal (the shipped domain its metadata names)."""
    from ..check.load import load_document
    from ..errors import InputError
    from ..metrics.plans import compare_plans, mean_scores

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
    with progress_bar("comparing plans", total=len(pairs)) as bar:
        for name, rp, pp in pairs:
            a, b = load_document(rp, "plan"), load_document(pp, "plan")
            _check_plan_inputs(a, b, rp, pp)
            scores = compare_plans(a, b, ged_max_nodes=ged_max_nodes, domain=_plan_domain(b))
            rows.append({"name": name, **scores})
            bar.advance()
    result = {
        **mean_scores(rows),
        "plans": rows,
        "unmatched_ref": sorted(set(refs) - set(preds)) if not ref.is_file() else [],
        "unmatched_pred": sorted(set(preds) - set(refs)) if not pred.is_file() else [],
    }
    if fmt is OutputFormat.json:
        print_json(result)
        return
    header = ["plans", "unit precision", "unit recall", "unit F1", "edit score", "GED"]
    keys = ["unit_precision", "unit_recall", "unit_f1", "edit_score", "ged"]
    goals = [r for r in rows if r.get("reaches_goal") is not None]
    print_table(header, [[len(rows), *(result[k] for k in keys)]])
    if per_plan or len(rows) <= 20:
        typer.echo("")
        print_table(
            ["plan", *header[1:], "reaches goal"],
            [[r["name"], *(r[k] for k in keys), _goal_cell(r)] for r in rows],
        )
    else:
        typer.echo(f"(--per-plan lists the {len(rows)} plans one by one)")
    if goals:
        reached = sum(r["reaches_goal"] for r in goals)
        typer.echo(f"goal: {reached} of {len(goals)} built plan(s) reach their domain's goal")
        for r in goals:
            if not r["reaches_goal"]:
                typer.echo(f"  {r['name']}: {'; '.join(r['goal_missing'])}")
    skipped = len(rows) - result["ged_plans"]
    if skipped:
        typer.echo(
            f"GED: normalised graph edit distance, 0 = the same graph; computed for the "
            f"{result['ged_plans']} plan(s) with at most {ged_max_nodes} nodes "
            f"('-' for the {skipped} larger ones, where it is too slow; --ged-max-nodes)"
        )
    for side, names in (
        ("reference", result["unmatched_ref"]),
        ("built", result["unmatched_pred"]),
    ):
        if names:
            typer.echo(f"note: {len(names)} {side} plan(s) have no partner: {', '.join(names[:3])}")


def _goal_cell(row: dict) -> str:
    if row.get("reaches_goal") is None:
        return "-"
    return "yes" if row["reaches_goal"] else "no"


def _plan_domain(plan):
    """The shipped domain a plan's metadata names, or None (no domain, or not a shipped one)."""
    from ..domains import named_domain
    from ..errors import FoonkitError

    if not plan.metadata.domain:
        return None
    try:
        return named_domain(plan.metadata.domain, plan.metadata.source or "plan")
    except FoonkitError:
        return None


@eval_app.command(
    "pose",
    epilog=examples(
        "foonkit eval pose --data examples/ikea/demo",
        "foonkit eval pose --data data/ --split test --every 2 --format json",
        "foonkit eval pose --data data/ --masks hfswin",
    ),
)
def pose(
    data: Path = typer.Option(
        ...,
        "--data",
        metavar="FOLDER",
        help="recording, dataset (splits.json) or folder of datasets",
    ),
    split: str = typer.Option("test", "--split", metavar="NAME", help="train, val, test or all"),
    weights: Path = typer.Option(
        None,
        "--weights",
        metavar="FILE",
        help="pose model (.safetensors); default: the bundled model",
    ),
    model: str = typer.Option("pose", "--model", metavar="NAME", help="pose estimator backend"),
    device: str = typer.Option("cpu", "--device", metavar="DEVICE", help="cpu or cuda"),
    refine: int = typer.Option(
        None, "--refine", min=0, help="ICP iterations (default: the model's)"
    ),
    every: int = typer.Option(1, "--every", min=1, help="score every k-th frame"),
    masks: str = typer.Option(
        "truth",
        "--masks",
        metavar="SOURCE",
        help="part masks: truth (the recordings' instance masks) or a recognizer that "
        "segments parts (e.g. hfswin, its bundled model); a part it misses counts as a failure",
    ),
    fmt: OutputFormat = FORMAT_OPTION,
) -> None:
    """ADD-S AUC, ADD-S < 1/2/5 cm and ADD AUC (percent, 0.1 m maximum), per part model."""
    from ..errors import InputError
    from ..plugins import load_backend
    from ..plugins import recognizer as make_recognizer

    if not data.exists():
        raise InputError("no such recording or dataset", where=str(data))
    cls = load_backend("recognizer", model)
    if not hasattr(cls, "evaluate"):
        raise InputError(f"recognizer {model!r} has no pose evaluation")
    cls().require()
    masks_from = None
    if masks != "truth":
        takes_device = "device" in load_backend("recognizer", masks).options
        given = {"device": device} if takes_device else {}
        segmenter = make_recognizer(masks, **backend_options("recognizer", masks, given))
        segmenter.require()
        masks_from = segmenter.recognize
    with progress_bar(f"pose: {data.name}") as advance:
        result = cls.evaluate(
            data,
            split=split,
            weights=weights,
            device=device,
            refine=refine,
            stride=every,
            masks_from=masks_from,
            masks_name=masks,
            progress=advance,
        )
    if fmt is OutputFormat.json:
        print_json(result)
        return
    typer.echo(
        f"{result['count']} poses in {result['frames']} frames of {result['recordings']} "
        f"recording(s); model {result['config']}, ICP {result['refine']} iterations; "
        f"masks: {result['masks']}"
        + (f", {result['missed']} parts missed" if result["masks"] != "truth" else "")
    )
    keys = ["count", "adds_auc", "adds_lt_1cm", "adds_lt_2cm", "adds_lt_5cm", "add_auc"]
    rows = [*result["classes"], {"object": "all", **result}]
    if "found" in result:
        rows.append({"object": "all found", **result["found"]})
    print_table(
        ["object", "poses", "ADD-S AUC", "< 1 cm %", "< 2 cm %", "< 5 cm %", "ADD AUC"],
        [[row["object"], *(row[k] for k in keys)] for row in rows],
    )


@eval_app.command(
    "recognizer",
    epilog=examples(
        "foonkit eval recognizer --data data/",
        "foonkit eval recognizer --data data/ --split all --head frame --format json",
    ),
)
def recognizer(
    data: Path = typer.Option(
        ...,
        "--data",
        metavar="FOLDER",
        help="dataset from 'foonkit synth --count' (or a folder of them)",
    ),
    split: str = typer.Option("test", "--split", metavar="NAME", help="train, val, test or all"),
    name: str = typer.Option(
        "hfswin", "--recognizer", "-r", metavar="NAME", help="recognizer backend"
    ),
    weights: Path = typer.Option(
        None, "--weights", metavar="FILE", help="model weights; default: the bundled model"
    ),
    fps: float = typer.Option(None, "--fps", help="recognize at this frame rate (frames skipped)"),
    device: str = typer.Option(None, "--device", metavar="DEVICE", help="cpu or cuda"),
    head: str = typer.Option(
        None, "--head", metavar="NAME", help="hfswin: temporal (default) or frame"
    ),
    official: bool = typer.Option(
        False, "--official/--plain", help="IKEA ASM's last-frame-NA rasterisation for actions"
    ),
    fmt: OutputFormat = FORMAT_OPTION,
) -> None:
    """Recognize every recording of a split and score it: actions (top-1, top-3, macro recall,
    mAP, percent), segmentation (mean accuracy, mIoU) and the plan after build (unit F1, edit
    score)."""
    import time

    from ..errors import InputError
    from ..io.dataset import dataset_recordings
    from ..metrics.recognizer import score_recording, summarise
    from ..plugins import recognizer as make_recognizer
    from ._common import backend_options

    recordings = dataset_recordings(data, split)
    if not recordings:
        raise InputError(f"the {split!r} split is empty", where=str(data))
    given = {"weights": weights, "fps": fps, "device": device, "head": head}
    backend = make_recognizer(name, **backend_options("recognizer", name, given))
    backend.require()
    rows, seconds = [], 0.0
    with progress_bar(f"{name} on {len(recordings)} recordings", total=len(recordings)) as bar:
        for rec in recordings:
            started = time.perf_counter()
            det = backend.recognize(rec)
            seconds += time.perf_counter() - started
            rows.append(score_recording(rec, det, official=official))
            bar.advance()
    result = summarise(rows)
    result["recognize_seconds"] = seconds
    result["frames_per_s"] = result["frames"] / seconds if seconds > 0 else None
    result["split"] = split
    if fmt is OutputFormat.json:
        print_json(result)
        return
    typer.echo(f"{result['recordings']} recording(s) of the {split!r} split, "
               f"{result['frames']} frames")  # fmt: skip
    print_table(
        ["top-1 %", "top-3 %", "macro recall %", "mAP %", "mean acc.", "mIoU", "unit F1",
         "edit score"],
        [[result[k] for k in ("top1", "top3", "macro_recall", "mAP", "mean_accuracy", "mIoU",
                              "unit_f1", "edit_score")]],
    )  # fmt: skip
    rate = result["frames_per_s"]
    typer.echo(f"domain named correctly in {result['domain_accuracy'] * 100:.0f} % of the "
               f"recordings; {f'{rate:.1f} frames/s' if rate else 'speed n/a'}")  # fmt: skip


def register(app: typer.Typer) -> set[str]:
    app.add_typer(eval_app, name="eval")
    return {"eval"}
