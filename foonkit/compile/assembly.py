"""What a program should achieve: every part at its assembled pose relative to the anchor.

Executors report, per part, the error of its final pose against the furniture's assembled
pose (``parts.json``), both relative to the anchor (the table top); a run succeeds when every
part is within :data:`POSITION_TOLERANCE` and :data:`ROTATION_TOLERANCE`.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..geometry import matrix_to_pose, pose_error, pose_to_matrix, relative_pose
from ..io.atomic import write_text_atomic
from ..io.furniture import Furniture
from ..schema.common import Pose
from ..schema.trace import PartResult

POSITION_TOLERANCE = 0.01  # metres
ROTATION_TOLERANCE = math.radians(5.0)


def assembly_results(
    T_world: dict[str, np.ndarray], furniture: Furniture, anchor: str
) -> list[PartResult]:
    """Per part other than the anchor: its pose relative to the anchor against the assembled
    one. ``T_world`` maps part ids to final world poses."""
    if anchor not in T_world:
        return []
    T_anchor_world = T_world[anchor]
    out = []
    for part in furniture.parts:
        if part.id == anchor or part.id not in T_world:
            continue
        T_anchor_part = relative_pose(T_anchor_world, T_world[part.id])
        T_anchor_assembled = relative_pose(furniture.part(anchor).T_top_part, part.T_top_part)
        position, rotation = pose_error(T_anchor_part, T_anchor_assembled)
        out.append(
            PartResult(
                part=part.id,
                position_error=round(position, 6),
                rotation_error=round(rotation, 6),
                ok=position <= POSITION_TOLERANCE and rotation <= ROTATION_TOLERANCE,
            )
        )
    return out


def final_state_json(T_world: dict[str, np.ndarray]) -> str:
    """``final_state.json``: the world pose of every part, sorted by id."""
    poses = {k: matrix_to_pose(T, "world", 6).model_dump(mode="json") for k, T in T_world.items()}
    doc = {"kind": "final_state", "frame": "world", "parts": dict(sorted(poses.items()))}
    return json.dumps(doc, indent=2, sort_keys=True) + "\n"


def write_final_state(T_world: dict[str, np.ndarray], path: str | Path) -> None:
    write_text_atomic(path, final_state_json(T_world))


def read_final_state(path: str | Path) -> dict[str, np.ndarray]:
    """Part id -> ``T_world_part`` from a ``final_state.json``."""
    data = json.loads(Path(path).read_text(encoding="utf-8"))
    return {k: pose_to_matrix(Pose.model_validate(v)) for k, v in data["parts"].items()}
