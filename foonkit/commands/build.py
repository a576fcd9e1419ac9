"""``foonkit build``: detections (or IKEA ASM files) -> plan(s)."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import typer
from rich.progress import Progress

from ..decode import DECODERS, DecodeParams, build_plan
from ..domains import domain_for_video, load_domain
from ..errors import InputError, UnknownName
from ..io.plan_json import write_plan_json


def plan_file_name(video: str) -> Path:
    """``Lack_TV_Bench/0025_black...`` -> ``Lack_TV_Bench/0025_black....json`` (safe parts)."""
    parts = [p for p in video.replace("\\", "/").split("/") if p not in ("", ".", "..")]
    return Path(*parts).with_name(parts[-1] + ".json") if parts else Path("plan.json")


def build(
    input: Path = typer.Argument(
        ..., help="detections JSON, IKEA ASM segments JSON or predictions CSV(.gz)"
    ),
    out: Path = typer.Option(
        ..., "--out", "-o", help="plan file, or a folder when the input holds many videos"
    ),
    domain: str = typer.Option(
        None, "--domain", help="domain name or file (default: from the video name)"
    ),
    decode: str = typer.Option(
        None, "--decode", help="viterbi (default with scores) or none (the paper's method)"
    ),
    min_frames: int = typer.Option(
        None, "--min-frames", help="--decode none: drop runs shorter than this"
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
    goal: str = typer.Option(
        None,
        "--goal",
        help="viterbi: prior that the demonstration ends in the domain's goal: off, soft, hard "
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
        help="viterbi: cut runs longer than this many frames into pieces [default: none]",
    ),
    durations: Path = typer.Option(
        None, "--durations", help="viterbi: per-action duration model (see --fit-durations)"
    ),
    fit_durations: Path = typer.Option(
        None,
        "--fit-durations",
        help="also learn per-action duration models from this input (ground truth), write here",
    ),
    robust: bool = typer.Option(
        False,
        "--robust",
        help="viterbi: for weak recognizers: goal prior (soft), calibrated background and "
        "penalties as chosen on IKEA ASM's C3D predictions; the options above override",
    ),
) -> None:
    """Build FOON plans from per-frame or per-run action scores (see foonkit.decode)."""
    from ..decode.durations import fit_durations as fit_duration_model
    from ..decode.durations import read_durations
    from ..io.atomic import write_text_atomic
    from ..io.detections import read_any

    if decode is not None and decode not in DECODERS:
        raise UnknownName("decoder", decode, DECODERS)
    if beam is not None and not beam > 0:
        raise InputError(f"--beam must be positive, found {beam}")
    if min_frames is not None and min_frames < 1:
        raise InputError(f"--min-frames must be at least 1, found {min_frames}")
    tracks = read_any(input)
    if not tracks:
        raise InputError("empty detections: the input holds no recordings", where=str(input))
    base = DecodeParams.robust() if robust else DecodeParams()
    chosen = {
        "switch_penalty": switch_penalty,
        "irregular_penalty": irregular_penalty,
        "beam": beam,
        "goal": goal,
        "goal_weight": goal_weight,
        "background_weight": background_weight,
        "hide_rate": hide_rate,
        "split_frames": split_frames,
        "durations": None if durations is None else read_durations(durations),
    }
    params = replace(base, **{k: v for k, v in chosen.items() if v is not None})
    fixed = load_domain(domain) if domain else None

    def domain_of(video: str, named: str | None = None):
        """--domain, else the domain the detections name, else one inferred from the video."""
        if fixed is not None:
            return fixed
        name = named or domain_for_video(video)
        if name is None:
            raise InputError(
                f"cannot infer the domain from the video name {video!r} and the detections name "
                "none; pass --domain NAME|PATH",
                where=str(input),
            )
        return load_domain(name)

    many = len(tracks) > 1
    if many and out.suffix.lower() == ".json":
        raise InputError(
            f"the input holds {len(tracks)} videos: -o must name a folder, not a .json file",
            where=str(input),
        )
    # build everything first: a failure leaves no partial output behind
    results = []
    with Progress(transient=True, disable=not many) as progress:
        task = progress.add_task("building plans", total=len(tracks))
        for video, track in tracks.items():
            res = build_plan(
                track,
                domain_of(video, track.domain),
                decode_mode=decode,
                params=params,
                min_frames=min_frames,
            )
            results.append((video, res))
            progress.advance(task)
    fitted = None if fit_durations is None else fit_duration_model(tracks.values())
    if many:
        out.mkdir(parents=True, exist_ok=True)
        for video, res in results:
            target = out / plan_file_name(video)
            target.parent.mkdir(parents=True, exist_ok=True)
            write_plan_json(res.plan, target)
        typer.echo(f"wrote {len(results)} plans to {out}/")
    else:
        video, res = results[0]
        write_plan_json(res.plan, out)
        typer.echo(f"wrote {out}: {len(res.plan.units)} units ({res.decode})")
    if fitted is not None:
        write_text_atomic(fit_durations, json.dumps(fitted.to_json(), indent=2) + "\n")
        typer.echo(f"wrote {fit_durations}: durations of {len(fitted.labels)} labels")
    warned = sum(1 for _, r in results if r.warnings)
    if warned:
        typer.echo(f"{warned} plan(s) break their domain (see metadata.extra.warnings)", err=True)


def register(app: typer.Typer) -> set[str]:
    app.command("build")(build)
    return {"build"}
