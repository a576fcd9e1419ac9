"""``foonkit build``: detections (or IKEA ASM files, or a recording's ground truth) -> plan(s)."""

from __future__ import annotations

from enum import Enum
from pathlib import Path

import typer

from ..decode.params import DecodeParams
from ..resources import shipped_domains
from ._common import check_out, examples, overwrite_option


class Decoder(str, Enum):
    viterbi = "viterbi"
    none = "none"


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
    overwrite: bool = overwrite_option(),
) -> None:
    """Build FOON plans from per-frame or per-run action scores (see foonkit.decode)."""
    from rich.console import Console
    from rich.progress import Progress

    from ..check.load import load_tracks
    from ..decode.build import build_plans
    from ..decode.viterbi import announce_compilation
    from ..domains import load_domain
    from ..errors import InputError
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
    params = DecodeParams(
        switch_penalty=switch_penalty, irregular_penalty=irregular_penalty, beam=beam
    )
    mode = decode.value if decode is not None else None
    announce_compilation(lambda text: typer.echo(f"note: {text}", err=True))
    console = Console(stderr=True)
    with Progress(console=console, transient=True, disable=not many) as progress:
        task = progress.add_task("building plans", total=len(tracks))
        results = build_plans(
            tracks,
            load_domain(domain) if domain else None,
            decode_mode=mode,
            params=params,
            min_frames=min_frames,
            where=str(source),
            on_built=(lambda done, total: progress.update(task, completed=done)) if many else None,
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
    warned = sum(1 for _, r in results if r.warnings)
    if warned:
        typer.echo(f"{warned} plan(s) break their domain (see metadata.extra.warnings)", err=True)


EXAMPLES = examples(
    "foonkit build detections.json -o plan.json",
    "foonkit build examples/ikea/demo -o plan.json",
    "foonkit build gt_segments_test_derived.json -o plans/",
    "foonkit build p3d_pred.csv.gz --decode none -o naive/",
)


def register(app: typer.Typer) -> set[str]:
    app.command("build", epilog=EXAMPLES)(build)
    return {"build"}
