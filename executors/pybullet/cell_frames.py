"""Training frames of the robot's own cell: the setup camera's RGB-D with part-class masks.

The part segmenter the executor observes with (``--pose-source estimator``) sees the cell as
the setup camera renders it: the bench without a floor, wood-coloured parts, the UR5e in
view, a leg in the gripper or standing in a hole of the upturned top. These frames teach it
that view. Each placement seed gives one recording (the layout of ``foonkit synth``
recordings: rgb/, depth/, masks/ with IKEA part-class ids, camera.json) of two kinds of frame:

* *random*: the parts at fresh random placements within the scene's ranges, the arm at a
  random joint pose around its home, the fingers at a random opening; some frames with the
  top upturned and legs standing in its holes (screwed in or not yet), some with a leg held
  between the fingers;
* *executed*: the program run with the simulation's poses (``--pose-source simulation``);
  a frame is taken whenever a skill looks at a part (the states the estimator will be asked
  about) and every :data:`EXECUTED_EVERY` simulated seconds in between.

The labels come from pybullet's segmentation buffer (which body each pixel shows): they are
training labels; the executor never uses them to observe.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ...compile.cell import placement_pose
from ...geometry import make_transform, rotation_transform
from ...io.atomic import staged_directory, write_text_atomic
from ...io.recording import RecordingWriter
from .robot_model import FINGER_CLOSED, FINGER_OPEN
from .timing import CONTROL_RATE

#: Simulated seconds between the frames taken while the program runs (besides each look).
EXECUTED_EVERY = 4.0
#: Spread of the random arm poses about home (radians, per joint).
JOINT_SPREAD = (1.2, 0.5, 0.7, 1.5, 1.5, 3.14)
#: Fractions of the random frames with the top upturned (legs in its holes) and with a leg
#: in the gripper.
UPTURNED, HELD = 0.4, 0.4


def class_labels(seg: np.ndarray, part_bodies: dict[int, int]) -> np.ndarray:
    """(H, W) uint8 IKEA part-class ids from a segmentation buffer of body ids
    (``part_bodies``: body id -> class id; anything else is background, 0)."""
    out = np.zeros(seg.shape, dtype=np.uint8)
    for body, class_id in part_bodies.items():
        out[seg == body] = class_id
    return out


class CellFrames:
    """Renders labelled frames of one executor's cell (after its ``setup``)."""

    def __init__(self, backend, writer: RecordingWriter) -> None:
        self.backend, self.writer = backend, writer
        cell = backend.cell
        self.part_bodies = {
            cell.bodies.parts[p.id]: int(p.model.class_id) for p in backend.furniture.parts
        }
        self.kinds: dict[str, int] = {}

    def take(self, kind: str) -> None:
        rgb, depth, seg = self.backend._render_segmented()
        self.writer.write_frame(rgb, depth, class_labels(seg, self.part_bodies))
        self.kinds[kind] = self.kinds.get(kind, 0) + 1

    # .................................................................. random states

    def random_state(self, rng: np.random.Generator) -> None:
        """Parts at random placements, the arm at a random pose, maybe an upturned top with
        legs in its holes and a leg in the gripper."""
        backend = self.backend
        cell = backend.cell
        scene = backend.scene_doc
        poses = {}
        for sp in scene.parts:
            if sp.placement_range is not None:
                poses[sp.id] = placement_pose(
                    sp.placement_range, rng.uniform(size=3), rng.uniform()
                )
            else:
                poses[sp.id] = np.asarray(backend.initial[sp.id])
        legs = sorted(p.id for p in backend.furniture.parts if p.model.label == "leg")
        top = next((p for p in backend.furniture.parts if p.model.label == "table_top"), None)
        if top is not None and rng.uniform() < UPTURNED:
            T_world_top = poses[top.id] @ rotation_transform((1.0, 0.0, 0.0), np.pi)
            poses[top.id] = T_world_top
            holes = [s for s in top.model.sites if s.name.startswith("hole")]
            standing = rng.permutation(legs)[: int(rng.integers(1, len(legs) + 1))]
            for leg, hole in zip(standing, rng.permutation(len(holes)), strict=False):
                out_of_hole = -rng.uniform(0.0, 0.03) if rng.uniform() < 0.5 else 0.0
                T_top_leg = make_transform(holes[hole].position) @ rotation_transform(
                    (0.0, 0.0, 1.0), rng.uniform(0, 2 * np.pi), (0.0, 0.0, out_of_hole)
                )
                poses[leg] = T_world_top @ T_top_leg
        q = np.asarray(cell.q_target) + rng.uniform(-1, 1, 6) * np.asarray(JOINT_SPREAD)
        q = np.clip(q, cell.robot.lower, cell.robot.upper)
        p, c = cell.p, cell.c
        p.resetJointStatesMultiDof(cell.robot.body, cell.robot.arm, [[v] for v in q], **c)
        held = legs and rng.uniform() < HELD
        angle = rng.uniform(0.35, 0.5) if held else rng.uniform(FINGER_OPEN, FINGER_CLOSED)
        fingers = cell.robot.finger_positions(angle)
        p.resetJointStatesMultiDof(cell.robot.body, cell.robot.fingers, [[v] for v in fingers], **c)
        if held:
            leg = legs[int(rng.integers(len(legs)))]
            # the leg across the fingers (its axis along the tool's x), gripped along its length
            T_tcp_leg = rotation_transform(
                (0.0, 1.0, 0.0), np.pi / 2 * rng.choice((-1.0, 1.0)), (0.0, 0.0, 0.0)
            ) @ make_transform((0.0, 0.0, rng.uniform(-0.2, -0.05)))
            poses[leg] = cell.tcp() @ T_tcp_leg
        for part, T in poses.items():
            cell.set_part(part, T)

    # .................................................................. executed states

    def executed(self, program, progress: Callable[[str], None] | None = None) -> str:
        """Run ``program`` (simulation poses), taking frames at each look and every
        :data:`EXECUTED_EVERY` simulated seconds; returns how the run ended."""
        backend = self.backend
        cell = backend.cell
        source = backend.skills.source
        frames = self
        every = max(1, int(EXECUTED_EVERY * CONTROL_RATE))

        class Looking:
            """The executor's pose source, with a frame taken at each new look."""

            description = source.description
            frames = getattr(source, "frames", 1)

            def __init__(self) -> None:
                self.last_step = -1

            def observe(self, parts, expected=None, held=None):
                if cell.steps != self.last_step:
                    frames.take("executed look")
                    self.last_step = cell.steps
                return source.observe(parts, expected, held)

        def on_step(_cell) -> None:
            if _cell.steps % every == 0:
                frames.take("executed motion")

        backend.skills.source = Looking()
        cell.on_step = on_step
        try:
            for unit in program.units:
                outcome = backend.run_unit(unit)
                if progress is not None:
                    progress(f"{unit.unit} {outcome.status.value}")
                if outcome.status.value != "success":
                    return f"{unit.unit} {outcome.status.value}: {outcome.message}"
            return "success"
        finally:
            backend.skills.source = source
            cell.on_step = None


