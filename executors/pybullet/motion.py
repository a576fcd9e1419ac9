"""Moving the arm: joint-space transit through the planner, Cartesian paths through IK, both
retimed by TOPP-RA, re-checked, and executed in the cell.

Transit moves keep a clearance from everything (1.5 cm) except near their start and goal,
where the gripper is close to a part by design; approach, insertion and screwing moves allow
the contacts they make (the gripper with the part it grasps, a leg with the table top).
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from ...geometry import interpolate, rotation_angle
from .cell import Cell
from .collision import CollisionWorld
from .kinematics import Kinematics
from .planner import Planner, edge_valid, path_length
from .robot_model import ACCELERATION_LIMIT, VELOCITY_LIMIT
from .timing import DENSIFY, Trajectory, retime, retime_segments

#: Clearance kept on transit moves (metres), and on a last try when that finds no path.
TRANSIT_CLEARANCE = 0.015
TIGHT_CLEARANCE = 0.005
#: Within this joint distance (rad, largest joint) of a transit's start or goal only a small
#: clearance is asked for (the gripper is near a part there by design).
NEAR_ENDS = 0.15
NEAR_CLEARANCE = 0.004
#: Cartesian paths: largest step of the tool centre point between IK points.
CARTESIAN_STEP = 0.005  # metres
CARTESIAN_TURN = math.radians(3.0)
#: Largest joint jump between consecutive IK points of a Cartesian path (a branch change).
IK_JUMP = 0.35
#: Speed scale of slow moves (approach, insertion, screwing).
SLOW = 0.25
#: Wall-clock safety net of one planner query (seconds); the budget is in samples.
PLAN_TIME = 30.0


class MotionFailed(Exception):
    """A motion could not be planned or executed; the message says why."""


@dataclass
class Executed:
    """What a motion measured, for the trace."""

    planning_time: float = 0.0
    path_length: float = 0.0
    duration: float = 0.0
    tracking_error: float = 0.0
    contacts: set[str] = field(default_factory=set)
    straight: bool = False

    def add(self, other: Executed) -> None:
        self.planning_time += other.planning_time
        self.path_length += other.path_length
        self.duration += other.duration
        self.tracking_error = max(self.tracking_error, other.tracking_error)
        self.contacts |= other.contacts


class Motion:
    def __init__(
        self,
        cell: Cell,
        world: CollisionWorld,
        kinematics: Kinematics,
        planner: Planner,
        seed: int,
    ) -> None:
        self.cell, self.world, self.kin, self.planner = cell, world, kinematics, planner
        self.seed = seed
        self.queries = 0
        self.lower, self.upper = kinematics.lower, kinematics.upper

    # ------------------------------------------------------------------ world model

    def sync(self) -> None:
        """Bring the planning world to the cell's state (part poses, what is held)."""
        world, cell = self.world, self.cell
        held = dict(cell.held)
        if set(held) != set(world.holding.parts):
            world.release()
        for part, T in cell.poses.items():
            if part not in held:
                world.set_part_pose(part, T)
        if held and set(held) != set(world.holding.parts):
            world.hold(held)
        world.set_fingers(cell.finger_angle())

    @contextmanager
    def allowing(self, pairs=(), gripper=()):
        """Inside the block the planning world ignores these contacts: part pairs (``bench``
        counts as a part) and parts the gripper may touch."""
        world = self.world
        saved = (set(world.allowed), set(world.gripper_may_touch))
        world.allowed |= {frozenset(p) for p in pairs}
        world.gripper_may_touch |= set(gripper)
        try:
            yield
        finally:
            world.allowed, world.gripper_may_touch = saved

    def valid(self, q, clearance: float = 0.0) -> bool:
        return self.world.valid(q, clearance)

    def why(self, q, clearance: float = 0.0) -> str:
        contacts = self.world.contacts(q, clearance)
        return str(contacts[0]) if contacts else "free"

    # ------------------------------------------------------------------ planning

    def transit_valid(self, start, goal, clearance: float = TRANSIT_CLEARANCE, near=NEAR_ENDS):
        """Validity for a transit: ``clearance`` everywhere, except within ``near`` of a
        start or goal that does not have it, where the largest of the clearance, 4 mm or
        bare contact-freedom that the end itself has is asked for."""
        start, goal = np.asarray(start), np.asarray(goal)

        def kept(q) -> float:
            for c in (clearance, min(NEAR_CLEARANCE, clearance)):
                if self.world.valid(q, c):
                    return c
            return 0.0

        start_clear, goal_clear = kept(start), kept(goal)

        def valid(q) -> bool:
            c = clearance
            if start_clear < clearance and np.abs(q - start).max() <= near:
                c = min(c, start_clear)
            if goal_clear < clearance and np.abs(q - goal).max() <= near:
                c = min(c, goal_clear)
            return self.world.valid(q, c)

        return valid

    def plan_transit(self, goal, clearance: float = TRANSIT_CLEARANCE, near=NEAR_ENDS):
        """A checked joint path from where the arm is to ``goal``."""
        self.sync()
        start = self.cell.q_target.copy()
        valid = self.transit_valid(start, goal, clearance, near)
        self.queries += 1
        result = self.planner.plan(
            start,
            goal,
            valid,
            lower=self.lower,
            upper=self.upper,
            seed=self.seed * 10007 + self.queries,
            time_limit=PLAN_TIME,
        )
        if not result.ok:
            where = self.why(goal) if "goal" in result.message else ""
            raise MotionFailed(result.message + (f" ({where})" if where else ""))
        return result

    def cartesian(self, poses, q_start=None) -> list[np.ndarray]:
        """Joint path through the tool centre point poses ``poses`` (world), each IK solution
        nearest the previous one; ``MotionFailed`` on a pose out of reach or a branch jump."""
        q = self.cell.q_target.copy() if q_start is None else np.asarray(q_start, dtype=float)
        path = [q]
        for T in poses:
            solutions = self.kin.ik(T, near=q)
            if not solutions:
                raise MotionFailed(f"no IK solution at {_where(T)}")
            nxt = solutions[0]
            if np.abs(nxt - q).max() > IK_JUMP:
                raise MotionFailed(f"the arm would jump between IK branches near {_where(T)}")
            path.append(nxt)
            q = nxt
        return path

    def check_path(self, path, clearance: float = 0.0) -> None:
        self.sync()
        for a, b in zip(path[:-1], path[1:], strict=True):
            if not self.world.valid(b, clearance):
                raise MotionFailed(f"contact on the way: {self.why(b, clearance)}")
            if not edge_valid(a, b, lambda q: self.world.valid(q, clearance)):
                raise MotionFailed("contact between two checked points of the path")

    # ------------------------------------------------------------------ execution

    def run(self, path, *, slow: bool = False, pushing=None, clearance: float = 0.0) -> Executed:
        """Retime ``path``, re-check the trajectory, execute it."""
        scale = SLOW if slow else 1.0
        v, a = VELOCITY_LIMIT * scale, ACCELERATION_LIMIT * scale
        attempts = (
            lambda: retime(path, v, a, spacing=DENSIFY),
            lambda: retime(path, v, a, spacing=0.02),
            lambda: retime_segments(path, v, a),  # exact on the polyline, stops at corners
        )
        for k, attempt in enumerate(attempts):
            trajectory = attempt()
            if trajectory is None:
                if k == len(attempts) - 1:
                    raise MotionFailed("TOPP-RA found no timing within the joint limits")
                continue
            try:
                self._recheck(trajectory, clearance)
                break
            except MotionFailed:
                if k == len(attempts) - 1:
                    raise
        record = self.cell.follow(trajectory, pushing=pushing)
        out = Executed(
            path_length=path_length(path),
            duration=record.duration,
            tracking_error=max(record.tracking_error, record.final_error),
            contacts=record.contacts,
        )
        return out

    def _recheck(self, trajectory: Trajectory, clearance: float) -> None:
        """The timed trajectory, every few samples, against the planning world."""
        self.sync()
        q = trajectory.q
        every = max(1, len(q) // 200)
        for k in range(0, len(q), every):
            if not self.world.valid(q[k], clearance * 0.5):
                raise MotionFailed(
                    f"the timed trajectory leaves the checked path into a contact "
                    f"({self.why(q[k], clearance * 0.5)})"
                )

    def transit(self, goal, clearance: float = TRANSIT_CLEARANCE) -> Executed:
        """Plan and run a transit; when the timed trajectory still grazes something, plan
        again keeping the full clearance closer to the start and goal; when no path keeps
        the clearance, try once more with 5 mm."""
        planning = 0.0
        tries = [(clearance, NEAR_ENDS), (clearance, NEAR_ENDS / 3)]
        if clearance > TIGHT_CLEARANCE:
            tries.append((TIGHT_CLEARANCE, NEAR_ENDS / 3))  # a cluttered bench: less room
        for k, (room, near) in enumerate(tries):
            try:
                result = self.plan_transit(goal, room, near=near)
            except MotionFailed:
                if k == len(tries) - 1:
                    raise
                continue
            planning += result.planning_time
            try:
                out = self.run(result.path, clearance=0.0)
            except MotionFailed:
                if k == len(tries) - 1:
                    raise
                continue
            out.planning_time = planning
            out.straight = result.straight
            return out
        raise AssertionError("unreachable")

    def line(self, T_goal, *, slow=True, pushing=None, steps_from=None) -> Executed:
        """A straight Cartesian move of the tool centre point to ``T_goal``."""
        import time

        started = time.perf_counter()
        T_start = self.kin.fk(self.cell.q_target)
        poses = cartesian_poses(T_start, T_goal) if steps_from is None else steps_from
        path = self.cartesian(poses)
        self.check_path(path)
        planning = time.perf_counter() - started
        out = self.run(path, slow=slow, pushing=pushing)
        out.planning_time = planning
        return out

    def along(self, poses, *, slow=True) -> Executed:
        """A Cartesian move through ``poses`` (the screw's helix)."""
        return self.line(None, slow=slow, steps_from=list(poses))


def cartesian_poses(T_start, T_goal) -> list[np.ndarray]:
    """Tool poses from ``T_start`` (excluded) to ``T_goal``, at most 5 mm and 3 degrees apart."""
    distance = float(np.linalg.norm(T_goal[:3, 3] - T_start[:3, 3]))
    turn = rotation_angle(T_start, T_goal)
    n = max(1, int(math.ceil(max(distance / CARTESIAN_STEP, turn / CARTESIAN_TURN))))
    return [interpolate(T_start, T_goal, (i + 1) / n) for i in range(n)]


def _where(T) -> str:
    x, y, z = np.asarray(T)[:3, 3]
    return f"({x:.3f}, {y:.3f}, {z:.3f}) m"
