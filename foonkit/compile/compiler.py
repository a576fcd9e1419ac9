"""Plan + scene -> program: each unit's domain primitive expanded into motion primitives.

Templates (``primitive`` of the domain action -> program primitives):

==========  ==========================================================================
pick        ``pick``: grasp the part where it lies and lift it
place       ``place``: put the held part back where it started and let go
align       ``align``: hold the part's screw on the base's hole (site axes aligned, the tip
            just in), let go
screw       ``grasp`` (axial, when not held), then ``screw`` chunks (rotate about the site
            axis while advancing by the thread pitch) with a ``regrasp`` between chunks when
            the wrist would run out of range
tighten     the last ``screw`` chunk down to the assembled pose, then ``tighten``: the part
            is fixed to the base when it ends within tolerance
flip        ``flip``: turn the part (and what is attached to it) over onto the bench
rotate      ``rotate``: turn the part about the vertical
push        ``push`` (also ``slide``): slide the part across the bench
insert      ``insert``: move the held part onto its target
attach      ``insert``, then ``attach``: fixed to the base when within tolerance
==========  ==========================================================================

Targets: ``anchor_target`` is the plan's pose relative to the anchor (the table top) with the
thread depth applied; ``target`` is the same in the world frame through the anchor's nominal
pose, observed by the setup camera (:func:`foonkit.geometry.interpret_pose`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..check.load import load_document
from ..domains import load_domain, named_domain
from ..errors import InputError
from ..geometry import (
    frame_object,
    interpret_pose,
    invert,
    matrix_to_pose,
    object_frame,
    pose_to_matrix,
    relative_pose,
    rotation_transform,
)
from ..graph.order import unit_order
from ..io.furniture import Furniture, load_furniture
from ..resources import bundled_furniture, default_scene, furniture_dir
from ..schema.common import Pose
from ..schema.domain import Domain
from ..schema.plan import Plan
from ..schema.program import Primitive, Program, ProgramUnit
from ..schema.scene import Scene
from .cell import NominalCell, nominal_placements
from .seat import box_symmetries, nearest_turn, seat_target
from .thread import Thread

#: Domain primitive templates foonkit compiles.
TEMPLATES = (
    "align", "attach", "flip", "insert", "pick", "place", "push", "rotate", "screw", "slide",
    "tighten",
)  # fmt: skip

#: Range of the last wrist joint of known robots (radians, lower to upper limit).
WRIST_RANGE = {"ur5e": 4.0 * math.pi}
#: Height a picked part is lifted by (metres).
LIFT = 0.10
#: How far a push slides a part when the plan gives no displacement (metres).
PUSH_DISTANCE = 0.05
#: Tolerance within which a screwed or attached part is fixed to its base.
FIX_TOLERANCE = {"position": 0.004, "rotation": math.radians(3.0)}


def max_turns_per_grasp(robot_model: str | None, symmetry: int) -> float:
    """Turns of a part one grasp allows: the wrist's range less one symmetric grasp step
    (``2 pi / symmetry``: the grasp may start anywhere in that window) and half a turn each
    way for the final yaw. One turn for robots foonkit does not know."""
    wrist = WRIST_RANGE.get((robot_model or "").lower())
    if wrist is None:
        return 1.0
    return max(0.25, (wrist - 2.0 * math.pi / symmetry - math.pi) / (2.0 * math.pi))


@dataclass
class _PartState:
    depth: float | None = None  # thread depth while engaged in a hole, None when free
    grasp_turns: float | None = None  # turns done in the current axial grasp, None: not held


class _Compiler:
    def __init__(self, plan: Plan, scene: Scene, furniture: Furniture, domain: Domain) -> None:
        self.plan, self.scene, self.furniture, self.domain = plan, scene, furniture, domain
        self.objects = {o.id: o for o in plan.objects}
        self.actions = {a.id: a for a in plan.actions}
        self.anchor = domain.anchor
        if self.anchor is None:
            raise InputError(
                f"domain {domain.name!r} declares no anchor object, so the plan's poses have "
                "no reference to interpret them against"
            )
        self.scene_parts = [p.id for p in scene.parts]
        if self.anchor not in self.scene_parts:
            raise InputError(
                f"the scene has no part {self.anchor!r}, the anchor the plan's poses are "
                f"relative to (scene parts: {', '.join(self.scene_parts)})"
            )
        self.cell = NominalCell(furniture, nominal_placements(scene))
        self.start = {k: v.copy() for k, v in self.cell.poses.items()}
        self.camera = scene.cameras[0]
        self.T_world_setup = pose_to_matrix(self.camera.T_world_camera)
        robot = scene.robot.model if scene.robot is not None else None
        self.robot = robot
        self.states = {p: _PartState() for p in self.scene_parts}
        self.order = unit_order(plan)
        self.position = {u.id: i for i, u in enumerate(plan.units)}
        self.seats: dict[str, dict] = {}
        self.targets = self._seated(self._anchored_targets())

    # ------------------------------------------------------------------ poses

    def _anchored(self, pose: Pose, unit_id: str, part: str, nodes) -> np.ndarray:
        """``T_anchor_part`` of a plan pose: as stored when relative to the anchor; through the
        anchor's pose beside it when seen in the demonstration camera."""
        if frame_object(pose.frame) == self.anchor:
            return pose_to_matrix(pose)
        if pose.frame == "demo_camera":
            for node in nodes:
                if (
                    node.name == self.anchor
                    and node.pose is not None
                    and node.pose.frame == "demo_camera"
                ):
                    return relative_pose(pose_to_matrix(node.pose), pose_to_matrix(pose))
        raise InputError(
            f"unit {unit_id}: the pose of {part} is in frame {pose.frame!r}; expected it "
            f"relative to the anchor (frame {object_frame(self.anchor)!r}) or in 'demo_camera' "
            f"with the {self.anchor}'s pose in the same unit"
        )

    def _anchored_targets(self) -> dict[str, list[tuple[int, np.ndarray]]]:
        """Part -> [(unit position, T_anchor_part)] from actions' ``params.target_pose`` and
        output nodes' poses, in execution order."""
        out: dict[str, list[tuple[int, np.ndarray]]] = {}
        for k, uid in enumerate(self.order):
            unit = next(u for u in self.plan.units if u.id == uid)
            action = self.actions[unit.action]
            nodes = [self.objects[o.object] for o in unit.inputs + unit.outputs]
            found: dict[str, np.ndarray] = {}
            raw = action.params.get("target_pose")
            mover = action.roles.get("part")
            if raw is not None and mover in self.objects:
                try:
                    pose = Pose.model_validate(raw)
                except ValueError as exc:
                    raise InputError(
                        f"unit {uid}: params.target_pose is not a pose ({exc.errors()[0]['msg']})"
                    ) from None
                name = self.objects[mover].name
                found[name] = self._anchored(pose, uid, name, nodes)
            for o in unit.outputs:
                node = self.objects[o.object]
                if node.pose is not None and node.name not in found and node.name != self.anchor:
                    found[node.name] = self._anchored(node.pose, uid, node.name, nodes)
            for name, T in found.items():
                out.setdefault(name, []).append((k, T))
        return out

    def _seated(
        self, targets: dict[str, list[tuple[int, np.ndarray]]]
    ) -> dict[str, list[tuple[int, np.ndarray]]]:
        """Each target onto a free connection site of the anchor (:mod:`.seat`), read through
        the one anchor symmetry that seats all of them best (the anchor's frame is one frame
        for the whole plan); a target no site is near stays as demonstrated, and the program
        says so."""
        anchor = self.furniture.part(self.anchor).model
        best = None
        for symmetry in box_symmetries(anchor.size):
            result = self._seat_all(targets, anchor, [symmetry])
            if best is None or result[0] < best[0]:
                best = result
        _, out, self.seats = best
        return out

    def _seat_all(self, targets, anchor, symmetries):
        """(total score, seated targets, notes) through ``symmetries``: each part takes the
        free site nearest its target, in execution order; an unseated target costs 1."""
        site_of: dict[str, str] = {}
        out: dict[str, list[tuple[int, np.ndarray]]] = {}
        notes: dict[str, dict] = {}
        total = 0.0
        order = sorted((k, part, T) for part, found in targets.items() for k, T in found)
        for k, part, T in order:
            model = self.furniture.part(part).model if part in self.scene_parts else None
            taken = {site for other, site in site_of.items() if other != part}
            seat = None if model is None else seat_target(T, model, anchor, taken, symmetries)
            if seat is None:
                if model is not None and model.sites and anchor.sites:
                    notes[part] = {"site": None, "note": "no free site near the target"}
                    total += 1.0
                out.setdefault(part, []).append((k, T))
                continue
            site_of[part] = seat.site
            notes[part] = seat.note()
            total += seat.score()
            out.setdefault(part, []).append((k, self._assembled_on(seat, model, T)))
        return total, out, notes

    def _assembled_on(self, seat, model, T_demonstrated: np.ndarray) -> np.ndarray:
        """The furniture's assembled pose on ``seat.site`` (of the part of this model that
        parts.json puts there), turned to the demonstration's nearest self-turn; the seated
        pose itself when parts.json puts no such part there."""
        T_top_anchor = self.furniture.part(self.anchor).T_top_part
        for other in self.furniture.parts:
            if other.site == seat.site and other.model.name == model.name:
                T_slot = relative_pose(T_top_anchor, other.T_top_part)
                return nearest_turn(T_demonstrated, T_slot, model)
        return seat.T_anchor_part

    def _target_of(self, part: str, k: int, uid: str, label: str) -> np.ndarray:
        for at, T in self.targets.get(part, []):
            if at >= k:
                return T
        raise InputError(
            f"unit {uid} ({label} {part}): the plan has no target pose for {part} relative to "
            f"{self.anchor} (params.target_pose of this or a later action, or a pose on an "
            "output node); build the plan from detections with poses"
        )

    def _world(self, T_anchor_x: np.ndarray) -> np.ndarray:
        """Through the anchor's nominal pose as the setup camera would see it."""
        T_setup_anchor = invert(self.T_world_setup) @ self.cell.poses[self.anchor]
        return interpret_pose(T_anchor_x, T_setup_anchor, self.T_world_setup)

    # ------------------------------------------------------------------ parts

    def _thread(self, part: str, uid: str) -> tuple[Thread, np.ndarray]:
        model = self.furniture.part(part).model
        site = next((s for s in model.sites if s.name == "screw"), None)
        if site is None:
            raise InputError(
                f"unit {uid}: part {part} has no 'screw' site in {self.furniture.folder}"
                "/parts.json, so it cannot be screwed in"
            )
        axis = np.asarray(site.axis, dtype=float)
        along = (model.mesh.vertices - np.asarray(site.position)) @ (axis / np.linalg.norm(axis))
        return Thread(length=max(float(along.max()), 0.02)), axis

    def _symmetry(self, part: str) -> int:
        sx, sy, _ = self.furniture.part(part).model.size
        return 4 if math.isclose(sx, sy, rel_tol=1e-3) else 2

    def _pose(self, T) -> Pose:
        return matrix_to_pose(T, "world", 6)

    def _anchor_pose(self, T) -> Pose:
        return matrix_to_pose(T, object_frame(self.anchor), 6)

    # ------------------------------------------------------------------ compile

    def compile(self) -> list[ProgramUnit]:
        units = []
        for k, uid in enumerate(self.order):
            unit = next(u for u in self.plan.units if u.id == uid)
            action = self.actions[unit.action]
            template = self._template(uid, action)
            roles = self._roles(uid, action)
            emit = getattr(self, f"_emit_{'push' if template == 'slide' else template}")
            primitives = emit(k, uid, action, roles)
            units.append(
                ProgramUnit(
                    unit=uid,
                    action=action.label,
                    primitive=template,
                    roles=roles,
                    primitives=primitives,
                )
            )
        return units

    def _template(self, uid: str, action) -> str:
        schema = self.domain.actions.get(action.label)
        template = schema.primitive if schema is not None else action.params.get("primitive")
        if not template:
            raise InputError(
                f"unit {uid}: action {action.label!r} has no primitive: domain "
                f"{self.domain.name!r} has no action {action.label!r} (its actions: "
                f"{', '.join(sorted(self.domain.actions))}) and the action names none"
            )
        if template not in TEMPLATES:
            raise InputError(
                f"unit {uid}: action {action.label!r} of domain {self.domain.name!r} names "
                f"primitive {template!r}, which foonkit cannot compile (known: "
                f"{', '.join(TEMPLATES)})"
            )
        return template

    def _roles(self, uid: str, action) -> dict[str, str]:
        roles = {}
        for role, oid in sorted(action.roles.items()):
            if oid not in self.objects:
                raise InputError(f"unit {uid}: role {role!r} names no object node ({oid!r})")
            name = self.objects[oid].name
            if name not in self.scene_parts:
                raise InputError(
                    f"unit {uid} ({action.label}): part {name!r} is not in the scene (scene "
                    f"parts: {', '.join(self.scene_parts)})"
                )
            roles[role] = name
        if "part" not in roles:
            raise InputError(f"unit {uid}: action {action.label!r} binds no 'part' role")
        return roles

    # each _emit_* returns the unit's primitives and updates the nominal cell

    def _emit_pick(self, k, uid, action, roles) -> list[Primitive]:
        part = roles["part"]
        self.cell.detach(part)
        self.states[part] = _PartState()
        T = self.cell.poses[part].copy()
        T[2, 3] += LIFT
        self.cell.move(part, T)
        return [Primitive(kind="pick", part=part, target=self._pose(T))]

    def _emit_place(self, k, uid, action, roles) -> list[Primitive]:
        part = roles["part"]
        self.cell.detach(part)
        self.states[part] = _PartState()
        self.cell.move(part, self.start[part])
        return [Primitive(kind="place", part=part, target=self._pose(self.start[part]))]

    def _base(self, uid, action, roles) -> str:
        if "base" not in roles:
            raise InputError(f"unit {uid}: action {action.label!r} binds no 'base' role")
        return roles["base"]

    def _align(self, k, uid, action, roles, implied=False) -> Primitive:
        part, base = roles["part"], self._base(uid, action, roles)
        thread, axis = self._thread(part, uid)
        T_anchor_seated = self._target_of(part, k, uid, action.label)
        T_anchor_aligned = thread.pose_at(T_anchor_seated, thread.aligned_depth, axis)
        T_world = self._world(T_anchor_aligned)
        self.cell.detach(part)
        self.cell.move(part, T_world)
        self.states[part] = _PartState(depth=thread.aligned_depth)
        params = {"depth": round(thread.aligned_depth, 6), "site_axis": [float(v) for v in axis]}
        if implied:
            params["implied"] = True
        return Primitive(
            kind="align",
            part=part,
            base=base,
            target=self._pose(T_world),
            anchor_target=self._anchor_pose(T_anchor_aligned),
            params=params,
        )

    def _emit_align(self, k, uid, action, roles) -> list[Primitive]:
        return [self._align(k, uid, action, roles)]

    def _screw(self, k, uid, action, roles, depth_to: float, final: bool) -> list[Primitive]:
        """Screw chunks from the part's depth to ``depth_to``, aligning it first if needed."""
        part, base = roles["part"], self._base(uid, action, roles)
        out = []
        if self.states[part].depth is None:
            out.append(self._align(k, uid, action, roles, implied=True))
        thread, axis = self._thread(part, uid)
        T_anchor_seated = self._target_of(part, k, uid, action.label)
        state = self.states[part]
        depth_from = state.depth
        total = thread.turns(depth_from, depth_to)
        most = max_turns_per_grasp(self.robot, self._symmetry(part))
        if state.grasp_turns is None:
            out.append(Primitive(kind="grasp", part=part, params={"grasp": "axial"}))
            state.grasp_turns = 0.0
        elif state.grasp_turns + total > most + 1e-9:
            out.append(Primitive(kind="regrasp", part=part, params={"grasp": "axial"}))
            state.grasp_turns = 0.0
        chunks = max(1, math.ceil(total / most - 1e-9))
        for c in range(chunks):
            if c > 0:
                out.append(Primitive(kind="regrasp", part=part, params={"grasp": "axial"}))
                state.grasp_turns = 0.0
            d0 = depth_from - (depth_from - depth_to) * c / chunks
            d1 = depth_from - (depth_from - depth_to) * (c + 1) / chunks
            T_anchor = thread.pose_at(T_anchor_seated, d1, axis)
            T_world = self._world(T_anchor)
            self.cell.move(part, T_world)
            params = {
                "turns": round(thread.turns(d0, d1), 6),
                "advance": round(d0 - d1, 6),
                "pitch": thread.pitch,
                "depth": round(d1, 6),
                "site_axis": [float(v) for v in axis],
            }
            if final and c == chunks - 1:
                params["final"] = True
            out.append(
                Primitive(
                    kind="screw",
                    part=part,
                    base=base,
                    target=self._pose(T_world),
                    anchor_target=self._anchor_pose(T_anchor),
                    params=params,
                )
            )
            state.grasp_turns += thread.turns(d0, d1)
        state.depth = depth_to
        return out

    def _emit_screw(self, k, uid, action, roles) -> list[Primitive]:
        part = roles["part"]
        thread, _ = self._thread(part, uid)
        depth = self.states[part].depth
        goal = thread.spun_depth if depth is None or depth > thread.spun_depth else depth
        return self._screw(k, uid, action, roles, goal, final=False)

    def _emit_tighten(self, k, uid, action, roles) -> list[Primitive]:
        part, base = roles["part"], self._base(uid, action, roles)
        out = self._screw(k, uid, action, roles, 0.0, final=True)
        T_anchor = self._target_of(part, k, uid, action.label)
        self.cell.attach(part, base)
        self.states[part].grasp_turns = None  # let go after tightening
        out.append(
            Primitive(
                kind="tighten",
                part=part,
                base=base,
                target=self._pose(self._world(T_anchor)),
                anchor_target=self._anchor_pose(T_anchor),
                params={"tolerance": dict(FIX_TOLERANCE)},
            )
        )
        return out

    def _emit_insert(self, k, uid, action, roles) -> list[Primitive]:
        part = roles["part"]
        T_anchor = self._target_of(part, k, uid, action.label)
        T_world = self._world(T_anchor)
        self.cell.move(part, T_world)
        return [
            Primitive(
                kind="insert",
                part=part,
                base=roles.get("base"),
                target=self._pose(T_world),
                anchor_target=self._anchor_pose(T_anchor),
            )
        ]

    def _emit_attach(self, k, uid, action, roles) -> list[Primitive]:
        part, base = roles["part"], self._base(uid, action, roles)
        out = self._emit_insert(k, uid, action, roles)
        self.cell.attach(part, base)
        out.append(
            Primitive(
                kind="attach",
                part=part,
                base=base,
                target=out[0].target,
                anchor_target=out[0].anchor_target,
                params={"tolerance": dict(FIX_TOLERANCE)},
            )
        )
        return out

    def _emit_flip(self, k, uid, action, roles) -> list[Primitive]:
        part = roles["part"]
        T0 = self.cell.poses[part]
        T = T0.copy()  # turned over about its own x axis, in place
        T[:3, :3] = rotation_transform(T0[:3, 0], math.pi)[:3, :3] @ T0[:3, :3]
        self.cell.move(part, T)
        self.cell.rest_on_bench(part)
        carried = sorted(p for p in self.cell.group(part) if p != part)
        return [
            Primitive(
                kind="flip",
                part=part,
                target=self._pose(self.cell.poses[part]),
                params={"angle": math.pi, "carried": carried},
            )
        ]

    def _emit_rotate(self, k, uid, action, roles) -> list[Primitive]:
        part = roles["part"]
        angle = float(action.params.get("angle", math.pi / 2))
        T0 = self.cell.poses[part]
        T = T0.copy()  # about the vertical through the part
        T[:3, :3] = rotation_transform((0.0, 0.0, 1.0), angle)[:3, :3] @ T0[:3, :3]
        self.cell.move(part, T)
        return [
            Primitive(
                kind="rotate",
                part=part,
                target=self._pose(self.cell.poses[part]),
                params={"angle": angle},
            )
        ]

    def _emit_push(self, k, uid, action, roles) -> list[Primitive]:
        part = roles["part"]
        T0 = self.cell.poses[part]
        if "displacement" in action.params:
            shift = np.asarray(action.params["displacement"], dtype=float)[:3]
        else:
            towards = -T0[:2, 3]
            norm = np.linalg.norm(towards)
            shift = np.zeros(3)
            shift[:2] = towards / norm * PUSH_DISTANCE if norm > 1e-6 else (PUSH_DISTANCE, 0.0)
        T = T0.copy()
        T[:3, 3] += shift
        self.cell.move(part, T)
        return [
            Primitive(
                kind="push",
                part=part,
                target=self._pose(T),
                params={"displacement": [round(float(v), 6) for v in shift]},
            )
        ]