def render_cell_dataset(
    out: Path,
    program,
    *,
    train_seeds: list[int],
    val_seeds: list[int],
    random_frames: int,
    execute: bool = True,
    overwrite: bool = False,
    progress: Callable[[str], None] | None = None,
) -> dict:
    """Write a dataset (``splits.json``: train and val recordings, one per seed) of labelled
    setup-camera frames of the pybullet cell; returns a summary."""
    from ...camera import scene_camera
    from ...plugins import executor

    summary: dict = {"recordings": {}}
    started = time.process_time()
    with staged_directory(out, overwrite=overwrite) as stage:
        for seed in [*train_seeds, *val_seeds]:
            name = f"cell_seed{seed:03d}"
            backend = executor("pybullet", seed=seed, pose_source="simulation")
            backend.setup(program)
            try:
                camera = scene_camera(backend.program_camera)
                writer = RecordingWriter(stage / name, camera, fps=1.0, masks=True)
                frames = CellFrames(backend, writer)
                ending = "not run"
                if execute:
                    ending = frames.executed(program)
                rng = np.random.default_rng([seed, 77])
                for _ in range(random_frames):
                    frames.random_state(rng)
                    frames.take("random")
                writer.write_camera()
            finally:
                backend.teardown()
            summary["recordings"][name] = {"frames": writer.count, **frames.kinds, "run": ending}
            if progress is not None:
                progress(f"{name}: {writer.count} frames ({frames.kinds}), run: {ending}")
        splits = {
            "train": [f"cell_seed{s:03d}" for s in train_seeds],
            "val": [f"cell_seed{s:03d}" for s in val_seeds],
            "test": [],
        }
        write_text_atomic(stage / "splits.json", json.dumps(splits, indent=2) + "\n")
        summary["cpu_seconds"] = round(time.process_time() - started, 1)
        write_text_atomic(stage / "summary.json", json.dumps(summary, indent=2) + "\n")
    return summary
