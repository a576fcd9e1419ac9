"""A motion record of a run (the executor's ``record`` option, ``foonkit execute --record``).

The cell calls :meth:`MotionRecorder.on_step` after every physics step; every
``CONTROL_RATE / RATE`` steps the recorder samples the joint positions of the arm and the
gripper, the poses of the parts that moved since the last sample and the grasped part. It only
reads the simulation, so a recorded run does what an unrecorded one does. At the end of every
unit (and once before the first) the setup camera's RGB image is written to
``snapshots/<unit>.png``; at teardown ``motion.json`` (``foonkit.schema.motion``) and
``robot.urdf`` are written. See :mod:`foonkit.schema.motion` for the layout.
"""

from __future__ import annotations

import json
import re
import time
from pathlib import Path

import numpy as np

from ...geometry import matrix_to_pose, matrix_to_quat
from ...io.atomic import atomic_path, write_text_atomic
from ...plugins import UnitOutcome
from ...schema.motion import (
    Motion,
    MotionCamera,
    MotionFurniture,
    MotionPart,
    MotionRobot,
    MotionSample,
    MotionUnit,
)
from ...schema.program import Program, ProgramUnit
from .robot_model import ARM_JOINTS, FINGER_MIMIC, display_urdf_text
from .timing import CONTROL_RATE

#: Samples per simulated second (every tenth physics step).
RATE = 24.0
#: Decimals kept: part poses as in final_state.json, joint positions to 10 microradians.
POSE_DECIMALS, JOINT_DECIMALS = 6, 5
MOTION_FILE, URDF_FILE, SNAPSHOTS = "motion.json", "robot.urdf", "snapshots"


def pose_vector(T) -> list[float]:
    """``T_world_part`` as ``[x, y, z, qx, qy, qz, qw]``, rounded as final_state.json is."""
    T = np.asarray(T, dtype=float)
    values = list(T[:3, 3]) + list(matrix_to_quat(T[:3, :3]))
    return [round(float(v), POSE_DECIMALS) + 0.0 for v in values]  # + 0.0: no -0.0


def snapshot_name(unit_id: str) -> str:
    """A file name for ``unit_id``'s snapshot (ids are tokens; anything else becomes ``_``)."""
    return re.sub(r"[^A-Za-z0-9_.-]", "_", unit_id) + ".png"


