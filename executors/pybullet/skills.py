"""The motion primitives of a program, carried out by the UR5e and its gripper.

Grasps (tool centre point frames relative to the part; the tool's z axis points from the
palm towards the fingertips, the fingers close along its x axis):

* *side*: a lying leg from above, somewhere along its length (``pick``, ``align``);
* *axial*: a standing leg at its upper end, the tool along the leg's axis, so that the last
  wrist joint turns the leg about its screw (``screw``, ``tighten``); the leg's square section
  gives four such grasps a quarter turn apart, and the one chosen leaves the wrist room for
  the turns to come;
* *edge*: the table top's edge, the fingers across its thickness (``flip``). On the bench
  the lower finger cannot get under the slab, so the top is first pushed until its edge
  overhangs the bench edge nearest the robot.

Every primitive observes the parts it needs through the pose source, plans on the planning
world and moves the cell; a grasp holds only when both fingers touch the part, and a leg is
fixed to the table top only when its screw ends within tolerance of the hole.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...geometry import (
    interpret_pose,
    invert,
    make_transform,
    matrix_to_pose,
    pose_to_matrix,
    rotation_angle,
    rotation_transform,
    transform_points,
)
from ...io.furniture import Furniture
from ...schema.program import Primitive
from ...schema.trace import PrimitiveRecord
from .motion import Executed, Motion, MotionFailed, cartesian_poses
from .robot_model import finger_angle_for

#: How far the fingers open to let go of a part (radians of finger angle, about 1.5 cm).
RELEASE_OPENING = 0.2
#: Candidates a primitive tries to reach by a planned transit before it gives up.
CANDIDATE_TRANSITS = 4
#: Distance kept from other parts while approaching a grasp (metres, half a millimetre).
APPROACH_MARGIN = 0.0005
#: Space left between each finger and the part before closing (metres).
PRESHAPE_MARGIN = 0.0025
#: Frames of the setup camera averaged per observation.
FRAMES = 8
#: Pre-grasp distance back along the tool axis (metres).
PREGRASP = 0.08
#: Height a picked part is lifted by.
LIFT = 0.10
#: Distance a leg is held above its hole before it goes in (along the screw axis).
PRE_ALIGN = 0.06
#: Finger pads: half their width (tool y) and their length along the tool axis (metres).
PAD_HALF_WIDTH, PAD_LENGTH = 0.011, 0.0375
#: How far a closed gripper reaches ahead of the tool centre point when pushing.
PUSHER_REACH = 0.016
#: Free space below the lower finger needed beyond the bench edge to grasp an edge.
OVERHANG_MARGIN = 0.012
#: How far a leg packed in among others is slid lengthwise to free one end (metres).
SLIDE = 0.08
#: Flip plans compared for where they leave the part, and the band of horizontal distance
#: from the robot's base within which it reaches a hole well from above (metres).
FLIP_OPTIONS = 4
HOLE_REACH = (0.30, 0.70)
#: A push goes this much further than needed, and a shortfall this small needs no push.
PUSH_SLACK = 0.01
#: Margin kept from the joint limits of the last wrist joint when screwing (radians).
WRIST_MARGIN = 0.05
#: Clearance a pre-grasp pose must have (metres).
PRE_CLEARANCE = 0.002
#: A released part whose lowest point is this close above the bench settles onto it.
SETTLE = 0.006
#: Engagement of a screw tip in a hole: largest lateral offset and axis angle.
ENGAGE_LATERAL, ENGAGE_ANGLE = 0.004, math.radians(4.0)


class PrimitiveFailed(Exception):
    """The primitive was tried and failed; the message says why."""


class Unsupported(Exception):
    """This executor cannot perform the primitive; the message says why."""


@dataclass
class Site:
    position: np.ndarray
    axis: np.ndarray


def _frame(z, x) -> np.ndarray:
    """Rotation with z axis ``z`` and x axis ``x`` (made orthogonal to z)."""
    z = np.asarray(z, dtype=float) / np.linalg.norm(z)
    x = np.asarray(x, dtype=float)
    x = x - z * (x @ z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def _pose(R, p) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


class Skills:
    def __init__(self, motion: Motion, furniture: Furniture, source, T_world_camera, anchor):
        self.m, self.cell, self.kin = motion, motion.cell, motion.kin
        self.furniture = furniture
        self.source = source  # the pose source: parts -> {part: T_camera_part}
        self.T_world_camera = T_world_camera
        self.anchor = anchor
        self.base_belief: dict[str, np.ndarray] = {}  # part -> observed T_world_base at align
        self.engaged: dict[str, str] = {}  # part -> base it stands in
        self.part_belief: dict[str, np.ndarray] = {}  # part -> believed T_world_part
        self.grasp_kind: str | None = None
        self.T_tcp_held_belief: np.ndarray | None = None
        self.records: list[PrimitiveRecord] = []
        self.index = 0

    # ------------------------------------------------------------------ helpers

    def observe(self, part: str) -> np.ndarray:
        """``T_world_part`` as the setup camera sees it: the mean of the pose source's
        ``frames`` observations (positions averaged, orientations by the rotation mean). The
        source is told where the robot believes the part is, when it does (it holds it, or
        put it down), to tell identical parts and symmetric poses apart."""
        from scipy.spatial.transform import Rotation

        from .observe import ObservationFailed

        expected = self.expected(part)
        try:
            seen = [
                self.source.observe([part], expected, held=self.cell.grasped)
                for _ in range(getattr(self.source, "frames", FRAMES))
            ]
        except ObservationFailed as exc:
            raise PrimitiveFailed(str(exc)) from None
        poses = [self.T_world_camera @ frame[part] for frame in seen if part in frame]
        if not poses:
            raise PrimitiveFailed(f"the setup camera does not see {part}")
        T = np.eye(4)
        T[:3, 3] = np.mean([P[:3, 3] for P in poses], axis=0)
        T[:3, :3] = Rotation.from_matrix(np.array([P[:3, :3] for P in poses])).mean().as_matrix()
        return T

    def expected(self, part: str) -> dict[str, np.ndarray]:
        """``{part: T_world_part}`` where the robot believes ``part`` is: in its gripper, or
        where it last let go of it; empty when it has not moved the part."""
        if self.cell.grasped == part and self.T_tcp_held_belief is not None:
            return {part: self.kin.fk(self.cell.q_target) @ self.T_tcp_held_belief}
        if part in self.part_belief:
            return {part: self.part_belief[part]}
        return {}

    def believe(self, part: str, T_world_part) -> None:
        """The robot moved ``part`` to ``T_world_part``; the parts fixed to it moved along."""
        before = self.part_belief.get(part)
        if before is not None:
            moved = np.asarray(T_world_part) @ invert(before)
            for other in self.cell.group(part)[1:]:
                if other in self.part_belief:
                    self.part_belief[other] = moved @ self.part_belief[other]
        self.part_belief[part] = np.asarray(T_world_part, dtype=float)

    def observe_held(self) -> None:
        """Look at the held part again and update where it sits in the gripper."""
        part = self.cell.grasped
        T_world_part = self.observe(part)
        self.T_tcp_held_belief = invert(self.kin.fk(self.cell.q_target)) @ T_world_part

    def record(self, kind: str, part, executed: Executed | None, message=None, **extra):
        rec = PrimitiveRecord(
            kind=kind,
            status="success",
            part=part,
            index=self.index,
            message=message,
            planning_time=round(executed.planning_time, 4) if executed else None,
            path_length=round(executed.path_length, 4) if executed else None,
            duration=round(executed.duration, 4) if executed else None,
            tracking_error=round(executed.tracking_error, 6) if executed else None,
            contacts=sorted(executed.contacts) if executed else [],
            extra=extra,
        )
        self.records.append(rec)
        return rec

    def _motion(self, kind, part, fn, *args, **kwargs) -> Executed:
        try:
            executed = fn(*args, **kwargs)
        except MotionFailed as exc:
            raise PrimitiveFailed(f"{kind}: {exc}") from None
        self.record(kind, part, executed)
        return executed

    def _choose(self, candidates, kind: str, part: str, T_where=None):
        """Transit to the first candidate ``(q_pre, q_goal, data)``, nearest in joint space
        first, that a planned path reaches; returns that candidate."""
        if not candidates:
            where = f" at {_at(T_where)} m" if T_where is not None else ""
            raise PrimitiveFailed(
                f"no reachable, collision-free {kind} of {part}{where} (IK and collision "
                "checks rejected every candidate)"
            )
        q = self.cell.q_target
        weights = np.array([2.0, 2.0, 1.5, 1.0, 1.0, 0.5])
        candidates.sort(key=lambda c: float((np.abs(c[0] - q) * weights).sum()))
        reasons, failed = [], []
        for candidate in candidates:
            if len(failed) >= CANDIDATE_TRANSITS:
                break
            if any(np.abs(candidate[0] - f).max() < 0.5 for f in failed):
                continue  # like one that no path reached: try something else
            try:
                executed = self.m.transit(candidate[0])
            except MotionFailed as exc:
                reasons.append(str(exc))
                failed.append(candidate[0])
                continue
            self.record("transit", part, executed)
            return candidate
        raise PrimitiveFailed(f"transit to a {kind} of {part}: {reasons[0]}")

    def sites(self, part: str, name_prefix: str, T_world_part) -> dict[str, Site]:
        model = self.furniture.part(part).model
        out = {}
        for s in model.sites:
            if s.name.startswith(name_prefix):
                axis = np.asarray(T_world_part)[:3, :3] @ np.asarray(s.axis, dtype=float)
                out[s.name] = Site(
                    transform_points(T_world_part, [s.position])[0], axis / np.linalg.norm(axis)
                )
        return out

    def screw_in_hole(self, part: str, base: str) -> tuple[str, float, float, float]:
        """(hole, lateral offset, axis angle, depth) of ``part``'s screw against the nearest
        hole of ``base``, from the true poses."""
        poses = self.cell.poses
        screw = self.sites(part, "screw", poses[part]).get("screw")
        if screw is None:
            raise PrimitiveFailed(f"{part} has no screw site")
        best = None
        for name, hole in self.sites(base, "hole", poses[base]).items():
            into = -hole.axis  # the hole's axis points out of it
            offset = screw.position - hole.position
            depth = float(-(offset @ into))
            lateral = float(np.linalg.norm(offset - (offset @ into) * into))
            angle = float(np.arccos(np.clip(screw.axis @ into, -1.0, 1.0)))
            if best is None or lateral < best[1]:
                best = (name, lateral, angle, depth)
        if best is None:
            raise PrimitiveFailed(f"{base} has no holes")
        return best

    def anchored_world(self, prim: Primitive, base: str, fresh: bool) -> np.ndarray:
        """``T_world_target`` of an anchored target, through the base as observed (a fresh
        observation, or the one made when the part was aligned on it)."""
        if prim.anchor_target is None:
            if prim.target is None:
                raise PrimitiveFailed("the primitive has no target pose")
            return pose_to_matrix(prim.target)
        if fresh or base not in self.base_belief:
            self.base_belief[base] = self.observe(base)
        T_camera_base = invert(self.T_world_camera) @ self.base_belief[base]
        return interpret_pose(
            pose_to_matrix(prim.anchor_target), T_camera_base, self.T_world_camera
        )

    def require_free_gripper(self, part: str) -> None:
        if self.cell.held:
            raise PrimitiveFailed(f"the gripper holds {self.cell.grasped}, not {part}")

    def let_go(self, part: str, back: float = PREGRASP) -> None:
        """Open the fingers a little (not all the way: neighbours may be close), let the part
        settle, and back off: along the tool axis, else straight up, else by a planned move
        to either."""
        if self.T_tcp_held_belief is not None:
            self.believe(part, self.kin.fk(self.cell.q_target) @ self.T_tcp_held_belief)
            self.rest_belief(part)
        self.cell.open_gripper(max(0.0, self.cell.finger_angle() - RELEASE_OPENING))
        self.settle(part)
        self.grasp_kind, self.T_tcp_held_belief = None, None
        T_tcp = self.kin.fk(self.cell.q_target)
        T_back = T_tcp @ make_transform((0.0, 0.0, -back))
        T_up = T_tcp.copy()
        T_up[2, 3] += back
        reasons = []
        with self.m.allowing(gripper=self.cell.group(part), pairs=self._engaged_pairs()):
            for T in (T_back, T_up):
                try:
                    executed = self.m.line(T, slow=False)
                except MotionFailed as exc:
                    reasons.append(str(exc))
                    continue
                self.record("retreat", part, executed)
                return
            for T in (T_back, T_up):
                for q in self.kin.ik(T, near=self.cell.q_target)[:4]:
                    if not self.m.valid(q, 0.005):
                        continue
                    try:
                        executed = self.m.transit(q, clearance=0.005)
                    except MotionFailed as exc:
                        reasons.append(str(exc))
                        continue
                    self.record("retreat", part, executed)
                    return
        raise PrimitiveFailed(f"retreat from {part}: {reasons[0] if reasons else 'no IK'}")

    def rest_belief(self, part: str) -> None:
        """Where the robot believes a part it lets go of on the bench comes to rest: on the
        bench top (its believed lowest point, and its group's, moved onto it when within
        :data:`SETTLE` of it), as :meth:`settle` makes it do."""
        if part in self.engaged or part in self.cell.parent:
            return
        group = [x for x in self.cell.group(part) if x in self.part_belief]
        lowest = min(
            float(
                transform_points(self.part_belief[x], self.furniture.part(x).model.mesh.vertices)[
                    :, 2
                ].min()
            )
            for x in group
        )
        if abs(lowest) <= SETTLE:
            T = self.part_belief[part].copy()
            T[2, 3] -= lowest
            self.believe(part, T)

    def settle(self, part: str) -> None:
        """A released part not engaged in a hole drops onto the bench if it is just above it;
        one hanging in the air is an error."""
        if part in self.engaged or part in self.cell.parent:
            return
        lowest = min(
            float(
                transform_points(self.cell.poses[x], self.furniture.part(x).model.mesh.vertices)[
                    :, 2
                ].min()
            )  # noqa: E501
            for x in self.cell.group(part)
        )
        if lowest > SETTLE:
            raise PrimitiveFailed(
                f"{part} was let go {lowest * 1000:.0f} mm above the bench and would fall"
            )
        if lowest > 0.0:
            T = self.cell.poses[part].copy()
            T[2, 3] -= lowest
            self.cell.move_group(part, T)

    def _engaged_pairs(self):
        pairs = [(p, b) for p, b in self.engaged.items()]
        pairs += [(p, b) for p, b in self.cell.parent.items()]
        return pairs

    def close_on(self, part: str) -> None:
        """Close the gripper; hold ``part`` only when both fingers touch it."""
        angle = self.cell.close_gripper()
        left, right = self.cell.finger_contacts(part)
        if not (left and right):
            touching = "neither finger" if not (left or right) else "only one finger"
            self.cell.open_gripper()
            raise PrimitiveFailed(
                f"grasp failed: {touching} touches {part} (fingers closed to {angle:.2f} rad)"
            )
        self.cell.attach(part)
        self.m.sync()

    def preshape(self, width: float) -> None:
        """Open the fingers just wide enough for a part ``width`` across (2.5 mm each side):
        a fully open 2F-85 would not fit between legs lying side by side."""
        angle = finger_angle_for(width + 2 * PRESHAPE_MARGIN)
        if abs(self.cell.finger_angle() - angle) > 0.005 or self.cell.held:
            self.cell.open_gripper(angle)
        self.m.sync()

    def _grasp_candidates(self, part, T_world_part, grasps, check_goal=True):
        """``(q_pre, q_grasp, T_part_tcp)`` for each grasp the arm reaches without contact."""
        out = []
        self.m.sync()
        for T_part_tcp in grasps:
            T_grasp = T_world_part @ T_part_tcp
            T_pre = T_grasp @ make_transform((0.0, 0.0, -PREGRASP))
            for q_pre in self.kin.ik(T_pre, near=self.cell.q_target)[:4]:
                if not self.m.valid(q_pre, PRE_CLEARANCE):
                    continue
                try:
                    path = self.m.cartesian(cartesian_poses(T_pre, T_grasp), q_start=q_pre)
                except MotionFailed:
                    continue
                with self.m.allowing(gripper=self.cell.group(part) if check_goal else ()):
                    if not all(self.m.valid(q, APPROACH_MARGIN) for q in path[1:-1]):
                        continue
                    if not self.m.valid(path[-1]):
                        continue
                out.append((q_pre, path[-1], T_part_tcp))
        return out

    def grasp(self, part: str, T_world_part, grasps, kind: str) -> None:
        """Transit to a pre-grasp, approach, close, check."""
        self.preshape(self.grip_width(part, kind))
        candidates = self._grasp_candidates(part, T_world_part, grasps)
        q_pre, q_grasp, T_part_tcp = self._choose(candidates, f"{kind} grasp", part, T_world_part)
        T_grasp = T_world_part @ T_part_tcp
        with self.m.allowing(gripper=self.cell.group(part)):
            self._motion("approach", part, self.m.line, T_grasp)
        self.close_on(part)
        self.grasp_kind = kind
        self.T_tcp_held_belief = invert(T_part_tcp)
        self.record("grasp", part, None, grasp=kind)

    def grip_width(self, part: str, kind: str) -> float:
        """What the fingers close across: the leg's section, the slab's thickness."""
        sx, sy, sz = self.furniture.part(part).model.size
        return sz if kind == "edge" else min(sx, sy)

    # ------------------------------------------------------------------ grasp sets

    def side_grasps(self, part: str, T_world_part) -> list[np.ndarray]:
        """Top-down grasps of a lying leg: the tool along the local axis that points down."""
        R = np.asarray(T_world_part)[:3, :3]
        axes = [np.array(v, float) for v in ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0))]
        down = max(axes, key=lambda a: -(R @ a)[2])
        other = np.cross((0.0, 0.0, 1.0), down)
        _, _, length = self.furniture.part(part).model.size
        out = []
        for along in (0.5, 0.4, 0.6, 0.3, 0.7, 0.2, 0.8, 0.12, 0.88, 0.04, 0.96):
            for sign in (1.0, -1.0):
                z_tcp = -along * (length - 0.03)
                position = np.array([0.0, 0.0, z_tcp]) - down * 0.01
                out.append(_pose(_frame(down, sign * other), position))
        return out

    def axial_grasps(self, part: str) -> list[np.ndarray]:
        """Grasps at the leg's upper end, the tool along its axis, a quarter turn apart."""
        _, _, length = self.furniture.part(part).model.size
        z_tcp = -(length - 0.03) + 0.02
        out = []
        for k in range(4):
            x = rotation_transform((0, 0, 1), k * math.pi / 2)[:3, 0]
            out.append(_pose(_frame((0.0, 0.0, 1.0), x), (0.0, 0.0, z_tcp)))
        return out

    # ------------------------------------------------------------------ primitives

    def pick(self, prim: Primitive) -> None:
        part = prim.part
        if self.cell.grasped == part:
            return
        self.require_free_gripper(part)
        if part in self.engaged or part in self.cell.parent:
            raise Unsupported(f"taking {part} out of the hole it is screwed into")
        T_obs = self.observe(part)
        try:
            self.grasp(part, T_obs, self.side_grasps(part, T_obs), "side")
        except PrimitiveFailed as exc:
            if "no reachable" not in str(exc):
                raise
            # packed in among its neighbours: slide it lengthwise, towards the robot, until
            # its end sticks out, and grasp it there
            axis = T_obs[:3, 2].copy()
            axis[2] = 0.0
            towards = self.kin.T_world_urbase[:3, 3] - T_obs[:3, 3]
            if axis @ towards < 0:
                axis = -axis
            try:
                self._push(part, axis[:2], SLIDE)
            except PrimitiveFailed as slide:
                raise PrimitiveFailed(f"{exc}; sliding it free failed too: {slide}") from None
            T_obs = self.observe(part)
            self.grasp(part, T_obs, self.side_grasps(part, T_obs), "side")
        T = self.kin.fk(self.cell.q_target)
        T[2, 3] += LIFT
        with self.m.allowing(pairs=[(part, "bench")]):
            self._line_or_transit("lift", part, T)

    def place(self, prim: Primitive) -> None:
        part = prim.part
        if self.cell.grasped != part:
            raise PrimitiveFailed(f"{part} is not in the gripper")
        T_goal = pose_to_matrix(prim.target)
        T_tcp = T_goal @ invert(self.T_tcp_held_belief)
        T_pre = T_tcp.copy()
        T_pre[2, 3] += PREGRASP
        self._reach(part, T_pre, T_tcp, "lower", pairs=[(part, "bench")])
        self.let_go(part)

    def _line_or_transit(self, kind: str, part: str, T_goal) -> None:
        """A straight move to ``T_goal``; where the straight line cannot be followed (an IK
        branch change, a contact), a planned transit to the pose instead."""
        try:
            executed = self.m.line(T_goal, slow=False)
        except MotionFailed as exc:
            reason = str(exc)
            for q in self.kin.ik(T_goal, near=self.cell.q_target)[:4]:
                if not self.m.valid(q, 0.005):
                    continue
                try:
                    executed = self.m.transit(q, clearance=0.005)
                except MotionFailed as again:
                    reason = str(again)
                    continue
                break
            else:
                raise PrimitiveFailed(f"{kind}: {reason}") from None
        self.record(kind, part, executed)

    def _line_from(self, T_pre, T_goal, gripper=(), pairs=(), near=None, sync=True):
        """IK solutions at ``T_pre`` from which the straight move to ``T_goal`` is free,
        nearest first: [(q_pre, path)]."""
        if sync:
            self.m.sync()
        out = []
        near = self.cell.q_target if near is None else near
        for q_pre in self.kin.ik(T_pre, near=near):
            if not self.m.valid(q_pre, 0.005):
                continue
            try:
                path = self.m.cartesian(cartesian_poses(T_pre, T_goal), q_start=q_pre)
            except MotionFailed:
                continue
            with self.m.allowing(gripper=gripper, pairs=pairs):
                if all(self.m.valid(q) for q in path[1:]):
                    out.append((q_pre, path))
        return out

    def _reach(self, part, T_pre, T_goal, what: str, gripper=(), pairs=(), slow=True):
        """Transit to ``T_pre``, then move straight to ``T_goal``."""
        options = self._line_from(T_pre, T_goal, gripper, pairs)
        if not options:
            raise PrimitiveFailed(
                f"no collision-free way to {what} {part}: nothing reaches {_at(T_pre)} and "
                f"moves straight on to {_at(T_goal)}"
            )
        self._choose([(q, path[-1], None) for q, path in options], what, part, T_pre)
        with self.m.allowing(gripper=gripper, pairs=pairs):
            self._motion(what, part, self.m.line, T_goal, slow=slow)

    def align(self, prim: Primitive) -> None:
        part, base = prim.part, prim.base
        if self.cell.grasped != part:
            raise PrimitiveFailed(f"{part} is not in the gripper (pick it up first)")
        T_aligned = self.anchored_world(prim, base, fresh=True)
        self.observe_held()
        T_part_tcp = invert(self.T_tcp_held_belief)
        candidates = []
        self.m.sync()
        for k in range(12):  # the thread catches wherever the leg is turned: any yaw will do
            T_k = T_aligned @ rotation_transform((0, 0, 1), k * math.pi / 6)
            T_tcp = T_k @ T_part_tcp
            T_pre = T_k @ make_transform((0.0, 0.0, -PRE_ALIGN)) @ T_part_tcp
            for q_pre in self.kin.ik(T_pre, near=self.cell.q_target)[:3]:
                if not self.m.valid(q_pre, 0.005):
                    continue
                try:
                    path = self.m.cartesian(cartesian_poses(T_pre, T_tcp), q_start=q_pre)
                except MotionFailed:
                    continue
                with self.m.allowing(pairs=[(part, base)]):
                    if all(self.m.valid(q) for q in path[1:]):
                        candidates.append((q_pre, path[-1], T_tcp))
                        break
        q_pre, _, T_tcp = self._choose(candidates, "alignment", f"{part} on {base}", T_aligned)
        with self.m.allowing(pairs=[(part, base)]):
            self._motion("insert", part, self.m.line, T_tcp)
        hole, lateral, angle, depth = self.screw_in_hole(part, base)
        if lateral > ENGAGE_LATERAL or angle > ENGAGE_ANGLE:
            raise PrimitiveFailed(
                f"the screw of {part} missed {hole} of {base} by {lateral * 1000:.1f} mm and "
                f"{math.degrees(angle):.1f} deg (it engages within {ENGAGE_LATERAL * 1000:.0f} "
                f"mm and {math.degrees(ENGAGE_ANGLE):.0f} deg)"
            )
        self.engaged[part] = base
        self.m.world.fixed_pairs.add(frozenset((part, base)))
        self.part_belief[part] = self.kin.fk(self.cell.q_target) @ self.T_tcp_held_belief
        self.let_go(part)
        self.record("release", part, None, hole=hole, lateral=round(lateral, 6))

    def regrasp(self, prim: Primitive) -> None:
        part = prim.part
        if self.cell.grasped == part:
            self.part_belief[part] = self.kin.fk(self.cell.q_target) @ self.T_tcp_held_belief
            self.let_go(part, back=0.04)
            self.record("release", part, None)

    def grasp_primitive(self, prim: Primitive) -> None:
        """``grasp`` in a program: the axial grasp a screw needs. It is made at the start of
        the next ``screw``, which knows how far the wrist will turn and so which of the four
        grasps leaves it room; here the part is only checked to stand in its hole."""
        if prim.part not in self.engaged and prim.part not in self.cell.parent:
            raise PrimitiveFailed(f"{prim.part} does not stand in a hole to be grasped at its top")

    def _axial_grasp(self, part: str, turns: float) -> None:
        """Grasp the standing leg at its top so the wrist can turn it by ``turns``."""
        self.require_free_gripper(part)
        self.preshape(self.grip_width(part, "axial"))
        T_obs = self.observe(part)
        self.part_belief[part] = T_obs
        need = 2.0 * math.pi * turns
        lo, hi = self.kin.lower[5] + WRIST_MARGIN, self.kin.upper[5] - WRIST_MARGIN
        candidates = []
        self.m.sync()
        for T_part_tcp in self.axial_grasps(part):
            T_grasp = T_obs @ T_part_tcp
            T_pre = T_grasp @ make_transform((0.0, 0.0, -PREGRASP))
            for q_pre in self.kin.ik(T_pre, near=self.cell.q_target)[:4]:
                for shift in (-2.0 * math.pi, 0.0, 2.0 * math.pi):
                    q = q_pre.copy()
                    q[5] += shift
                    if not (lo <= q[5] and q[5] + need <= hi):
                        continue
                    if not self.m.valid(q, PRE_CLEARANCE):
                        continue
                    try:
                        path = self.m.cartesian(cartesian_poses(T_pre, T_grasp), q_start=q)
                    except MotionFailed:
                        continue
                    with self.m.allowing(gripper=[part], pairs=self._engaged_pairs()):
                        if all(self.m.valid(x) for x in path[1:]):
                            candidates.append((q, path[-1], T_part_tcp))
        q_pre, _, T_part_tcp = self._choose(candidates, "axial grasp", part, T_obs)
        with self.m.allowing(gripper=[part], pairs=self._engaged_pairs()):
            self._motion("approach", part, self.m.line, T_obs @ T_part_tcp)
        self.close_on(part)
        self.grasp_kind = "axial"
        self.T_tcp_held_belief = invert(T_part_tcp)
        self.record("grasp", part, None, grasp="axial")

    def screw(self, prim: Primitive) -> None:
        part, base = prim.part, prim.base
        if part not in self.engaged:
            raise PrimitiveFailed(f"{part} is not aligned on {base}")
        turns = float(prim.params.get("turns", 0.0))
        final = bool(prim.params.get("final", False))
        if final:
            turns += 0.5  # the last chunk may need up to half a turn more to end at the yaw
        if self.cell.grasped != part or self.grasp_kind != "axial":
            if self.cell.grasped == part:
                self.regrasp(prim)
            self._axial_grasp(part, turns)
        T_part = self.kin.fk(self.cell.q_target) @ self.T_tcp_held_belief
        T_part_tcp = invert(self.T_tcp_held_belief)
        if final:
            T_goal = self.anchored_world(prim, base, fresh=False)
            # the turn that brings the part's yaw onto the goal's, nearest the nominal turns
            R_rel = T_part[:3, :3].T @ T_goal[:3, :3]
            yaw = math.atan2(R_rel[1, 0], R_rel[0, 0])
            nominal = 2.0 * math.pi * float(prim.params.get("turns", 0.0))
            phi = yaw + 2.0 * math.pi * round((nominal - yaw) / (2.0 * math.pi))
            T_end = T_goal
        else:
            phi = 2.0 * math.pi * turns
            advance = float(prim.params.get("advance", 0.0))
            T_end = T_part @ make_transform((0.0, 0.0, advance))
        n = max(2, int(math.ceil(abs(phi) / math.radians(3.0))))
        poses = []
        for i in range(1, n + 1):
            s = i / n
            T = T_part.copy()
            T[:3, 3] = (1 - s) * T_part[:3, 3] + s * T_end[:3, 3]
            T[:3, :3] = T_part[:3, :3] @ rotation_transform((0, 0, 1), phi * s)[:3, :3]
            poses.append(T @ T_part_tcp)
        if final:
            poses[-1] = T_end @ T_part_tcp
        with self.m.allowing(gripper=[part], pairs=self._engaged_pairs()):
            executed = self._motion("screw", part, self.m.along, poses)
        self.part_belief[part] = self.kin.fk(self.cell.q_target) @ self.T_tcp_held_belief
        self.records[-1].extra.update(
            turns=round(phi / (2 * math.pi), 4), wrist=round(float(self.cell.q_target[5]), 4)
        )
        del executed

    def tighten(self, prim: Primitive) -> None:
        part, base = prim.part, prim.base
        hole, lateral, angle, depth = self.screw_in_hole(part, base)
        tolerance = prim.params.get("tolerance", {})
        tol_position = float(tolerance.get("position", 0.004))
        tol_rotation = float(tolerance.get("rotation", math.radians(3.0)))
        off = max(lateral, abs(depth))
        if off > tol_position or angle > tol_rotation:
            raise PrimitiveFailed(
                f"{part} ended {off * 1000:.1f} mm and {math.degrees(angle):.1f} deg from "
                f"{hole} of {base} (tolerance {tol_position * 1000:.0f} mm, "
                f"{math.degrees(tol_rotation):.0f} deg); not fixed"
            )
        self.cell.fix(part, base)
        self.engaged.pop(part, None)
        self.m.world.fixed_pairs.add(frozenset((part, base)))
        self.record(
            "tighten", part, None, hole=hole, lateral=round(lateral, 6), depth=round(depth, 6)
        )
        if self.cell.grasped == part:
            self.let_go(part, back=0.06)
            self.record("release", part, None)

    # ------------------------------------------------------------------ flip and push

    def _push_poses(self, part: str, T_world_part, direction_xy, distance: float):
        """(T_start, T_end) of the tool centre point pushing ``part`` by ``distance``: the
        closed fingers just behind the face opposite ``direction_xy``, 3 cm above the part's
        bottom."""
        d = np.array([direction_xy[0], direction_xy[1], 0.0], dtype=float)
        d /= np.linalg.norm(d)
        vertices = transform_points(T_world_part, self.furniture.part(part).model.mesh.vertices)
        behind = float((vertices @ d).min())
        centre = vertices.mean(axis=0)
        face = centre + d * (behind - centre @ d)
        start = face - d * (PUSHER_REACH + 0.03)
        start[2] = float(vertices[:, 2].min()) + 0.03
        T_start = _pose(_frame((0.0, 0.0, -1.0), np.cross(d, (0.0, 0.0, 1.0))), start)
        T_end = T_start.copy()
        T_end[:3, 3] += d * (distance + 0.03)
        return T_start, T_end

    def _push(self, part: str, direction_xy, distance: float) -> None:
        """Slide ``part`` along the bench by ``distance`` with the closed gripper."""
        if distance <= 0:
            return
        self.require_free_gripper(part)
        T_obs = self.observe(part)
        d = np.array([direction_xy[0], direction_xy[1], 0.0], dtype=float)
        d /= np.linalg.norm(d)
        T_start, T_end = self._push_poses(part, T_obs, d[:2], distance)
        T_above = T_start.copy()
        T_above[2, 3] += 0.12
        self.cell.close_gripper(120)
        self._reach(part, T_above, T_start, "approach", slow=False)
        face = T_start[:3, 3] @ d + PUSHER_REACH + 0.03
        contact = face - PUSHER_REACH
        with self.m.allowing(gripper=self.cell.group(part), pairs=[(part, "bench")]):
            try:
                executed = self.m.line(T_end, pushing=(part, d[:2], contact))
            except MotionFailed as exc:
                raise PrimitiveFailed(f"push: {exc}") from None
        self.record("push", part, executed, distance=round(distance, 4))
        self.believe(part, make_transform(np.append(d[:2] * distance, 0.0)) @ T_obs)
        T_up = self.kin.fk(self.cell.q_target)
        T_up[2, 3] += 0.12
        with self.m.allowing(gripper=self.cell.group(part)):
            self._motion("retreat", part, self.m.line, T_up, slow=False)
        self.cell.open_gripper()

    def push(self, prim: Primitive) -> None:
        shift = np.asarray(prim.params.get("displacement", (0.0, 0.0, 0.0)), dtype=float)
        self._push(prim.part, shift[:2], float(np.linalg.norm(shift[:2])))

    def _bench_edges(self):
        """The bench's edges: (outward normal in xy, its distance from the centre)."""
        sx, sy, _ = self.m.world_bench
        return [
            (np.array([1.0, 0.0]), sx / 2),
            (np.array([-1.0, 0.0]), sx / 2),
            (np.array([0.0, 1.0]), sy / 2),
            (np.array([0.0, -1.0]), sy / 2),
        ]

    def _edge_grasps(self, part: str) -> list[np.ndarray]:
        """``T_top_tcp`` of grasps on the slab's edges: the tool in the slab's plane pointing
        in (straight or turned up to 45 degrees), at the middle of an edge or off it, the
        fingers across the thickness."""
        sx, sy, _ = self.furniture.part(part).model.size
        out = []
        for n, extent, along in (
            ((1, 0, 0), sx, sy),
            ((-1, 0, 0), sx, sy),
            ((0, 1, 0), sy, sx),
            ((0, -1, 0), sy, sx),
        ):
            n = np.asarray(n, dtype=float)
            t = np.cross((0.0, 0.0, 1.0), n)
            for offset in (0.0, -0.25 * along, 0.25 * along):
                for yaw in (0.0, math.pi / 4, -math.pi / 4, math.pi / 8, -math.pi / 8):
                    into = -(rotation_transform((0, 0, 1), yaw)[:3, :3] @ n)
                    position = n * (extent / 2 - PAD_LENGTH / 2 - 0.002) + t * offset
                    for up in (1.0, -1.0):
                        out.append(_pose(_frame(into, (0.0, 0.0, up)), position))
        return out

    def _overhang_needed(self, T_world_top, T_top_tcp, outward, offset) -> float:
        """How far the slab must move along ``outward`` for the lower finger of this grasp to
        be clear of the bench edge at ``offset`` (negative: it already is)."""
        T_world_tcp = T_world_top @ T_top_tcp
        below = -1.0 if (T_world_tcp[:3, 0] @ (0, 0, 1)) > 0 else 1.0  # lower finger side
        corners = []
        for y in (-1.0, 1.0):
            for z in (-PAD_LENGTH / 2 - 0.01, PAD_LENGTH / 2 + 0.004):
                local = (below * 0.05, y * (PAD_HALF_WIDTH + 0.006), z)
                corners.append(transform_points(T_world_tcp, [local])[0][:2])
        return offset + OVERHANG_MARGIN - float((np.asarray(corners) @ outward).min())

    def flip(self, prim: Primitive) -> None:
        part = prim.part
        self.require_free_gripper(part)
        T_obs = self.observe(part)
        for _ in range(3):
            self.preshape(self.grip_width(part, "edge"))
            outward, need, T_top_tcp, plan = self._flip_choice(part, T_obs)
            if need <= PUSH_SLACK:
                break
            self._push(part, outward, need + PUSH_SLACK)
            self.records[-3].extra["direction"] = [round(float(v), 3) for v in outward]
            T_obs = self.observe(part)
        else:
            raise PrimitiveFailed(f"{part} still does not overhang the bench after 3 pushes")
        q_pre, q_grasp, lift, q_turned, place = plan
        group = self.cell.group(part)
        self.preshape(self.grip_width(part, "edge"))
        self._motion("transit", part, self.m.transit, q_pre)
        with self.m.allowing(gripper=group):
            self._motion("approach", part, self.m.line, T_obs @ T_top_tcp)
        self.close_on(part)
        self.grasp_kind, self.T_tcp_held_belief = "edge", invert(T_top_tcp)
        self.record("grasp", part, None, grasp="edge")
        with self.m.allowing(pairs=[(x, "bench") for x in group]):
            self._motion("lift", part, self.m.line, lift[0])
        self._motion("lift", part, self.m.line, lift[1], slow=False)
        self._motion("flip", part, self.m.transit, q_turned, 0.005)
        self._motion("lower", part, self.m.line, place[0], slow=False)
        self._motion("lower", part, self.m.line, place[1])
        self.let_go(part)

    def _flip_choice(self, part: str, T_obs):
        """(push direction, push distance, T_top_tcp, flip plan): of the first few plans that
        work (the bench edge nearest the robot first, then the shortest push), the one that
        leaves the part's holes best within reach; ``Unsupported`` when no edge grasp lets
        the arm turn the part over."""
        options = []
        for T_top_tcp in self._edge_grasps(part):
            for outward, offset in self._bench_edges():
                need = self._overhang_needed(T_obs, T_top_tcp, outward, offset)
                if need < 0.30:
                    options.append(
                        (max(need, 0.0) + (0.005 if need > 0 else 0.0), outward, T_top_tcp)
                    )
        # the bench edge nearest the robot first: the part then ends up within easy reach
        base = self.kin.T_world_urbase[:2, 3]
        options.sort(key=lambda o: (-round(float(base @ o[1]), 3), o[0]))
        group = self.cell.group(part)
        tried, feasible = 0, []
        self.m.sync()
        for need, outward, T_top_tcp in options:
            shift = make_transform(np.append(outward * need, 0.0))
            T_after = shift @ T_obs
            if need > 0 and not self._can_push(part, outward, need):
                continue
            tried += 1
            saved = {x: self.cell.poses[x] for x in group}
            for x in group:
                self.m.world.set_part_pose(x, shift @ saved[x])
            try:
                plan = self._flip_plan(part, T_after, T_top_tcp, sync=False)
            except Unsupported:
                continue
            finally:
                for x in group:
                    self.m.world.set_part_pose(x, saved[x])
            # how well the arm will reach the part's holes where the flip puts it down
            score = self._hole_reach(part, plan[4][1] @ invert(T_top_tcp))
            feasible.append((score, len(feasible), (outward, need, T_top_tcp, plan)))
            if score == 0.0 or len(feasible) >= FLIP_OPTIONS:
                break
        if feasible:
            return min(feasible, key=lambda f: (f[0], f[1]))[2]
        what = "the assembled table" if len(group) > 1 else part
        raise Unsupported(
            f"turning {what} over: none of {tried} edge grasps (after pushing it over a bench "
            "edge) lets the arm lift it and turn it"
        )

    def _hole_reach(self, part: str, T_world_part) -> float:
        """How far the part's holes would lie outside the band the arm reaches them well
        from above (:data:`HOLE_REACH`, horizontal distance from its base axis); 0 when all
        lie inside."""
        base = self.kin.T_world_urbase[:2, 3]
        near, far = HOLE_REACH
        score = 0.0
        for hole in self.sites(part, "hole", T_world_part).values():
            d = float(np.linalg.norm(hole.position[:2] - base))
            score += max(0.0, near - d) + max(0.0, d - far)
        return score

    def _can_push(self, part: str, outward, distance: float) -> bool:
        """Whether the arm reaches the push's start and end (IK only)."""
        T_start, T_end = self._push_poses(part, self.cell.poses[part], outward, distance)
        return bool(self.kin.ik(T_start)) and bool(self.kin.ik(T_end))

    def _flip_plan(self, part, T_obs, T_top_tcp, sync: bool = True):
        """(q_pre, q_grasp, lift poses, q_turned, place poses) of a flip the arm can make,
        checked on the planning world with the part held as it will be; ``Unsupported`` when
        there is none."""
        group = self.cell.group(part)
        T_grasp = T_obs @ T_top_tcp
        T_tcp_world = invert(T_grasp)
        T_top_now = self.m.world.poses[part]
        held = {x: T_tcp_world @ T_obs @ invert(T_top_now) @ self.m.world.poses[x] for x in group}
        radius = 0.0
        for x in group:
            pts = transform_points(held[x], self.furniture.part(x).model.mesh.vertices)
            radius = max(radius, float(np.linalg.norm(pts[:, :2], axis=1).max()))
        T_lift = T_grasp.copy()
        T_lift[2, 3] = radius + 0.05
        T_pre = T_grasp @ make_transform((0.0, 0.0, -PREGRASP))
        world = self.m.world
        if sync:
            self.m.sync()
        options = self._line_from(T_pre, T_grasp, gripper=group, sync=False)
        saved = {x: world.poses[x].copy() for x in group}
        try:
            world.hold(held)
            for q_pre, approach in options:
                plan = self._flip_branch(held, approach[-1], T_grasp, T_lift)
                if plan is not None:
                    return (q_pre, approach[-1], *plan)
        finally:
            world.release()
            for x in group:
                world.set_part_pose(x, saved[x])
        raise Unsupported(f"no flip from this grasp (sweep radius {radius:.2f} m)")

    def _flip_branch(self, held, q_grasp, T_grasp, T_lift):
        """(lift poses, q_turned, place poses) from one grasp configuration, or None.
        ``held``: part -> ``T_tcp_part`` of the group as it will be held. The part is lifted
        3 cm straight up, then to the turning height, over the bench by 0, 10 or 20 cm."""
        m = self.m
        inward = np.array([T_grasp[0, 2], T_grasp[1, 2], 0.0])
        inward /= max(np.linalg.norm(inward), 1e-9)
        T_up = T_lift.copy()  # straight up first: the lower finger clears the bench's edge
        try:
            first = m.cartesian(cartesian_poses(T_grasp, T_up), q_start=q_grasp)
        except MotionFailed:
            return None
        with m.allowing(pairs=[(x, "bench") for x in held]):
            if not all(m.valid(q) for q in first[:4]):
                return None
        if not all(m.valid(q) for q in first[4:]):
            return None
        for over in (0.0, 0.1, 0.2):
            T_high = T_lift.copy()
            T_high[:3, 3] += inward * over
            try:
                second = m.cartesian(cartesian_poses(T_up, T_high), q_start=first[-1])
            except MotionFailed:
                continue
            if not all(m.valid(q) for q in second[1:]):
                continue
            q_lift = second[-1]
            for turn in (math.pi, -math.pi):
                q_turned = q_lift.copy()
                q_turned[5] += turn
                if not (self.kin.lower[5] <= q_turned[5] <= self.kin.upper[5]):
                    continue
                if not m.valid(q_turned, 0.005):
                    continue
                T_turned = self.kin.fk(q_turned)
                for T_place in self._flip_places(held, T_turned, -over):
                    T_above = T_place.copy()  # across at the turning height, then down
                    T_above[2, 3] = T_turned[2, 3]
                    poses = cartesian_poses(T_turned, T_above) + cartesian_poses(T_above, T_place)
                    try:
                        down = m.cartesian(poses, q_start=q_turned)
                    except MotionFailed:
                        continue
                    if all(m.valid(q) for q in down[1:]):
                        return [T_up, T_high], q_turned, [T_above, T_place]
        return None

    def _flip_places(self, held, T_turned, back: float):
        """Tool poses that put the turned group down stably on the bench: its lowest point
        2 mm above it, its centre of mass over the part of its footprint that rests on the
        bench; shifted along the tool axis, those nearest ``back`` (where it was) first."""
        sx, sy, _ = self.m.world_bench
        clouds = {
            x: transform_points(T_turned @ T, self.furniture.part(x).model.mesh.vertices)
            for x, T in held.items()
        }
        pts = np.vstack(list(clouds.values()))
        masses = np.array([self.cell.masses[x] for x in clouds])
        centroids = np.array([c.mean(axis=0) for c in clouds.values()])
        com = (centroids * masses[:, None]).sum(axis=0) / max(masses.sum(), 1e-9)
        lowest = float(pts[:, 2].min())
        inward = np.array([T_turned[0, 2], T_turned[1, 2], 0.0])
        inward /= max(np.linalg.norm(inward), 1e-9)
        shifts = sorted(np.arange(-0.30, 0.301, 0.02), key=lambda v: abs(v - back))
        bench = np.array(
            [[-sx / 2, -sy / 2], [sx / 2, -sy / 2], [sx / 2, sy / 2], [-sx / 2, sy / 2]]
        )
        out = []
        for along in shifts:
            shift = inward * along
            shift[2] = 0.002 - lowest
            feet = pts[pts[:, 2] < lowest + 0.005][:, :2] + shift[:2]
            if _supported(com[:2] + shift[:2], feet, bench, margin=0.03):
                T = T_turned.copy()
                T[:3, 3] += shift
                out.append(T)
            if len(out) >= 4:
                break
        return out

    def rotate(self, prim: Primitive) -> None:
        raise Unsupported("turning a part about the vertical is not one of its skills yet")

    def insert(self, prim: Primitive) -> None:
        part = prim.part
        if self.cell.grasped != part:
            raise PrimitiveFailed(f"{part} is not in the gripper")
        T_goal = (
            self.anchored_world(prim, prim.base, fresh=True)
            if prim.base
            else pose_to_matrix(prim.target)
        )
        T_tcp = T_goal @ invert(self.T_tcp_held_belief)
        T_pre = T_tcp.copy()
        T_pre[2, 3] += PRE_ALIGN
        pairs = [(part, prim.base)] if prim.base else []
        self._reach(part, T_pre, T_tcp, "insert", pairs=pairs)

    def attach(self, prim: Primitive) -> None:
        part, base = prim.part, prim.base
        T_goal = self.anchored_world(prim, base, fresh=False)
        position = float(np.linalg.norm(self.cell.poses[part][:3, 3] - T_goal[:3, 3]))
        rotation = rotation_angle(self.cell.poses[part], T_goal)
        tolerance = prim.params.get("tolerance", {})
        if position > float(tolerance.get("position", 0.004)) or rotation > float(
            tolerance.get("rotation", math.radians(3.0))
        ):
            raise PrimitiveFailed(
                f"{part} ended {position * 1000:.1f} mm and {math.degrees(rotation):.1f} deg "
                "from its target; not fixed"
            )
        self.cell.fix(part, base)
        self.m.world.fixed_pairs.add(frozenset((part, base)))
        self.let_go(part)


