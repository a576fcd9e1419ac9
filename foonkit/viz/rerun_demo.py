"""The main job's rerun recording (``demo.rrd``): every stage on the one ``time`` timeline.

From 0 s: the demonstration (RGB, depth, the true masks) with what was recognised on it (the
predicted masks, the top action, the estimated part poses as axes). Then, after a gap, the
robot's execution: the UR5e from its URDF, the parts, the setup camera's snapshots, the program's
targets when each unit starts and the trace's status when it ends, and the plan graph with the
unit being executed highlighted.
"""

from __future__ import annotations

from pathlib import Path

from ..schema.detections import Detections
from ..schema.plan import Plan
from ..schema.program import Program
from ..schema.trace import Trace
from .rerun_common import import_rerun, recording_stream
from .rerun_docs import log_detections, log_program, log_recording, log_trace
from .rerun_motion import TIMELINE, load_motion, log_motion, motion_file
from .rerun_plan import log_plan

#: seconds between the demonstration's last frame and the start of the execution
GAP_SECONDS = 1.0


def write_demo_rrd(
    path: Path,
    *,
    recording: Path,
    detections: Detections,
    plan: Plan,
    program: Program | None = None,
    trace: Trace | None = None,
    motion: Path | None = None,
) -> dict[str, float]:
    """Write the recording to ``path`` (a temporary path the caller renames into place).
    ``motion``: the executor's motion record folder, if it wrote one. Returns the times on
    the timeline: ``demonstration`` (seconds of video) and ``execution`` (where it starts)."""
    import_rerun()
    rec = recording_stream("foonkit", "demo", path)
    frames = log_recording(rec, recording, "demo", timeline=TIMELINE)
    fps = detections.fps or 30.0
    log_detections(rec, detections, "demo", timeline=TIMELINE, fps=fps)
    log_plan(rec, plan, timeline=TIMELINE)
    demonstration = frames / fps
    offset = demonstration + GAP_SECONDS
    starts: dict[str, float] | None = None
    ends: dict[str, float] | None = None
    if motion is not None:
        record = load_motion(motion_file(motion))
        log_motion(rec, motion, offset=offset, plan=plan)
        starts = {u.unit: offset + u.start for u in record.units if u.start is not None}
        ends = {u.unit: offset + u.end for u in record.units if u.end is not None}
    if program is not None:
        log_program(rec, program, times=starts)
    if trace is not None:
        log_trace(rec, trace, times=ends)
    rec.flush()
    rec.disconnect()  # the file is complete (with its footer) before it is renamed
    return {"demonstration": demonstration, "execution": offset}