class MotionRecorder:
    """Collects the samples, unit times and snapshots of one run and writes them to ``folder``."""

    def __init__(
        self, folder: Path, cell, program: Program, scene_doc, furniture, T_world_base, *, seed
    ):
        self.folder = Path(folder)
        self.cell = cell
        self.T_world_base = np.asarray(T_world_base, dtype=float)
        self.program = program
        self.scene = scene_doc
        self.furniture = furniture
        self.seed = seed
        self.every = max(1, round(CONTROL_RATE / RATE))
        robot = cell.robot
        self.joint_ids = list(robot.arm) + list(robot.fingers)
        self.joint_names = list(ARM_JOINTS) + list(FINGER_MIMIC)
        self.samples: list[MotionSample] = []
        self.last: dict[str, np.ndarray] = {}
        self.units: dict[str, tuple[ProgramUnit, float, float | None, UnitOutcome | None]] = {}
        self.render_seconds = 0.0
        self.snapshots = 0
        self.start_snapshot: str | None = None
        self.written = False
        for stale in (self.folder / SNAPSHOTS).glob("*.png"):
            stale.unlink()  # an earlier record's (the folder is being overwritten)
        self.sample()

    # ------------------------------------------------------------------ sampling

    def on_step(self, cell) -> None:
        if cell.steps % self.every == 0:
            self.sample()

    def sample(self) -> None:
        """Record the cell as it is now (a second sample at the same step is not taken)."""
        cell = self.cell
        t = round(cell.steps / CONTROL_RATE, 6)
        if self.samples and self.samples[-1].t == t:
            return
        states = cell.p.getJointStates(cell.robot.body, self.joint_ids, **cell.c)
        q = [round(float(s[0]), JOINT_DECIMALS) + 0.0 for s in states]
        moved = {}
        for part, T in sorted(cell.poses.items()):
            if part not in self.last or not np.array_equal(self.last[part], T):
                moved[part] = pose_vector(T)
                self.last[part] = T.copy()
        self.samples.append(MotionSample(t=t, q=q, parts=moved, grasped=cell.grasped))

    # ------------------------------------------------------------------ units and snapshots

    def unit_started(self, unit: ProgramUnit) -> None:
        self.units[unit.unit] = (unit, self.cell.steps / CONTROL_RATE, None, None)

    def unit_finished(self, unit: ProgramUnit, outcome: UnitOutcome, render) -> None:
        """Note the unit's end and write its snapshot. The outcome is kept, not its status now:
        ``run_program`` turns an unsupported unit it skips into ``skipped`` afterwards."""
        _, start, _, _ = self.units[unit.unit]
        self.units[unit.unit] = (unit, start, self.cell.steps / CONTROL_RATE, outcome)
        self.snapshot(snapshot_name(unit.unit), render)

    def snapshot(self, name: str, render) -> str:
        """Write the setup camera's image as ``snapshots/<name>``; returns its relative path."""
        from PIL import Image

        started = time.perf_counter()
        rgb, _ = render()
        self.render_seconds += time.perf_counter() - started
        relative = f"{SNAPSHOTS}/{name}"
        with atomic_path(self.folder / relative) as tmp:
            Image.fromarray(rgb).save(tmp, format="PNG")
        self.snapshots += 1
        return relative

    # ------------------------------------------------------------------ writing

    def motion(self) -> Motion:
        scene, cell = self.scene, self.cell
        units = []
        for unit in self.program.units:
            if unit.unit not in self.units:
                units.append(
                    MotionUnit(
                        unit=unit.unit,
                        action=unit.action,
                        part=unit.roles.get("part"),
                        status="invalid",
                    )
                )
                continue
            _, start, end, outcome = self.units[unit.unit]
            snapshot = f"{SNAPSHOTS}/{snapshot_name(unit.unit)}" if end is not None else None
            units.append(
                MotionUnit(
                    unit=unit.unit,
                    action=unit.action,
                    part=unit.roles.get("part"),
                    status=outcome.status.value if outcome is not None else "running",
                    message=(outcome.message or None) if outcome is not None else None,
                    start=round(start, 6),
                    end=round(end, 6) if end is not None else None,
                    snapshot=snapshot,
                )
            )
        camera = scene.cameras[0]
        labels = {p.id: p.label for p in self.furniture.parts}
        return Motion(
            executor="pybullet",
            program=self.program.plan or None,
            seed=self.seed,
            rate=CONTROL_RATE / self.every,
            duration=round(cell.steps / CONTROL_RATE, 6),
            robot=MotionRobot(
                urdf=URDF_FILE,
                T_world_base=matrix_to_pose(self.T_world_base, "world", 6),
                joints=self.joint_names,
            ),
            furniture=MotionFurniture(
                name=scene.furniture.name,
                parts_file=str((self.furniture.folder / "parts.json").resolve()),
            ),
            parts=[
                MotionPart(id=p.id, label=labels.get(p.id), color=p.color)
                for p in scene.parts
                if p.id in labels
            ],
            workbench=scene.workbench.size,
            camera=MotionCamera(
                name=camera.name, intrinsics=camera.intrinsics, T_world_camera=camera.T_world_camera
            ),
            start_snapshot=self.start_snapshot,
            samples=self.samples,
            units=units,
        )

    def write(self) -> None:
        """Take the last sample (off the fixed rate, at the run's end) and write ``robot.urdf``
        and ``motion.json`` (once)."""
        if self.written:
            return
        self.written = True
        self.sample()
        write_text_atomic(self.folder / URDF_FILE, display_urdf_text() + "\n")
        write_text_atomic(self.folder / MOTION_FILE, motion_json(self.motion()))


def motion_json(motion: Motion) -> str:
    """The record as JSON: the header indented, then one line per sample (parts that did not
    move are left out of a sample, as is an empty gripper)."""
    data = motion.model_dump(mode="json", exclude_none=True)
    samples = data.pop("samples")
    for sample in samples:
        if not sample["parts"]:
            del sample["parts"]
    head = json.dumps(data, indent=1)
    lines = ",\n".join(json.dumps(s, separators=(",", ":")) for s in samples)
    return head[:-2] + ',\n "samples": [\n' + lines + "\n ]\n}\n"
