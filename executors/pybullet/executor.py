"""The ``pybullet`` executor: a UR5e with a Robotiq 2F-85 assembles the furniture in pybullet.

``setup`` builds the cell from the scene (the workbench, the parts at random poses within
their placement ranges drawn from the seed, the robot at its base pose and home
configuration, the setup camera) in two pybullet clients: one simulates at 240 Hz, the other
holds the planning copy for collision checks. ``run_unit`` carries out the unit's primitives
(see :mod:`.skills`); the trace records, per motion, the planning time, joint path length,
trajectory duration, tracking error and the contacts the robot made. At the end every part's
final pose is compared with its assembled pose relative to the table top.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ...check.load import load_document
from ...compile.assembly import assembly_results
from ...compile.cell import placement_pose
from ...errors import InputError
from ...geometry import matrix_to_pose, pose_to_matrix
from ...io.furniture import load_furniture
from ...plugins import Executor, Status, UnitOutcome
from ...schema.common import Pose
from ...schema.program import Program, ProgramUnit
from ...schema.trace import PrimitiveRecord
from .observe import DEFAULT_NOISE, EstimatedPoses, SimulatedPoses

POSE_SOURCES = ("simulation", "estimator")
#: Name of the recognizer that estimates part poses from RGB-D (``--pose-source estimator``).
ESTIMATOR = "pose"
#: ... and of the recognizer that segments the parts it is given (``--pose-source estimator``).
SEGMENTER = "hfswin"
#: The segmenter's bundled model for the setup camera: the demonstration's model fine-tuned
#: on labelled renders of this cell (``scripts/finetune_cell_segmenter.py``).
SEGMENTER_WEIGHTS = "hfswin_cell.safetensors"


def parse_noise(text) -> tuple[float, float]:
    """``"0.002,0.0087"`` -> (metres, radians)."""
    if text is None:
        return DEFAULT_NOISE
    if isinstance(text, (tuple, list)):
        values = [float(v) for v in text]
    else:
        try:
            values = [float(v) for v in str(text).split(",")]
        except ValueError:
            values = []
    if len(values) != 2 or min(values) < 0 or not all(np.isfinite(values)):
        raise InputError(
            f"expected --pose-noise METRES,RADIANS (two non-negative numbers), found {text!r}"
        )
    return values[0], values[1]


class PyBulletExecutor(Executor):
    name = "pybullet"
    summary = "UR5e + Robotiq 2F-85 in pybullet: RRT-Connect, TOPP-RA, 240 Hz position control"
    requires = ("pybullet", "toppra", "airo_models", "ur_analytic_ik")
    extra = "sim"
    options = {
        "seed": "seed of part placements, sensing noise and planning",
        "gui": "show the simulation in a window",
        "planner": "motion planner: rrtconnect (foonkit's) or ompl",
        "pose_source": "where part poses come from: simulation (default) or estimator (hfswin "
        "masks and pose on the setup camera's image)",
        "pose_noise": "noise of simulated observations: METRES,RADIANS",
        "record": "folder to write a motion record into (motion.json, robot.urdf, snapshots/)",
    }

    def __init__(self, **options) -> None:
        super().__init__(**options)
        self.seed = int(self.config["seed"] or 0)
        self.gui = bool(self.config["gui"])
        self.planner_name = self.config["planner"] or "rrtconnect"
        self.pose_source_name = self.config["pose_source"] or "simulation"
        if self.pose_source_name not in POSE_SOURCES:
            from ...errors import UnknownName

            raise UnknownName("pose source", self.pose_source_name, POSE_SOURCES)
        self.noise = parse_noise(self.config["pose_noise"])
        self.record = Path(self.config["record"]) if self.config["record"] else None
        if self.record is not None and self.record.exists() and not self.record.is_dir():
            raise InputError(
                "expected --record to name a folder, found a file", where=str(self.record)
            )
        self.recorder = None
        self.cell = None
        self.world = None
        self._final: dict[str, np.ndarray] = {}

    # ------------------------------------------------------------------ lifecycle

    def setup(self, program: Program, *, scene: Path | None = None) -> None:
        from .planners import make_planner
        from .robot_model import combined_urdf

        self.program = program
        self.cpu_started = time.process_time()
        scene_path = scene or (Path(program.scene) if program.scene else None)
        if scene_path is None:
            raise InputError("the program names no scene; pass --scene SCENE.json")
        scene_doc = load_document(scene_path, "scene")
        self.scene_doc = scene_doc
        if scene_doc.robot is None:
            raise InputError("the scene has no robot entry", where=str(scene_path))
        if scene_doc.robot.model.lower() != "ur5e":
            raise InputError(
                f"the pybullet executor drives a UR5e; the scene's robot is "
                f"{scene_doc.robot.model!r}",
                where=str(scene_path),
            )
        furniture = load_furniture(Path(scene_path).parent / scene_doc.furniture.parts_file)
        in_scene = {p.id for p in scene_doc.parts}
        for unit in program.units:
            for prim in unit.primitives:
                for name in (prim.part, prim.base):
                    if name is not None and name not in in_scene:
                        raise InputError(
                            f"unit {unit.unit}: part {name!r} is not in the scene (scene "
                            f"parts: {', '.join(sorted(in_scene))})",
                            where=str(scene_path),
                        )
        furniture.parts = [p for p in furniture.parts if p.id in in_scene]
        self.furniture = furniture
        self.anchor = program.anchor or "table_top"
        rng = np.random.default_rng(self.seed)
        poses = {}
        for sp in scene_doc.parts:
            if sp.placement is not None:
                poses[sp.id] = pose_to_matrix(sp.placement)
            else:
                poses[sp.id] = placement_pose(
                    sp.placement_range, rng.uniform(size=3), rng.uniform()
                )
        self.initial = {k: v.copy() for k, v in poses.items()}
        T_world_base = pose_to_matrix(scene_doc.robot.base_pose)
        home = np.asarray(scene_doc.robot.home or [0.0] * 6, dtype=float)
        combined_urdf()
        planner = make_planner(self.planner_name)  # option errors before any client starts
        estimator = self._estimator()
        try:
            self._build(scene_doc, furniture, poses, T_world_base, home, planner, estimator)
        except BaseException:
            self.teardown()
            raise

    def _build(self, scene_doc, furniture, poses, T_world_base, home, planner, estimator):
        from .cell import Cell
        from .collision import CollisionWorld
        from .kinematics import Kinematics
        from .motion import Motion
        from .robot_model import TCP_OFFSET
        from .skills import Skills

        self.cell = Cell(scene_doc, furniture, poses, T_world_base, home, gui=self.gui)
        robot = self.cell.robot
        kin = Kinematics(T_world_base, TCP_OFFSET, robot.lower, robot.upper)
        self.world = CollisionWorld(scene_doc, furniture, poses, T_world_base, kin)
        self.overlaps = self.world.overlapping_parts()
        self.world.fixed_pairs |= {frozenset(pair) for pair in self.overlaps}
        self.motion = Motion(self.cell, self.world, kin, planner, self.seed)
        self.motion.world_bench = scene_doc.workbench.size
        camera = scene_doc.cameras[0]
        self.program_camera = camera
        self.T_world_camera = pose_to_matrix(camera.T_world_camera)
        self.pose_source = self._pose_source(camera, estimator)
        self.skills = Skills(
            self.motion, furniture, self.pose_source, self.T_world_camera, self.anchor
        )
        self.handlers = {
            "pick": self.skills.pick,
            "place": self.skills.place,
            "align": self.skills.align,
            "grasp": self.skills.grasp_primitive,
            "regrasp": self.skills.regrasp,
            "screw": self.skills.screw,
            "tighten": self.skills.tighten,
            "flip": self.skills.flip,
            "push": self.skills.push,
            "rotate": self.skills.rotate,
            "insert": self.skills.insert,
            "attach": self.skills.attach,
        }
        if self.record is not None:
            from .record import MotionRecorder

            self.recorder = MotionRecorder(
                self.record, self.cell, self.program, scene_doc, furniture, T_world_base,
                seed=self.seed,
            )  # fmt: skip
            self.cell.on_step = self.recorder.on_step
            self.recorder.start_snapshot = self.recorder.snapshot("start.png", self._render)

    def _estimator(self):
        """(segmenter, pose estimator) to observe parts with, or None for the simulation's
        poses."""
        from ... import plugins

        if self.pose_source_name == "simulation":
            return None
        chain = []
        for name in (SEGMENTER, ESTIMATOR):
            candidate = None
            if name in plugins.backend_names("recognizer"):
                options = {}
                if name == SEGMENTER:
                    from ...resources import model_file

                    options["weights"] = model_file(SEGMENTER_WEIGHTS)
                candidate = plugins.recognizer(name, **options)
                if not candidate.availability().ok:
                    candidate = None
            if candidate is None:
                what = "part segmenter" if name == SEGMENTER else "pose estimator"
                raise InputError(
                    f"--pose-source estimator needs the {what} (a recognizer named {name!r}), "
                    "which is not installed; use --pose-source simulation"
                )
            chain.append(candidate)
        return tuple(chain)

    def _pose_source(self, camera, estimator):
        if estimator is None:
            noise_rng = np.random.default_rng([self.seed, 1])
            return SimulatedPoses(self.cell.true_poses, self.T_world_camera, noise_rng, self.noise)
        from ...compile.cell import nominal_placements

        segmenter, poses = estimator
        return EstimatedPoses(
            segmenter,
            poses,
            self._render_observation,
            self._camera_json(camera),
            domain=self.program.domain,
            furniture=self.furniture,
            T_world_camera=self.T_world_camera,
            bench_size=self.scene_doc.workbench.size,
            nominal=nominal_placements(self.scene_doc),
            placements={p.id: p.placement_range for p in self.scene_doc.parts},
        )

    def _camera_json(self, camera) -> dict:
        """camera.json of a one-frame recording of the setup camera (depth in millimetres)."""
        from ...camera import scene_camera
        from ...io.recording import camera_to_json

        return camera_to_json(scene_camera(camera), fps=1.0, depth_scale=0.001)

    def _render(self):
        """RGB and depth in metres (0 = no reading) of the setup camera."""
        rgb, depth, _ = self._render_observation()
        return rgb, depth

    def _render_observation(self):
        """RGB, depth in metres (0 = no reading) and the robot's own silhouette (the arm,
        gripper and pedestal, as the robot knows them from its model and joint state) of
        the setup camera."""
        rgb, depth, seg = self._render_segmented()
        robot = np.isin(seg, [self.cell.bodies.robot.body, self.cell.bodies.pedestal])
        return rgb, depth, robot

    def _render_segmented(self):
        """RGB, depth in metres (0 = no reading) and pybullet's segmentation buffer (the body
        id each pixel shows, -1 for none) of the setup camera."""
        from ...camera import scene_camera
        from ...synth.render import gl_projection, gl_view

        camera = scene_camera(self.program_camera)
        p = self.cell.p
        _, _, rgba, zbuf, seg = p.getCameraImage(
            camera.width,
            camera.height,
            viewMatrix=gl_view(camera),
            projectionMatrix=gl_projection(camera),
            renderer=p.ER_TINY_RENDERER,
            physicsClientId=self.cell.client,
        )
        shape = (camera.height, camera.width)
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(shape + (4,))[:, :, :3].copy()
        z = np.asarray(zbuf, dtype=np.float64).reshape(shape)
        depth = camera.far * camera.near / (camera.far - (camera.far - camera.near) * z)
        depth[z >= 1.0] = 0.0
        return rgb, depth, np.asarray(seg, dtype=np.int64).reshape(shape)

    def run_unit(self, unit: ProgramUnit) -> UnitOutcome:
        if self.recorder is None:
            return self._run_unit(unit)
        self.recorder.unit_started(unit)
        outcome = self._run_unit(unit)
        self.recorder.unit_finished(unit, outcome, self._render)
        return outcome

    def _run_unit(self, unit: ProgramUnit) -> UnitOutcome:
        from .motion import MotionFailed
        from .skills import PrimitiveFailed, Unsupported

        skills = self.skills
        skills.records = []
        for index, prim in enumerate(unit.primitives):
            skills.index = index
            handler = self.handlers.get(prim.kind)
            if handler is None:
                skills.records.append(
                    PrimitiveRecord(
                        kind=prim.kind, status="unsupported", part=prim.part, index=index
                    )
                )
                return UnitOutcome(
                    Status.UNSUPPORTED,
                    f"primitive {prim.kind!r} is not one the pybullet executor performs",
                    skills.records,
                )
            try:
                handler(prim)
            except Unsupported as exc:
                skills.records.append(
                    PrimitiveRecord(
                        kind=prim.kind,
                        status="unsupported",
                        part=prim.part,
                        index=index,
                        message=str(exc),
                    )
                )
                return UnitOutcome(Status.UNSUPPORTED, str(exc), skills.records)
            except (PrimitiveFailed, MotionFailed) as exc:
                skills.records.append(
                    PrimitiveRecord(
                        kind=prim.kind,
                        status="failure",
                        part=prim.part,
                        index=index,
                        message=str(exc),
                    )
                )
                return UnitOutcome(
                    Status.FAILURE, f"{prim.kind} {prim.part}: {exc}", skills.records
                )
        return UnitOutcome(Status.SUCCESS, "", skills.records)

    def teardown(self) -> None:
        if self.cell is not None:
            self._final = self.cell.true_poses()
            try:
                if self.recorder is not None:
                    self.recorder.write()
            finally:
                self.cell.close()
                self.cell = None
        if self.world is not None:
            self.world.close()
            self.world = None

    def final_state(self) -> dict[str, Pose]:
        poses = self._final or (self.cell.true_poses() if self.cell is not None else {})
        return {k: matrix_to_pose(T, "world", 6) for k, T in sorted(poses.items())}

    def _observation_counts(self) -> dict:
        """What the estimator's observations rested on (``--pose-source estimator``): images
        run through the chain, parts taken where the robot put them because something hid
        them or because that explained the image better, and how legs were placed along
        their axis."""
        source = getattr(self, "pose_source", None)
        if not isinstance(source, EstimatedPoses):
            return {}
        return {
            "observations": {
                "images": source.looks,
                "hidden": source.hidden,
                "belief_explained_better": source.believed,
                "legs_along_axis": dict(sorted(source.along.items())),
            }
        }

    def results(self) -> dict:
        poses = self.cell.true_poses() if self.cell is not None else self._final
        return {
            "pose_source": self.pose_source.description,
            "parts": assembly_results(poses, self.furniture, self.anchor),
            "extra": {
                "planner": self.planner_name,
                "simulated_seconds": round(self.cell.steps / 240.0, 3) if self.cell else None,
                "cpu_seconds": round(time.process_time() - self.cpu_started, 2),
                "collision_checks": self.world.checks if self.world else None,
                "overlapping_at_start": [list(pair) for pair in self.overlaps],
                **self._observation_counts(),
                "initial_poses": {
                    k: matrix_to_pose(T, "world", 6).model_dump(mode="json")
                    for k, T in sorted(self.initial.items())
                },
            },
        }