def _clip(polygon: np.ndarray, clipper: np.ndarray) -> np.ndarray:
    """Sutherland-Hodgman: ``polygon`` clipped to the convex, counter-clockwise ``clipper``."""
    out = list(polygon)
    for a, b in zip(clipper, np.roll(clipper, -1, axis=0), strict=True):
        points, out = out, []
        for i, p in enumerate(points):
            q = points[i - 1]
            if _left_of(p, a, b):
                if not _left_of(q, a, b):
                    out.append(_cross_point(q, p, a, b))
                out.append(p)
            elif _left_of(q, a, b):
                out.append(_cross_point(q, p, a, b))
        if not out:
            break
    return np.asarray(out)


def _left_of(p, a, b) -> bool:
    return (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) >= 0


def _cross_point(p, q, a, b) -> np.ndarray:
    d1, d2 = q - p, b - a
    t = ((a[0] - p[0]) * d2[1] - (a[1] - p[1]) * d2[0]) / (d1[0] * d2[1] - d1[1] * d2[0])
    return p + t * d1


def _supported(com, feet, bench, margin: float) -> bool:
    """Whether the centre of mass ``com`` lies over the part of the footprint (the hull of
    ``feet``) that rests on the ``bench`` polygon, ``margin`` inside its edges."""
    from scipy.spatial import ConvexHull, QhullError

    try:
        hull = feet[ConvexHull(feet).vertices]
    except (QhullError, ValueError):
        return False
    resting = _clip(hull, bench)
    return len(resting) >= 3 and _inside_hull(com, resting, margin)


def _inside_hull(point, points, margin: float) -> bool:
    """Whether ``point`` lies inside the convex hull of ``points`` (2-D), at least ``margin``
    from its edges."""
    from scipy.spatial import ConvexHull, QhullError

    try:
        hull = ConvexHull(points)
    except (QhullError, ValueError):
        return False
    # each facet: normal . x + offset <= 0 inside, with a unit normal
    return bool(np.all(hull.equations[:, :2] @ point + hull.equations[:, 2] <= -margin))


def _at(T) -> str:
    x, y, z = matrix_to_pose(T, "world", 3).position
    return f"({x:.3f}, {y:.3f}, {z:.3f})"