def _furniture_of(scene: Scene, scene_path: Path) -> Furniture:
    furniture = load_furniture(scene_path.parent / scene.furniture.parts_file)
    in_scene = {p.id for p in scene.parts}
    furniture.parts = [p for p in furniture.parts if p.id in in_scene]
    return furniture


def compile_plan(
    plan: Plan,
    scene_path: str | Path,
    *,
    domain: str | Path | Domain | None = None,
    plan_path: str | None = None,
) -> Program:
    """Compile ``plan`` for the cell of the scene file at ``scene_path``.

    The domain is ``domain``, else the plan's ``metadata.domain``, else the furniture's.
    Raises ``InputError`` naming the unit, action, part or pose that stops compilation.
    """
    scene_path = Path(scene_path)
    scene = load_document(scene_path, "scene")
    furniture = _furniture_of(scene, scene_path)
    if domain is not None:
        dom = load_domain(domain)
    elif plan.metadata.domain:  # named by a data file: a shipped domain only
        dom = named_domain(plan.metadata.domain, plan_path or "the plan")
    else:
        dom = named_domain(furniture.domain, str(furniture.folder / "parts.json"))
    compiler = _Compiler(plan, scene, furniture, dom)
    units = compiler.compile()
    return Program(
        plan=plan_path,
        domain=dom.name,
        scene=str(scene_path),
        anchor=dom.anchor,
        furniture=scene.furniture.name,
        units=units,
        extra={
            "nominal_poses": "parts at the centres of the scene's placement ranges",
            "setup_camera": compiler.camera.name,
            "robot": compiler.robot,
            "seated": compiler.seats,
        },
    )


def compile_plan_file(
    plan_path: str | Path, scene_path: str | Path, *, domain: str | Path | None = None
) -> Program:
    """``compile_plan`` of a plan JSON file."""
    plan = load_document(plan_path, "plan")
    return compile_plan(plan, scene_path, domain=domain, plan_path=str(plan_path))


def bundled_scene_for(plan: Plan) -> Path:
    """The bundled scene of the plan's furniture (``metadata.extra.furniture``, else the
    bundled furniture whose parts.json names the plan's domain)."""
    name = plan.metadata.extra.get("furniture")
    if isinstance(name, str) and name in bundled_furniture():
        return default_scene(name)
    for known in bundled_furniture():
        try:
            declared = load_furniture(furniture_dir(known)).domain
        except InputError:
            continue
        if plan.metadata.domain is not None and declared == plan.metadata.domain:
            return default_scene(known)
    raise InputError(
        f"no bundled scene for this plan (domain {plan.metadata.domain!r}, furniture "
        f"{name!r}; bundled: {', '.join(bundled_furniture())}); pass --scene SCENE.json"
    )
