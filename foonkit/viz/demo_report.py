"""The main job's ``report.html``: the stage table, frames of the demonstration with what was
recognised drawn on them, the plan picture, the robot from the setup camera at the end of every
unit, the per-part results and links to every intermediate file. One self-contained page."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..geometry import pose_to_matrix
from ..io.recording import Recording
from ..masks import decode
from ..schema.detections import Detections
from ..schema.plan import Plan
from ..schema.trace import Trace
from .overlay import draw_axes, tint_masks
from .report import Section, Stage, report_html
from .rerun_common import CLASS_IDS
from .rerun_motion import MOTION_FILE, load_motion
from .svg import plan_svg

#: how many frames of the demonstration the report shows
FRAMES_SHOWN = 4
#: the label of frames where nothing is done
NO_ACTION = "NA"
FRAME_WIDTH = 320
SNAPSHOT_WIDTH = 300


def recognised_frame(recording: Recording, detections: Detections, index: int) -> np.ndarray:
    """Frame ``index`` with its predicted part masks tinted by class and its estimated part
    poses drawn as axes."""
    frame = next((f for f in detections.frames or [] if f.index == index), None)
    rgb = recording.rgb(index)
    if frame is None:
        return rgb
    class_mask = np.zeros(rgb.shape[:2], dtype=np.uint8)
    poses = []
    for k, obj in enumerate(frame.objects):
        if obj.mask is not None:
            class_mask[decode(obj.mask, f"frames/{index}/objects/{k}/mask")] = CLASS_IDS.get(
                obj.label, 0
            )
        if obj.pose is not None:
            name = obj.label if obj.instance is None else f"{obj.label} {obj.instance}"
            poses.append((name, pose_to_matrix(obj.pose)))
    return draw_axes(tint_masks(rgb, class_mask), recording.camera, poses)


def _frame_caption(detections: Detections, truth: Detections | None, index: int) -> str:
    def top(doc: Detections | None) -> str | None:
        frame = next((f for f in (doc.frames if doc else None) or [] if f.index == index), None)
        if frame is None or not frame.actions:
            return None
        best = max(frame.actions, key=lambda a: a.score)
        return f"{best.label} ({best.score:.2f})" if doc is detections else best.label

    caption = f"frame {index}: recognised {top(detections) or 'nothing'}"
    said = top(truth)
    return caption + (f"; truly {said}" if said else "")


def shown_frames(detections: Detections, count: int, shown: int = FRAMES_SHOWN) -> list[int]:
    """Frames spread over the recognised actions (NA, "no action", only when none was
    recognised), away from the first and last ones."""
    acting = [
        f.index
        for f in detections.frames or []
        if f.actions and max(f.actions, key=lambda a: a.score).label != NO_ACTION
    ]
    pool = acting if len(acting) >= shown else list(range(count))
    picks = np.linspace(0.1, 0.9, shown) * (len(pool) - 1)
    return sorted({pool[int(round(x))] for x in picks})


def demo_report_html(
    *,
    title: str,
    summary: str,
    stages: list[Stage],
    recording: Path,
    detections: Detections,
    truth: Detections | None,
    plan: Plan,
    diff_text: str | None,
    trace: Trace | None,
    motion: Path | None,
    files: list[tuple[str, str]],
) -> str:
    """The page's text. ``motion``: the executor's motion record folder (its snapshots)."""
    sections = []
    video = Recording(recording)
    seen = Section("The demonstration, as foonkit saw it").text(
        "Predicted part masks tinted by class; estimated part poses as axes "
        "(x red, y green, z blue)."
    )
    for index in shown_frames(detections, len(video)):
        seen.image(
            recognised_frame(video, detections, index),
            _frame_caption(detections, truth, index),
            FRAME_WIDTH,
        )
    sections.append(seen)

    drawn = Section("The plan").svg(plan_svg(plan))
    if diff_text:
        drawn.text("Against the true plan: " + diff_text.strip().splitlines()[0])
    sections.append(drawn)

    if motion is not None and (motion / MOTION_FILE).is_file():
        sections.append(_robot_section(motion))
    if trace is not None and trace.parts:
        rows = [
            [
                p.part,
                p.matched or "-",
                1000 * p.position_error,
                float(np.degrees(p.rotation_error)),
                "yes" if p.ok else "no",
            ]
            for p in trace.parts
        ]
        sections.append(
            Section("Where the parts ended").table(
                ["part", "compared with", "position error mm", "rotation error deg", "in place"],
                rows,
            )
        )
    sections.append(Section("Files").files(files))
    return report_html(title, summary, stages, sections)


def _robot_section(motion: Path) -> Section:
    """The setup camera's snapshots: at the start and at the end of every unit."""
    from PIL import Image

    record = load_motion(motion)
    section = Section("The robot, from the setup camera")
    shots = [("before the first unit", record.start_snapshot)]
    for unit in record.units:
        name = f"{unit.unit} {unit.action}" + (f" {unit.part}" if unit.part else "")
        shots.append((f"after {name}: {unit.status}", unit.snapshot))
    for caption, name in shots:
        if name and (motion / name).is_file():
            with Image.open(motion / name) as image:
                pixels = np.asarray(image.convert("RGB"))
            section.image(pixels, caption, SNAPSHOT_WIDTH)
    return section
