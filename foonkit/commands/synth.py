"""``foonkit synth``: render synthetic IKEA demonstrations with exact ground truth."""

from __future__ import annotations

import re
from pathlib import Path

import typer

from ..errors import InputError
from ._common import check_out, examples, overwrite_option
from ._progress import progress_bar


def parse_size(text: str) -> tuple[int, int]:
    """``"320x240"`` -> (320, 240); sides in [8, ``MAX_SYNTH_SIDE``]."""
    from ..io.limits import MAX_SYNTH_SIDE

    m = re.fullmatch(r"\s*(\d{1,6})\s*[xX]\s*(\d{1,6})\s*", text or "")
    if not m or not all(8 <= int(v) <= MAX_SYNTH_SIDE for v in m.groups()):
        raise InputError(
            f"expected --size WIDTHxHEIGHT with both in [8, {MAX_SYNTH_SIDE}] (e.g. 320x240), "
            f"found {text[:40]!r}"
        )
    return int(m.group(1)), int(m.group(2))


def synth(
    out: Path = typer.Option(
        ..., "--out", "-o", help="Output folder (a recording, or a dataset with --count)."
    ),
    furniture: str = typer.Option(
        "side_table", "--furniture", "-f", help="Bundled furniture: side_table or coffee_table."
    ),
    scene: Path = typer.Option(
        None, "--scene", help="Scene file (default: the furniture's bundled scene)."
    ),
    seed: int = typer.Option(0, "--seed", help="Random seed; the same seed gives the same files."),
    size: str = typer.Option("320x240", "--size", help="Image size WIDTHxHEIGHT."),
    fps: float = typer.Option(15.0, "--fps", help="Frames per second."),
    count: int = typer.Option(None, "--count", help="Write a dataset of this many recordings."),
    duration_scale: float = typer.Option(
        1.0, "--duration-scale", help="Scale every action's duration."
    ),
    min_action_frames: int = typer.Option(
        10, "--min-action-frames", help="Fewest frames of a labelled action (at low fps)."
    ),
    allow_outside_files: bool = typer.Option(
        False,
        "--allow-outside-files",
        help="Let the scene and furniture files name files outside their folders (absolute "
        "paths, '..', links out); by default only files inside them are read.",
    ),
    overwrite: bool = overwrite_option(),
) -> None:
    """Render a scripted IKEA assembly (RGB, depth, masks, annotations, true plan)."""
    from ..io.limits import MAX_SYNTH_COUNT
    from ..synth.generate import (
        check_synth_options,
        default_scene_path,
        load_scene,
        synthesize,
        synthesize_dataset,
    )

    width_height = parse_size(size)
    check_synth_options(width_height, fps, duration_scale, min_action_frames)
    if count is not None and not 1 <= count <= MAX_SYNTH_COUNT:
        raise InputError(f"expected --count in [1, {MAX_SYNTH_COUNT}], found {count}")
    check_out(out, overwrite, folder=True)
    scene_path = scene if scene is not None else default_scene_path(furniture)
    load_scene(scene_path, allow_outside_files)  # a bad scene fails before any work
    with progress_bar(f"rendering {out}") as bar:
        if count is None:
            summary = synthesize(
                out,
                furniture,
                scene_path,
                seed,
                width_height,
                fps,
                duration_scale,
                overwrite,
                on_frame=bar,
                min_action_frames=min_action_frames,
                allow_outside=allow_outside_files,
            )
            message = (
                f"wrote {out}: {summary['frames']} frames at {width_height[0]}x{width_height[1]}, "
                f"{summary['seconds']:.1f} s "
                f"({summary['frames'] / summary['seconds']:.1f} frames/s), "
                f"leg order {', '.join(summary['leg_order'])}"
            )
        else:
            bar.describe(f"rendering {count} recordings")
            summary = synthesize_dataset(
                out,
                count,
                furniture,
                scene_path,
                seed,
                width_height,
                fps,
                duration_scale,
                overwrite,
                on_recording=lambda i, n, s: bar(i, n),
                min_action_frames=min_action_frames,
                allow_outside=allow_outside_files,
            )
            splits = summary["splits"]
            message = (
                f"wrote {out}: {count} recordings, {summary['frames']} frames; splits.json "
                f"train {splits['train']}, val {splits['val']}, test {splits['test']}"
            )
    typer.echo(message)


EXAMPLES = examples(
    "foonkit synth -o rec --seed 3",
    "foonkit synth -f coffee_table --size 160x120 --fps 8 -o rec",
    "foonkit synth --count 40 --seed 100 -o dataset",
)


def register(app: typer.Typer) -> set[str]:
    app.command("synth", epilog=EXAMPLES)(synth)
    return {"synth"}
