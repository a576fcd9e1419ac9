"""``foonkit build``: detections (or IKEA ASM files) -> plan(s)."""

from __future__ import annotations

from pathlib import Path

import typer

from ..decode import DECODERS, DecodeParams, build_plans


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
        DecodeParams.switch_penalty, "--switch-penalty", help="viterbi: nats per segment boundary"
    ),
    irregular_penalty: float = typer.Option(
        DecodeParams.irregular_penalty,
        "--irregular-penalty",
        help="viterbi: nats per irregular step",
    ),
    beam: float = typer.Option(
        None, "--beam", help="viterbi: prune states this many nats behind the best (default: exact)"
    ),
) -> None:
    """Build FOON plans from per-frame or per-run action scores (see foonkit.decode)."""
    from rich.progress import Progress

    from ..check import load_tracks
    from ..domains import load_domain
    from ..errors import InputError, UnknownName
    from ..io.plan_json import plan_file_name, write_plan_json

    if decode is not None and decode not in DECODERS:
        raise UnknownName("decoder", decode, DECODERS)
    if beam is not None and not beam > 0:
        raise InputError(f"--beam must be positive, found {beam}")
    if min_frames is not None and min_frames < 1:
        raise InputError(f"--min-frames must be at least 1, found {min_frames}")
    tracks = load_tracks(input)
    if not tracks:
        raise InputError("empty detections: the input holds no recordings", where=str(input))
    params = DecodeParams(
        switch_penalty=switch_penalty, irregular_penalty=irregular_penalty, beam=beam
    )
    many = len(tracks) > 1
    if many and out.suffix.lower() == ".json":
        raise InputError(
            f"the input holds {len(tracks)} videos: -o must name a folder, not a .json file",
            where=str(input),
        )
    with Progress(transient=True, disable=not many) as progress:
        task = progress.add_task("building plans", total=len(tracks))
        results = build_plans(
            tracks,
            load_domain(domain) if domain else None,
            decode_mode=decode,
            params=params,
            min_frames=min_frames,
            where=str(input),
            on_built=(lambda done, total: progress.update(task, completed=done)) if many else None,
        )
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
    warned = sum(1 for _, r in results if r.warnings)
    if warned:
        typer.echo(f"{warned} plan(s) break their domain (see metadata.extra.warnings)", err=True)


def register(app: typer.Typer) -> set[str]:
    app.command("build")(build)
    return {"build"}
