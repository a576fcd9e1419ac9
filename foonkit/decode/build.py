"""Detections -> plan: the paper's naive build and the grammar-constrained decoder.

``build_plan(track, domain, decode="viterbi"|"none")`` turns one recording's evidence
(``Track``) into a FOON ``Plan`` whose units carry the domain's object states, each action node
its frame span and confidence. See ``naive`` (paper section 3.1), ``viterbi`` (the decoder and
its parameters) and ``assemble`` (instance tracking).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from ..domains import domain_for_video, load_domain, named_domain
from ..errors import InputError, UnknownName
from ..schema.domain import Domain
from ..schema.plan import Metadata, Plan
from ..schema.track import Track
from .assemble import Assembler, Step
from .compiled import compile_domain
from .evidence import decoder_runs
from .naive import naive_steps
from .params import DECODERS, DecodeParams
from .track import label_columns
from .viterbi import decode


@dataclass
class BuildResult:
    plan: Plan
    steps: list[Step]
    warnings: list[str]
    decode: str
    #: where assembled poses came from when not from their own step (see ``assemble``)
    notes: list[str] = field(default_factory=list)


def build_plan(
    track: Track,
    domain: Domain,
    *,
    decode_mode: str | None = None,
    params: DecodeParams = DecodeParams(),
    min_frames: int | None = None,
    recognizer: str | None = None,
) -> BuildResult:
    """Build one recording's plan. ``decode_mode`` None: viterbi when scores exist, else none."""
    if decode_mode is None:
        decode_mode = "viterbi" if track.has_scores else "none"
    if decode_mode not in DECODERS:
        raise UnknownName("decoder", decode_mode, DECODERS)
    if track.frame_count == 0:
        raise InputError("empty detections: no frames or segments", where=track.video)
    cd = compile_domain(domain)
    label_columns(track, cd)  # unknown labels fail here, naming the domain's labels
    initial = None
    if decode_mode == "viterbi":
        if not track.has_scores:
            raise InputError(
                "--decode viterbi needs class scores; this input has labels only "
                "(use --decode none)",
                where=track.video,
            )
        runs = decoder_runs(
            track, cd, params.background_weight, params.hide_rate, params.split_frames
        )
        decoded = decode(runs, cd, params)
        steps, initial, strict = decoded.steps, decoded.initial, True
    else:
        if min_frames is None:
            min_frames = domain.min_frames if track.has_scores else 1
        steps, strict = naive_steps(track, cd, min_frames), False
    asm = Assembler(cd, strict=strict, initial=initial, poses=track.objects, fps=track.fps)
    for step in steps:
        asm.add(step)
    extra = {"decode": decode_mode, "frames": track.frame_count}
    if decode_mode == "viterbi":
        extra["decode_params"] = params.record()
    else:
        extra["min_frames"] = min_frames
    if asm.warnings:
        extra["warnings"] = asm.warnings
    if asm.notes:
        extra["pose_notes"] = asm.notes
    metadata = Metadata(
        name=track.video,
        source=track.source,
        domain=domain.name,
        recognizer=recognizer,
        extra=extra,
    )
    return BuildResult(asm.plan(metadata), steps, asm.warnings, decode_mode, asm.notes)


def domain_of_track(track: Track, domain: Domain | None = None, where: str = "") -> Domain:
    """The domain to build ``track`` with: ``domain`` when given (the user's ``--domain``),
    else the shipped domain the detections name, else the one its video name implies (IKEA
    ASM furniture folders)."""
    if domain is not None:
        return domain
    if track.domain:
        return named_domain(track.domain, where or track.source or track.video)
    name = domain_for_video(track.video)
    if name is None:
        raise InputError(
            f"cannot infer the domain from the video name {track.video!r} and the detections "
            "name none; pass --domain NAME|PATH",
            where=where or track.source or track.video,
        )
    return load_domain(name)


def build_plans(
    tracks: dict[str, Track],
    domain: Domain | None = None,
    *,
    decode_mode: str | None = None,
    params: DecodeParams = DecodeParams(),
    min_frames: int | None = None,
    where: str = "",
    on_built: Callable[[int, int], None] | None = None,
) -> list[tuple[str, BuildResult]]:
    """Build every recording's plan, each with the domain ``domain_of_track`` gives it. All are
    built before anything is written, so a failure leaves no partial output behind."""
    if decode_mode is not None and decode_mode not in DECODERS:
        raise UnknownName("decoder", decode_mode, DECODERS)
    results = []
    for i, (video, track) in enumerate(tracks.items()):
        res = build_plan(
            track,
            domain_of_track(track, domain, where),
            decode_mode=decode_mode,
            params=params,
            min_frames=min_frames,
        )
        results.append((video, res))
        if on_built is not None:
            on_built(i + 1, len(tracks))
    return results
