"""What a program should achieve: every part at an assembled pose relative to the anchor.

Executors report, per part, the error of its final pose against the furniture's assembled
pose (``parts.json``), both relative to the anchor (the table top); a run succeeds when every
part is within :data:`POSITION_TOLERANCE` and :data:`ROTATION_TOLERANCE`.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
from scipy.optimize import linear_sum_assignment

from ..geometry import matrix_to_pose, pose_error, pose_to_matrix, relative_pose
from ..io.atomic import write_text_atomic
from ..io.furniture import Furniture
from ..schema.common import Pose
from ..schema.trace import PartResult, Trace
from .seat import self_turns

POSITION_TOLERANCE = 0.01  # metres
ROTATION_TOLERANCE = math.radians(5.0)
#: the file beside a trace that holds where every part ended
FINAL_STATE = "final_state.json"


def assembly_results(
    T_world: dict[str, np.ndarray], furniture: Furniture, anchor: str
) -> list[PartResult]:
    """Per part other than the anchor: its pose relative to the anchor against the assembled
    one. ``T_world`` maps part ids to final world poses.

    Identical parts (the same part model: four legs) are interchangeable: each is compared
    with the assembled pose of the one it was matched to (the matching with the least total
    position error), and turns about its connection axis that map the part onto itself (a
    square leg turned a quarter) do not count as rotation error."""
    if anchor not in T_world:
        return []
    T_anchor_world = T_world[anchor]
    T_top_anchor = furniture.part(anchor).T_top_part
    groups: dict[str, list] = {}
    for part in furniture.parts:
        if part.id != anchor and part.id in T_world:
            groups.setdefault(part.model.name, []).append(part)
    out = []
    for parts in groups.values():
        finals = [relative_pose(T_anchor_world, T_world[p.id]) for p in parts]
        slots = [relative_pose(T_top_anchor, p.T_top_part) for p in parts]
        turns = self_turns(parts[0].model)
        errors = [[_error(T, S, turns) for S in slots] for T in finals]
        cost = np.array([[position for position, _ in row] for row in errors])
        rows, cols = linear_sum_assignment(cost)
        for r, c in zip(rows, cols, strict=True):
            position, rotation = errors[r][c]
            out.append(
                PartResult(
                    part=parts[r].id,
                    matched=parts[c].id,
                    position_error=round(position, 6),
                    rotation_error=round(rotation, 6),
                    ok=position <= POSITION_TOLERANCE and rotation <= ROTATION_TOLERANCE,
                )
            )
    return sorted(out, key=lambda r: [p.id for p in furniture.parts].index(r.part))


def _error(T: np.ndarray, T_slot: np.ndarray, turns: list[np.ndarray]) -> tuple[float, float]:
    """(position, rotation) error of ``T`` against ``T_slot`` turned by its best self-turn."""
    return min((pose_error(T, T_slot @ turn) for turn in turns), key=lambda e: (e[1], e[0]))


def final_state_json(T_world: dict[str, np.ndarray]) -> str:
    """``final_state.json``: the world pose of every part, sorted by id."""
    poses = {k: matrix_to_pose(T, "world", 6).model_dump(mode="json") for k, T in T_world.items()}
    doc = {"kind": "final_state", "frame": "world", "parts": dict(sorted(poses.items()))}
    return json.dumps(doc, indent=2, sort_keys=True) + "\n"


def write_final_state(T_world: dict[str, np.ndarray], path: str | Path) -> None:
    write_text_atomic(path, final_state_json(T_world))


def write_execution(trace: Trace, final_state: dict[str, Pose], trace_path: str | Path) -> None:
    """Write an execution's results: ``final_state.json`` beside ``trace_path`` (the parts'
    world poses the executor reported), then the trace, which names it."""
    trace_path = Path(trace_path)
    write_final_state(
        {k: pose_to_matrix(p) for k, p in final_state.items()}, trace_path.parent / FINAL_STATE
    )
    trace.final_state = FINAL_STATE
    data = trace.model_dump(mode="json", exclude_none=True)
    write_text_atomic(trace_path, json.dumps(data, indent=2, sort_keys=True) + "\n")


def read_final_state(path: str | Path) -> dict[str, np.ndarray]:
    """Part id -> ``T_world_part`` from a ``final_state.json``."""
    data = json.loads(Path(path).read_text(encoding="utf-8"))
    return {k: pose_to_matrix(Pose.model_validate(v)) for k, v in data["parts"].items()}
