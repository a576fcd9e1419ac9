"""Collision checking for motion planning, in a pybullet client of its own (no physics).

The robot is set to a joint configuration, a held part (and what is fixed to it) follows the
tool centre point, and one ``performCollisionDetection`` finds every pair closer than the
clearance. Pairs that touch by design are ignored: neighbouring robot links, the gripper's
own links, the held part against the gripper, parts fixed to each other, and the pairs a
motion allows (the held leg against the table top while it goes into its hole).

A held part is stood in for by a *proxy*: a dynamic copy of the part (never stepped, so it
never falls) that pybullet checks against the static bodies, while the static original is
parked out of the way.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...io.furniture import Furniture
from ...schema.scene import Scene
from ...synth.render import quiet_c_stdout
from .kinematics import Kinematics
from .world import Bodies, build_cell, place_body


def parked(k: int, proxy: bool) -> np.ndarray:
    """Where body ``k`` waits while not in use: far below the floor, 2 m from the others."""
    T = np.eye(4)
    T[:3, 3] = (2.0 * k, 0.0, -10.0 if proxy else -5.0)
    return T


#: Links that are this many joints apart or fewer never count as colliding.
NEIGHBOUR_JOINTS = 3
#: Largest distance pybullet reports contact points for (the largest usable clearance).
BREAKING_THRESHOLD = 0.03


@dataclass
class Contact:
    a: str
    b: str
    distance: float

    def __str__(self) -> str:
        return f"{self.a}-{self.b} ({self.distance * 1000:.1f} mm)"


@dataclass
class Holding:
    """What the gripper holds: part -> ``T_tcp_part`` for the held part and its group."""

    parts: dict[str, np.ndarray] = field(default_factory=dict)


class CollisionWorld:
    """The planning copy of the cell."""

    def __init__(
        self,
        scene: Scene,
        furniture: Furniture,
        T_world_parts: dict[str, np.ndarray],
        T_world_base: np.ndarray,
        kinematics: Kinematics,
    ) -> None:
        from ...synth.render import import_pybullet

        self.p = p = import_pybullet()
        with quiet_c_stdout():
            self.client = p.connect(p.DIRECT)
        self.kin = kinematics
        self.bodies: Bodies = build_cell(
            p, self.client, scene, furniture, T_world_parts, T_world_base, self_collision=True
        )
        c = {"physicsClientId": self.client}
        p.setPhysicsEngineParameter(contactBreakingThreshold=BREAKING_THRESHOLD, **c)
        robot = self.bodies.robot
        self.robot = robot.body
        self.link_names = {i: n for n, i in robot.links.items()}
        self.link_names[-1] = "base"
        self._filter_robot_self_pairs()
        # the pedestal touches the base link by construction
        for link in (-1, 0):
            p.setCollisionFilterPair(self.robot, self.bodies.pedestal, link, -1, 0, **c)
        self.gripper_links = {i for n, i in robot.links.items() if n.startswith("gripper_")}
        self.gripper_links |= {robot.links["flange"], robot.links["tool0"]}
        # proxies: dynamic copies of every part, parked
        self.proxies: dict[str, int] = {}
        self.slot = {part.id: k for k, part in enumerate(furniture.parts)}
        for part in furniture.parts:
            with quiet_c_stdout():
                body = p.loadURDF(
                    str(part.model.urdf_file),
                    parked(self.slot[part.id], True)[:3, 3].tolist(),
                    useFixedBase=False,
                    **c,
                )
            p.changeDynamics(body, -1, mass=1.0, **c)
            self.proxies[part.id] = body
        for a in self.proxies.values():
            for b in self.proxies.values():
                if a < b:
                    p.setCollisionFilterPair(a, b, -1, -1, 0, **c)
            for link in self.gripper_links:
                p.setCollisionFilterPair(a, self.robot, -1, link, 0, **c)
        self.names = self.bodies.names()
        self.names.update({b: f"{k} (held)" for k, b in self.proxies.items()})
        self.poses = {k: np.asarray(v, dtype=float).copy() for k, v in T_world_parts.items()}
        self.holding = Holding()
        self.fixed_pairs: set[frozenset[str]] = set()  # parts fixed to or engaged in each other
        self.allowed: set[frozenset[str]] = set()  # pairs the current motion may touch
        self.gripper_may_touch: set[str] = set()  # parts the gripper may touch (grasping)
        self.finger_angle = 0.0
        self.checks = 0

    def close(self) -> None:
        if self.client is not None:
            self.p.disconnect(self.client)
            self.client = None

    # ------------------------------------------------------------------ state

    def _filter_robot_self_pairs(self) -> None:
        p, c, body = self.p, {"physicsClientId": self.client}, self.robot
        n = p.getNumJoints(body, **c)
        parent = {i: p.getJointInfo(body, i, **c)[16] for i in range(n)}

        def ancestors(i: int) -> list[int]:
            out = [i]
            while i != -1:
                i = parent[i]
                out.append(i)
            return out

        names = {i: p.getJointInfo(body, i, **c)[12].decode() for i in range(n)}
        hand = {i for i, name in names.items() if name.startswith("gripper_")}
        hand |= {i for i, name in names.items() if name in ("wrist_3_link", "flange", "tool0")}
        for a in range(-1, n):
            for b in range(a + 1, n):
                up_a, up_b = ancestors(a) if a >= 0 else [-1], ancestors(b)
                near = (a in up_b and up_b.index(a) <= NEIGHBOUR_JOINTS) or (
                    b in up_a and up_a.index(b) <= NEIGHBOUR_JOINTS
                )
                if near or (a in hand and b in hand):
                    p.setCollisionFilterPair(body, body, a, b, 0, **c)

    def set_part_pose(self, part: str, T) -> None:
        self.poses[part] = np.asarray(T, dtype=float).copy()
        if part not in self.holding.parts:
            place_body(self.p, self.client, self.bodies.parts[part], T)

    def set_fingers(self, angle: float) -> None:
        robot = self.bodies.robot
        self.p.resetJointStatesMultiDof(
            self.robot,
            robot.fingers,
            [[v] for v in robot.finger_positions(angle)],
            physicsClientId=self.client,
        )
        self.finger_angle = angle

    def hold(self, parts: dict[str, np.ndarray]) -> None:
        """The gripper holds ``parts`` (part -> ``T_tcp_part``); their proxies follow it."""
        self.release()
        self.holding = Holding(dict(parts))
        for part in parts:
            place_body(self.p, self.client, self.bodies.parts[part], parked(self.slot[part], False))

    def release(self) -> None:
        for part in self.holding.parts:
            place_body(self.p, self.client, self.proxies[part], parked(self.slot[part], True))
            place_body(self.p, self.client, self.bodies.parts[part], self.poses[part])
        self.holding = Holding()

    def set_config(self, q) -> np.ndarray:
        """Put the arm at ``q`` (and the held parts with it); returns ``T_world_tcp``."""
        self.p.resetJointStatesMultiDof(
            self.robot, self.bodies.robot.arm, [[float(v)] for v in q], physicsClientId=self.client
        )
        T_world_tcp = self.kin.fk(q)
        for part, T_tcp_part in self.holding.parts.items():
            T = T_world_tcp @ T_tcp_part
            self.poses[part] = T
            place_body(self.p, self.client, self.proxies[part], T)
        return T_world_tcp

    def overlapping_parts(self) -> list[tuple[str, str]]:
        """Pairs of parts that interpenetrate as placed (a scene's placement ranges can
        overlap): the executor lets them pass through each other."""
        p, c = self.p, {"physicsClientId": self.client}
        names = sorted(self.bodies.parts)
        out = []
        for i, a in enumerate(names):
            for b in names[i + 1 :]:
                points = p.getClosestPoints(self.bodies.parts[a], self.bodies.parts[b], 0.0, **c)
                if any(pt[8] < -1e-4 for pt in points):
                    out.append((a, b))
        return out

    # ------------------------------------------------------------------ queries

    def _label(self, body: int, link: int) -> str:
        name = self.names.get(body, str(body))
        if body == self.robot:
            return self.link_names.get(link, str(link))
        return name

    def _part_of(self, body: int) -> str | None:
        if body == self.bodies.bench:
            return "bench"
        for k, b in self.bodies.parts.items():
            if b == body:
                return k
        for k, b in self.proxies.items():
            if b == body:
                return k
        return None

    def _ignored(self, a: int, b: int, la: int, lb: int) -> bool:
        pa, pb = self._part_of(a), self._part_of(b)
        if a == self.robot and la in self.gripper_links and pb in self.gripper_may_touch:
            return True
        if b == self.robot and lb in self.gripper_links and pa in self.gripper_may_touch:
            return True
        if pa is None or pb is None:
            return False
        pair = frozenset((pa, pb))
        return pair in self.fixed_pairs or pair in self.allowed

    def contacts(self, q, clearance: float = 0.0, first: bool = True) -> list[Contact]:
        """Pairs closer than ``clearance`` at ``q`` (the first one only when ``first``)."""
        self.checks += 1
        self.set_config(q)
        p, c = self.p, {"physicsClientId": self.client}
        p.performCollisionDetection(**c)
        out = []
        for pt in p.getContactPoints(**c):
            a, b, la, lb, distance = pt[1], pt[2], pt[3], pt[4], pt[8]
            if distance >= clearance or self._ignored(a, b, la, lb):
                continue
            out.append(Contact(self._label(a, la), self._label(b, lb), float(distance)))
            if first:
                break
        return out

    def valid(self, q, clearance: float = 0.0) -> bool:
        return not self.contacts(q, clearance)
