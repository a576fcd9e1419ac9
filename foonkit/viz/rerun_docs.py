"""Rerun recordings of foonkit's documents, on shared timelines.

* a recording (``frame`` timeline): the camera (pinhole and pose), RGB, depth and the part
  masks, with the part classes as an annotation context;
* detections (``frame``): the predicted part masks, the top action per frame as text and its
  score as a plot, and predicted part poses as axes in the camera;
* a plan: its graph (``foonkit.viz.rerun_plan``);
* a program (``step``): each unit's primitives as text, target poses as axes in the world;
* a trace (``step``): each unit's status and per-primitive figures;
* a motion record (``time``, seconds): the robot, the parts and the unit events
  (``foonkit.viz.rerun_motion``).

Recordings and detections can also go on the ``time`` timeline (``timeline="time"``, seconds
from the frame rate), the one timeline of the main job's recording.

``write_view`` puts any mix of these in one ``.rrd`` file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InputError
from ..geometry import pose_to_matrix
from ..masks import decode
from ..schema.detections import Detections
from ..schema.motion import Motion
from ..schema.plan import Plan
from ..schema.program import Program
from ..schema.trace import Trace
from .rerun_common import CLASS_IDS, PART_COLOURS, STATUS_COLOURS, import_rerun, recording_stream
from .rerun_motion import MOTION_FILE, TIMELINE, log_motion
from .rerun_plan import log_plan, unit_text

#: Documents ``foonkit view`` shows.
VIEWABLE = (Plan, Detections, Program, Trace, Motion)


def _transform(rr, T: np.ndarray):
    return rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3])


def _axes(rr, length: float = 0.08):
    vectors = np.eye(3) * length
    return rr.Arrows3D(vectors=vectors, colors=[(230, 40, 40), (40, 200, 40), (40, 90, 230)])


def log_classes(rec, entity: str) -> None:
    rr = import_rerun()
    rec.log(
        entity,
        rr.AnnotationContext([(i, name, colour) for i, (name, colour) in PART_COLOURS.items()]),
        static=True,
    )


def set_frame_time(
    rec, index: int, timeline: str = "frame", fps: float | None = None, offset: float = 0.0
) -> None:
    """Put frame ``index`` on ``timeline``: the ``frame`` sequence, or any other name for
    seconds (``offset + index / fps``; the main job's one ``time`` timeline)."""
    if timeline == "frame":
        rec.set_time("frame", sequence=index)
        return
    if fps is None:
        raise InputError(
            f"cannot put frames on the {timeline!r} timeline: the frame rate is unknown"
        )
    rec.set_time(timeline, duration=offset + index / fps)


def log_recording(
    rec,
    folder: Path,
    entity: str = "demo",
    every: int = 1,
    *,
    timeline: str = "frame",
    offset: float = 0.0,
) -> int:
    """Log a recording folder's frames; returns how many were logged. ``timeline``: the
    ``frame`` sequence, or seconds (``offset + frame / fps``) on a timeline of that name."""
    from ..io.recording import Recording

    rr = import_rerun()
    recording = Recording(folder)
    cam = recording.camera
    log_classes(rec, entity)
    if cam.T_world_camera is not None:
        rec.log(f"{entity}/camera", _transform(rr, cam.T_world_camera), static=True)
    rec.log(
        f"{entity}/camera/image",
        rr.Pinhole(image_from_camera=cam.K, width=cam.width, height=cam.height),
        static=True,
    )
    logged = 0
    for i in range(0, len(recording), every):
        set_frame_time(rec, i, timeline, recording.fps, offset)
        rec.log(f"{entity}/camera/image/rgb", rr.Image(recording.rgb(i)))
        if recording.has_depth:
            rec.log(f"{entity}/camera/image/depth", rr.DepthImage(recording.depth(i), meter=1.0))
        if recording.has_masks:
            rec.log(f"{entity}/camera/image/truth", rr.SegmentationImage(recording.mask(i)))
        logged += 1
    return logged


def log_detections(
    rec,
    doc: Detections,
    entity: str = "demo",
    where: str = "",
    *,
    timeline: str = "frame",
    offset: float = 0.0,
    fps: float | None = None,
) -> int:
    """Log frame-form detections: masks, the top action, part poses; returns frames logged.
    ``timeline`` as for :func:`log_recording`; ``fps`` defaults to the file's."""
    rr = import_rerun()
    fps = fps or doc.fps
    log_classes(rec, entity)
    frames = doc.frames or []
    for frame in frames:
        set_frame_time(rec, frame.index, timeline, fps, offset)
        if frame.actions:
            best = max(frame.actions, key=lambda a: a.score)
            rec.log(f"{entity}/action", rr.TextLog(f"{best.label} ({best.score:.2f})"))
            rec.log(f"{entity}/action_score", rr.Scalars(best.score))
        segmentation = None
        for k, obj in enumerate(frame.objects):
            if obj.mask is not None:
                mask = decode(obj.mask, f"{where}:/frames/{frame.index}/objects/{k}/mask")
                if segmentation is None:
                    segmentation = np.zeros(mask.shape, dtype=np.uint8)
                segmentation[mask] = CLASS_IDS.get(obj.label, 0)
            if obj.pose is not None:
                name = obj.label if obj.instance is None else f"{obj.label}_{obj.instance}"
                path = f"{entity}/camera/parts/{name}"
                rec.log(path, _transform(rr, pose_to_matrix(obj.pose)))
                rec.log(path, _axes(rr, 0.05))
        if segmentation is not None:
            rec.log(f"{entity}/camera/image/predicted", rr.SegmentationImage(segmentation))
    return len(frames)


def _set_unit_time(rec, step: int, unit_id: str, times: dict[str, float] | None) -> None:
    """Put unit ``step`` on the ``step`` sequence, or, given ``times`` (unit id -> seconds),
    at its time on the ``time`` timeline (units without a time stay on ``step``)."""
    if times is not None and unit_id in times:
        rec.set_time(TIMELINE, duration=times[unit_id])
    else:
        rec.set_time("step", sequence=step)


def log_program(
    rec, program: Program, entity: str = "program", times: dict[str, float] | None = None
) -> None:
    """Each unit's primitives as text and its world targets as axes, on the ``step`` sequence
    or, with ``times`` (unit id -> seconds), when the unit started on the ``time`` timeline."""
    rr = import_rerun()
    for step, unit in enumerate(program.units):
        _set_unit_time(rec, step, unit.unit, times)
        kinds = ", ".join(p.kind + (f" {p.part}" if p.part else "") for p in unit.primitives)
        rec.log(f"{entity}/units", rr.TextLog(f"{unit.unit} {unit.action}: {kinds}"))
        for k, prim in enumerate(unit.primitives):
            if prim.target is not None and prim.target.frame == "world":
                path = f"{entity}/targets/{unit.unit}_{k}"
                rec.log(path, _transform(rr, pose_to_matrix(prim.target)))
                rec.log(path, _axes(rr, 0.04))


def log_trace(
    rec, trace: Trace, entity: str = "trace", times: dict[str, float] | None = None
) -> None:
    """Each unit's status and per-primitive figures, on the ``step`` sequence or, with
    ``times`` (unit id -> seconds), when the unit ended on the ``time`` timeline."""
    rr = import_rerun()
    for step, unit in enumerate(trace.units):
        _set_unit_time(rec, step, unit.unit, times)
        colour = STATUS_COLOURS.get(unit.status, (0, 0, 0))
        message = f" ({unit.message})" if unit.message else ""
        rec.log(
            f"{entity}/units",
            rr.TextLog(f"{unit.unit} {unit.action}: {unit.status}{message}", color=colour),
        )
        for prim in unit.primitives:
            for name in ("planning_time", "path_length", "duration", "tracking_error"):
                value = getattr(prim, name)
                if value is not None:
                    rec.log(f"{entity}/{name}", rr.Scalars(value))


def write_view(
    paths: list[Path], out: Path | None, every: int = 1, allow_outside: bool = False
) -> list[str]:
    """Log every document (or recording folder, or motion record folder) in ``paths`` to one
    recording saved to ``out`` (None: a viewer is spawned); returns a line per input saying
    what was logged. Recordings and detections are on the ``frame`` timeline, programs, traces
    and plan units on ``step``, a motion record on ``time`` (simulated seconds); given with one
    plan, the plan's graph highlights the unit being executed. ``allow_outside``: a motion
    record may name files outside its folder."""
    from ..check.load import load_document

    rr = import_rerun()
    documents = []
    for path in paths:
        if path.is_dir():
            documents.append((path, "motion" if (path / MOTION_FILE).is_file() else None))
        else:
            documents.append((path, load_document(path)))
    for path, doc in documents:
        if not (doc is None or doc == "motion" or isinstance(doc, VIEWABLE)):
            raise InputError(
                "expected a plan, detections, program, trace or motion record, or a recording "
                f"folder, found a {type(doc).__name__.lower()}",
                where=str(path),
            )
    motions = sum(doc == "motion" or isinstance(doc, Motion) for _, doc in documents)
    plans = [doc for _, doc in documents if isinstance(doc, Plan)]
    highlight = plans[0] if motions and len(plans) == 1 else None
    rec = recording_stream("foonkit", "view", out)
    if out is None:
        try:
            rec.spawn()
        except Exception as exc:  # no viewer binary, or no display
            raise InputError(
                f"cannot start the rerun viewer here ({type(exc).__name__}); "
                "pass -o FILE.rrd and open it where a viewer runs"
            ) from None
    said = []
    for path, doc in documents:
        rec.reset_time()  # each document starts its own timelines
        if doc is None:
            said.append(f"{path}: {log_recording(rec, path, every=every)} frames")
        elif doc == "motion" or isinstance(doc, Motion):
            motion = log_motion(rec, path, plan=highlight, allow_outside=allow_outside)
            said.append(
                f"{path}: motion of {len(motion.samples)} samples, {motion.duration:.1f} s "
                f"simulated, {len(motion.units)} units"
            )
        elif isinstance(doc, Plan):
            log_plan(rec, doc, timeline=TIMELINE if doc is highlight else None)
            for step, unit in enumerate(doc.units):
                rec.set_time("step", sequence=step)
                rec.log("plan/units", rr.TextLog(unit_text(doc, unit)))
            said.append(f"{path}: plan of {len(doc.units)} units")
        elif isinstance(doc, Detections):
            said.append(f"{path}: {log_detections(rec, doc, where=str(path))} detection frames")
        elif isinstance(doc, Program):
            log_program(rec, doc)
            said.append(f"{path}: program of {len(doc.units)} units")
        elif isinstance(doc, Trace):
            log_trace(rec, doc)
            said.append(f"{path}: trace of {len(doc.units)} units")
    rec.flush()
    if out is not None:
        rec.disconnect()  # the file is complete (with its footer) before it is renamed
    return said
