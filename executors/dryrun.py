"""The ``dryrun`` executor: runs a program without a simulator.

Parts start at their nominal scene poses (the centres of their placement ranges). Each
primitive "succeeds" instantly and moves its part to the primitive's world target, with what
is attached to it (``tighten`` and ``attach`` fix a part to its base); the final state is what
the program asks for. It checks what can be checked without physics: every primitive kind is
one it knows and every part it names is in the scene. Useful to test compilation and the
trace format, and as the executor of last resort on machines without pybullet.
"""

from __future__ import annotations

from pathlib import Path

from ..check.load import load_document
from ..compile.assembly import assembly_results
from ..compile.cell import NominalCell, nominal_placements
from ..errors import InputError
from ..geometry import matrix_to_pose, pose_to_matrix
from ..io.furniture import load_furniture
from ..plugins import Executor, Status, UnitOutcome
from ..schema.common import Pose
from ..schema.program import Program, ProgramUnit
from ..schema.trace import PrimitiveRecord

#: Primitive kinds the dry run accepts (what ``foonkit compile`` writes).
KNOWN_PRIMITIVES = frozenset(
    {
        "transit", "approach", "pick", "grasp", "release", "place", "retreat", "align",
        "insert", "screw", "regrasp", "tighten", "flip", "rotate", "push", "move", "attach",
    }
)  # fmt: skip
#: Primitives that fix their part to its base.
FIXING = frozenset({"tighten", "attach"})


class DryRunExecutor(Executor):
    name = "dryrun"
    summary = "runs a program without a simulator: targets become the final state"

    def setup(self, program: Program, *, scene: Path | None = None) -> None:
        self.program = program
        self.cell: NominalCell | None = None
        self._loose: dict[str, Pose] = {}  # part poses when there is no scene
        scene_path = scene or (Path(program.scene) if program.scene else None)
        if scene_path is None:
            return  # no scene: only the parts the program moves are tracked
        scene_doc = load_document(scene_path, "scene")
        furniture = load_furniture(Path(scene_path).parent / scene_doc.furniture.parts_file)
        in_scene = {p.id for p in scene_doc.parts}
        furniture.parts = [p for p in furniture.parts if p.id in in_scene]
        self.cell = NominalCell(furniture, nominal_placements(scene_doc))

    def run_unit(self, unit: ProgramUnit) -> UnitOutcome:
        records = []
        for index, prim in enumerate(unit.primitives):
            if prim.kind not in KNOWN_PRIMITIVES:
                records.append(PrimitiveRecord(kind=prim.kind, status="unsupported", index=index))
                return UnitOutcome(
                    Status.UNSUPPORTED,
                    f"primitive {prim.kind!r} is not one the dry run knows",
                    records,
                )
            if self.cell is not None and prim.part is not None:
                if prim.part not in self.cell.poses:
                    raise InputError(
                        f"unit {unit.unit}: part {prim.part!r} is not in the scene (scene "
                        f"parts: {', '.join(sorted(self.cell.poses))})"
                    )
                if prim.target is not None:
                    self.cell.move(prim.part, pose_to_matrix(prim.target))
                if prim.kind in FIXING and prim.base is not None:
                    self.cell.attach(prim.part, prim.base)
            elif prim.target is not None and prim.part is not None:
                self._loose[prim.part] = prim.target
            records.append(
                PrimitiveRecord(
                    kind=prim.kind,
                    status="success",
                    part=prim.part,
                    index=index,
                    planning_time=0.0,
                    duration=0.0,
                )
            )
        return UnitOutcome(Status.SUCCESS, "", records)

    def final_state(self) -> dict[str, Pose]:
        if self.cell is None:
            return dict(sorted(self._loose.items()))
        return {k: matrix_to_pose(T, "world", 6) for k, T in sorted(self.cell.poses.items())}

    def results(self) -> dict:
        out: dict = {"pose_source": "program targets (no simulation)"}
        if self.cell is not None and self.program.anchor is not None:
            out["parts"] = assembly_results(
                self.cell.poses, self.cell.furniture, self.program.anchor
            )
        return out
