"""``foonkit build``: detections (or IKEA ASM files, or a recording's ground truth) -> plan(s)."""

from __future__ import annotations

import json
from dataclasses import replace
from enum import Enum
from pathlib import Path

import typer

from ..decode.params import DecodeParams
from ..resources import shipped_domains
from ._common import check_out, examples, overwrite_option
from ._progress import progress_bar


class Decoder(str, Enum):
    viterbi = "viterbi"
    none = "none"


class Goal(str, Enum):
    off = "off"
    soft = "soft"
    hard = "hard"


def build(
    input: Path = typer.Argument(
        ...,
        metavar="INPUT",
        help="detections JSON, IKEA ASM segments JSON or predictions CSV(.gz), or a recording "
        "folder (its annotations.json: the ground truth)",
    ),
    out: Path = typer.Option(
        ...,
        "--out",
        "-o",
        metavar="FILE|FOLDER",
        help="plan file, or a folder when the input holds many videos",
    ),
    domain: str = typer.Option(
        None,
        "--domain",
        metavar="NAME|PATH",
        help="domain: "
        + ", ".join(shipped_domains())
        + ", or a domain file (default: the one the detections or the video name give)",
    ),
    decode: Decoder = typer.Option(
        None, "--decode", help="viterbi (the default with scores) or none (the paper's method)"
    ),
    min_frames: int = typer.Option(
        None, "--min-frames", min=1, help="--decode none: drop runs shorter than this"
    ),
    switch_penalty: float = typer.Option(
        None,
        "--switch-penalty",
        help=f"viterbi: nats per segment boundary [default: {DecodeParams.switch_penalty}, "
        f"{DecodeParams.robust().switch_penalty} with --robust]",
    ),
    irregular_penalty: float = typer.Option(
        None,
        "--irregular-penalty",
        help=f"viterbi: nats per irregular step [default: {DecodeParams.irregular_penalty}, "
        f"{DecodeParams.robust().irregular_penalty} with --robust]",
    ),
    beam: float = typer.Option(
        None, "--beam", help="viterbi: prune states this many nats behind the best (default: exact)"
    ),
    goal: Goal = typer.Option(
        None,
        "--goal",
        help="viterbi: prior that the demonstration ends in the domain's goal "
        f"[default: {DecodeParams.goal}; {DecodeParams.robust().goal} with --robust]",
    ),
    goal_weight: float = typer.Option(
        None,
        "--goal-weight",
        help=f"viterbi: soft goal, nats per part short [default: {DecodeParams.goal_weight}]",
    ),
    background_weight: float = typer.Option(
        None,
        "--background-weight",
        help="viterbi: multiplies the background (NA, other) probability "
        f"[default: {DecodeParams.background_weight}; "
        f"{DecodeParams.robust().background_weight} with --robust]",
    ),
    hide_rate: float = typer.Option(
        None,
        "--hide-rate",
        help="viterbi: share of the background probability a missed step may take "
        f"[default: {DecodeParams.hide_rate}; {DecodeParams.robust().hide_rate} with --robust]",
    ),
    split_frames: int = typer.Option(
        None,
        "--split-frames",
        min=1,
        help="viterbi: cut runs longer than this many frames into pieces [default: none]",
    ),
    durations: Path = typer.Option(
        None,
        "--durations",
        metavar="FILE",
        help="viterbi: per-action duration model (see --fit-durations)",
    ),
    fit_durations: Path = typer.Option(
        None,
        "--fit-durations",
        metavar="FILE",
        help="also learn per-action duration models from this input (ground truth), write here",
    ),
    robust: bool = typer.Option(
        False,
        "--robust",
        help="viterbi: for weak recognizers: goal prior (soft), calibrated background and "
        "penalties as chosen on IKEA ASM's C3D predictions; the options above override",
    ),
    overwrite: bool = overwrite_option(),
) -> None:
    """Build FOON plans from per-frame or per-run action scores (see foonkit.decode)."""
    from ..check.load import load_tracks
    from ..decode.build import build_plans
    from ..decode.durations import fit_durations as fit_duration_model
    from ..decode.durations import read_durations
    from ..decode.viterbi import announce_compilation
    from ..domains import load_domain
    from ..errors import InputError
    from ..io.atomic import write_text_atomic
    from ..io.plan_json import plan_file_name, write_plan_json

    if beam is not None and not beam > 0:
        raise InputError(f"--beam must be positive, found {beam}")
    source = input
    if input.is_dir():
        source = input / "annotations.json"
        if not source.is_file():
            raise InputError(
                "a recording folder without annotations.json: run 'foonkit recognize' on it and "
                "build from the detections it writes",
                where=str(input),
            )
        typer.echo(f"note: building from {source} (the recording's ground truth)", err=True)
    tracks = load_tracks(source, warn=lambda text: typer.echo(text, err=True))
    if not tracks:
        raise InputError("empty detections: the input holds no recordings", where=str(source))
    many = len(tracks) > 1
    if many and out.suffix.lower() == ".json":
        raise InputError(
            f"the input holds {len(tracks)} videos: -o must name a folder, not a .json file",
            where=str(source),
        )
    if not many and out.suffix.lower() != ".json":
        raise InputError(f"expected -o to name a .json file, found {out.name!r}", where=str(out))
    check_out(out, overwrite, folder=many)
    if fit_durations is not None:
        check_out(fit_durations, overwrite)
    base = DecodeParams.robust() if robust else DecodeParams()
    chosen = {
        "switch_penalty": switch_penalty,
        "irregular_penalty": irregular_penalty,
        "beam": beam,
        "goal": goal.value if goal is not None else None,
        "goal_weight": goal_weight,
        "background_weight": background_weight,
        "hide_rate": hide_rate,
        "split_frames": split_frames,
        "durations": None if durations is None else read_durations(durations),
    }
    params = replace(base, **{k: v for k, v in chosen.items() if v is not None})
    mode = decode.value if decode is not None else None
    announce_compilation(lambda text: typer.echo(f"note: {text}", err=True))
    with progress_bar("building plans", total=len(tracks), show=many) as bar:
        results = build_plans(
            tracks,
            load_domain(domain) if domain else None,
            decode_mode=mode,
            params=params,
            min_frames=min_frames,
            where=str(source),
            on_built=bar if many else None,
        )
    if many:
        from ..io.atomic import staged_directory

        targets: dict[Path, str] = {}
        for video, _ in results:
            name = plan_file_name(video)
            if name in targets:
                raise InputError(
                    f"videos {targets[name]!r} and {video!r} would both be written to {name}",
                    where=str(source),
                )
            targets[name] = video
        with staged_directory(out, overwrite=True) as stage:
            for video, res in results:
                target = stage / plan_file_name(video)
                target.parent.mkdir(parents=True, exist_ok=True)
                write_plan_json(res.plan, target)
        typer.echo(f"wrote {len(results)} plans to {out}/")
    else:
        video, res = results[0]
        write_plan_json(res.plan, out, replace=overwrite)
        typer.echo(f"wrote {out}: {len(res.plan.units)} units ({res.decode})")
    if fit_durations is not None:
        fitted = fit_duration_model(tracks.values())
        write_text_atomic(fit_durations, json.dumps(fitted.to_json(), indent=2) + "\n")
        typer.echo(f"wrote {fit_durations}: durations of {len(fitted.labels)} labels")
    for video, res in results:
        for note in res.notes:
            typer.echo(f"note: {video}: {note}", err=True)
    warned = sum(1 for _, r in results if r.warnings)
    if warned:
        typer.echo(f"{warned} plan(s) break their domain (see metadata.extra.warnings)", err=True)


EXAMPLES = examples(
    "foonkit build detections.json -o plan.json",
    "foonkit build examples/ikea/demo -o plan.json",
    "foonkit build gt_segments_test_derived.json -o plans/",
    "foonkit build p3d_pred.csv.gz --decode none -o naive/",
    "foonkit build weak_detections.json --robust -o plan.json",
)


def register(app: typer.Typer) -> set[str]:
    app.command("build", epilog=EXAMPLES)(build)
    return {"build"}
