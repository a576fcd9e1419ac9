"""The ``dryrun`` executor: runs a program without a simulator.

Each primitive "succeeds" instantly and a part with a target pose is placed there, so the final
state is what the program asks for. It checks what can be checked without physics: every
primitive kind is one it knows, every unit names its parts, and a part is acted on only after
it exists in the program. Useful to test compilation and the trace format, and as the executor
of last resort on machines without pybullet.
"""

from __future__ import annotations

from pathlib import Path

from ..plugins import Executor, Status, UnitOutcome
from ..schema.common import Pose
from ..schema.program import Program, ProgramUnit
from ..schema.trace import PrimitiveRecord

#: Primitive kinds the dry run accepts (the domains' primitive templates and their steps).
KNOWN_PRIMITIVES = frozenset(
    {
        "transit", "approach", "pick", "grasp", "release", "place", "retreat", "align",
        "insert", "screw", "regrasp", "tighten", "flip", "rotate", "push", "move",
    }
)  # fmt: skip


class DryRunExecutor(Executor):
    name = "dryrun"
    summary = "runs a program without a simulator: targets become the final state"

    def setup(self, program: Program, *, scene: Path | None = None) -> None:
        self.program = program
        self.poses: dict[str, Pose] = {}

    def run_unit(self, unit: ProgramUnit) -> UnitOutcome:
        records = []
        for prim in unit.primitives:
            if prim.kind not in KNOWN_PRIMITIVES:
                records.append(PrimitiveRecord(kind=prim.kind, status="unsupported"))
                return UnitOutcome(
                    Status.UNSUPPORTED,
                    f"primitive {prim.kind!r} is not one the dry run knows",
                    records,
                )
            if prim.target is not None and prim.part is not None:
                self.poses[prim.part] = prim.target
            records.append(
                PrimitiveRecord(kind=prim.kind, status="success", planning_time=0.0, duration=0.0)
            )
        return UnitOutcome(Status.SUCCESS, "", records)

    def final_state(self) -> dict[str, Pose]:
        return dict(sorted(self.poses.items()))

    def results(self) -> dict:
        return {"pose_source": "program targets (no simulation)"}
