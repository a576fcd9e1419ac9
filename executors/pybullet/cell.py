"""The simulated cell the robot acts in: physics at 240 Hz under position control.

The arm's six joints follow a trajectory through pybullet's position controller with the
UR5e's joint efforts as force limits; the gripper's finger joints are driven together from
one angle. Parts are static bodies and move only through foonkit:

* a part is *held* when the gripper closed on it and both fingers touch it; it then follows
  the tool centre point (its pose relative to the tool, as it was when the fingers closed),
  and its mass is added to the gripper so the arm carries the load;
* a part is *pushed* while the closed gripper slides it along the bench;
* a part *fixed* to another (a leg screwed into the table top) moves with it.

A part that is none of these never moves.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...geometry import invert, make_transform, matrix_to_quat, quat_to_matrix
from ...io.furniture import Furniture
from ...schema.scene import Scene
from ...synth.render import quiet_c_stdout
from .robot_model import FINGER_CLOSED, FINGER_OPEN, LEFT_FINGER, RIGHT_FINGER, TCP_OFFSET
from .timing import CONTROL_RATE, Trajectory
from .world import Bodies, body_pose, build_cell, place_body

#: Position controller gains (pybullet's velocity-level PD) for the arm joints.
POSITION_GAIN, VELOCITY_GAIN = 0.6, 1.0
#: Torque of each finger joint while closing (N m): a 2F-85 grip of about 100 N.
FINGER_FORCE = 5.0
#: Finger speed limit (rad/s of finger_joint: the 2F-85 closes its 85 mm in about 0.7 s).
FINGER_SPEED = 1.2
#: Steps at the end of a trajectory for the controller to settle.
SETTLE_STEPS = 24
#: Contacts of the robot are looked at every this many steps.
CONTACT_EVERY = 8


def urdf_mass(path) -> float:
    """Total mass of the links of a URDF file (kg)."""
    import xml.etree.ElementTree as ET

    root = ET.parse(path).getroot()
    return sum(float(m.get("value", 0.0)) for m in root.iter("mass"))


@dataclass
class MotionRecord:
    """What one executed trajectory measured."""

    duration: float = 0.0
    tracking_error: float = 0.0  # largest joint error against the trajectory (rad)
    final_error: float = 0.0  # joint error at the end, after settling
    contacts: set[str] = field(default_factory=set)


class Cell:
    """The physics client with the cell's bodies and what the gripper holds."""

    def __init__(
        self,
        scene: Scene,
        furniture: Furniture,
        T_world_parts: dict[str, np.ndarray],
        T_world_base: np.ndarray,
        home,
        *,
        gui: bool = False,
    ) -> None:
        from ...synth.render import import_pybullet

        self.p = p = import_pybullet()
        with quiet_c_stdout():
            self.client = p.connect(p.GUI if gui else p.DIRECT)
        c = self.c = {"physicsClientId": self.client}
        p.setGravity(0, 0, -9.81, **c)
        p.setTimeStep(1.0 / CONTROL_RATE, **c)
        self.furniture = furniture
        self.masses = {part.id: urdf_mass(part.model.urdf_file) for part in furniture.parts}
        self.bodies: Bodies = build_cell(
            p, self.client, scene, furniture, T_world_parts, T_world_base, self_collision=False
        )
        self.robot = self.bodies.robot
        self.names = self.bodies.names()
        self.poses = {k: np.asarray(v, dtype=float).copy() for k, v in T_world_parts.items()}
        self.parent: dict[str, str] = {}  # part -> the part it is fixed to
        self.held: dict[str, np.ndarray] = {}  # part -> T_tcp_part
        self.grasped: str | None = None
        self.tool0 = self.robot.links["tool0"]
        self.gripper_link = self.robot.links["gripper_base_link_inertia"]
        self.gripper_mass = p.getDynamicsInfo(self.robot.body, self.gripper_link, **c)[0]
        self.T_tool0_tcp = make_transform((0.0, 0.0, TCP_OFFSET))
        self.left = [self.robot.links[n] for n in LEFT_FINGER]
        self.right = [self.robot.links[n] for n in RIGHT_FINGER]
        self.finger_target = FINGER_OPEN
        q = np.asarray(home, dtype=float)
        p.resetJointStatesMultiDof(self.robot.body, self.robot.arm, [[v] for v in q], **c)
        self.q_target = q.copy()
        self.steps = 0
        self.on_step = None  # called with the cell after every step (a motion recorder)
        self._command(q, np.zeros(6))

    def close(self) -> None:
        if self.client is not None:
            self.p.disconnect(self.client)
            self.client = None

    # ------------------------------------------------------------------ state

    def q(self) -> np.ndarray:
        states = self.p.getJointStates(self.robot.body, self.robot.arm, **self.c)
        return np.array([s[0] for s in states])

    def tcp(self) -> np.ndarray:
        """``T_world_tcp`` as the simulation has it."""
        state = self.p.getLinkState(
            self.robot.body, self.tool0, computeForwardKinematics=True, **self.c
        )
        return make_transform(state[4], state[5]) @ self.T_tool0_tcp

    def group(self, part: str) -> list[str]:
        out, todo = [], [part]
        while todo:
            x = todo.pop()
            out.append(x)
            todo += sorted(k for k, v in self.parent.items() if v == x)
        return out

    def set_part(self, part: str, T) -> None:
        """Put ``part`` at ``T`` (its rotation re-orthonormalised, so that poses composed
        step after step do not drift)."""
        T = np.asarray(T, dtype=float).copy()
        T[:3, :3] = quat_to_matrix(matrix_to_quat(T[:3, :3]))
        self.poses[part] = T
        place_body(self.p, self.client, self.bodies.parts[part], T)

    def move_group(self, part: str, T) -> None:
        """Move ``part`` to ``T`` and what is fixed to it rigidly with it."""
        delta = np.asarray(T, dtype=float) @ invert(self.poses[part])
        for x in self.group(part):
            self.set_part(x, delta @ self.poses[x])

    def fix(self, part: str, to: str) -> None:
        self.parent[part] = to

    # ------------------------------------------------------------------ control

    def _command(self, q, qd) -> None:
        p, robot = self.p, self.robot
        p.setJointMotorControlArray(
            robot.body,
            robot.arm,
            p.POSITION_CONTROL,
            targetPositions=[float(v) for v in q],
            targetVelocities=[float(v) for v in qd],
            forces=[float(v) for v in robot.efforts],
            positionGains=[POSITION_GAIN] * 6,
            velocityGains=[VELOCITY_GAIN] * 6,
            **self.c,
        )

    def _fingers(self, angle: float, force: float = FINGER_FORCE) -> None:
        robot = self.robot
        for joint, target in zip(robot.fingers, robot.finger_positions(angle), strict=True):
            self.p.setJointMotorControl2(
                robot.body,
                joint,
                self.p.POSITION_CONTROL,
                targetPosition=float(target),
                force=force,
                maxVelocity=FINGER_SPEED,
                **self.c,
            )

    def _step(self) -> None:
        self.p.stepSimulation(**self.c)
        self.steps += 1
        if self.held:
            T_world_tcp = self.tcp()
            for part, T_tcp_part in self.held.items():
                self.set_part(part, T_world_tcp @ T_tcp_part)
        if self.on_step is not None:
            self.on_step(self)

    def _robot_contacts(self, pushed: str | None = None) -> set[str]:
        """Bodies the robot touches, other than what it holds or pushes."""
        out = set()
        held = {self.bodies.parts[k] for k in self.held}
        if pushed is not None:
            held |= {self.bodies.parts[k] for k in self.group(pushed)}
        for pt in self.p.getContactPoints(bodyA=self.robot.body, **self.c):
            if pt[2] in held or pt[8] > 1e-4:  # pybullet also lists near misses
                continue
            out.add(self.names.get(pt[2], str(pt[2])))
        return out

    def follow(self, trajectory: Trajectory, pushing=None) -> MotionRecord:
        """Track ``trajectory`` at the control rate. ``pushing`` = (part, direction, reach):
        the part slides along the unit ``direction`` by as much as the tool centre point
        travels beyond ``reach`` along it (where the closed fingers meet the part)."""
        record = MotionRecord(duration=trajectory.duration)
        push = None
        if pushing is not None:
            part, direction, reach = pushing
            direction = np.append(np.asarray(direction, dtype=float)[:2], 0.0)
            direction /= np.linalg.norm(direction)
            push = (part, direction, float(reach), self.poses[part].copy())
            self._collide_with(self.group(part), False)
        for k, (q, qd) in enumerate(zip(trajectory.q, trajectory.qd, strict=True)):
            self._command(q, qd)
            self._step()
            error = float(np.abs(self.q() - q).max())
            record.tracking_error = max(record.tracking_error, error)
            if push is not None:
                self._push(*push)
            if k % CONTACT_EVERY == 0:
                record.contacts |= self._robot_contacts(push[0] if push else None)
        self.q_target = trajectory.q[-1].copy()
        for _ in range(SETTLE_STEPS):
            self._command(self.q_target, np.zeros(6))
            self._step()
            if push is not None:
                self._push(*push)
        record.final_error = float(np.abs(self.q() - self.q_target).max())
        record.contacts |= self._robot_contacts(push[0] if push else None)
        if push is not None:
            self._collide_with(self.group(push[0]), True)
        return record

    def _collide_with(self, parts, enable: bool) -> None:
        """Turn the robot's contacts with ``parts`` on or off in the physics."""
        n = self.p.getNumJoints(self.robot.body, **self.c)
        for x in parts:
            body = self.bodies.parts[x]
            for link in range(-1, n):
                self.p.setCollisionFilterPair(
                    self.robot.body, body, link, -1, int(enable), **self.c
                )

    def _push(self, part: str, direction: np.ndarray, reach: float, T0: np.ndarray) -> None:
        travel = float(self.tcp()[:3, 3] @ direction) - reach
        if travel <= 0:
            return
        T = T0.copy()
        T[:3, 3] += direction * travel
        self.move_group(part, T)

    def hold_still(self, steps: int) -> None:
        for _ in range(steps):
            self._command(self.q_target, np.zeros(6))
            self._step()

    # ------------------------------------------------------------------ gripper

    def finger_angle(self) -> float:
        return float(self.p.getJointState(self.robot.body, self.robot.fingers[0], **self.c)[0])

    def close_gripper(self, max_steps: int = 240) -> float:
        """Close the fingers until they stop (on a part, or fully closed)."""
        self._fingers(FINGER_CLOSED)
        last, still = self.finger_angle(), 0
        for _ in range(max_steps):
            self._command(self.q_target, np.zeros(6))
            self._step()
            angle = self.finger_angle()
            still = still + 1 if abs(angle - last) < 1e-4 else 0
            last = angle
            if still >= 8:
                break
        return last

    def open_gripper(self, angle: float = FINGER_OPEN, max_steps: int = 120) -> None:
        """Let go of what is held and open the fingers to ``angle``."""
        self._release_held()
        self._fingers(angle)
        for _ in range(max_steps):
            self._command(self.q_target, np.zeros(6))
            self._step()
            if abs(self.finger_angle() - angle) < 0.003:
                break

    def finger_contacts(self, part: str) -> tuple[bool, bool]:
        """Whether the left and right fingers touch ``part``."""
        body = self.bodies.parts[part]
        touching = {
            pt[3]
            for pt in self.p.getContactPoints(bodyA=self.robot.body, bodyB=body, **self.c)
            if pt[8] < 1e-3
        }
        return bool(touching & set(self.left)), bool(touching & set(self.right))

    def attach(self, part: str) -> None:
        """The gripper holds ``part`` and what is fixed to it, as they are now."""
        T_tcp_world = invert(self.tcp())
        self.held = {x: T_tcp_world @ self.poses[x] for x in self.group(part)}
        self.grasped = part
        self._collide_with(self.held, False)
        load = sum(self.masses[x] for x in self.held)
        self.p.changeDynamics(
            self.robot.body, self.gripper_link, mass=self.gripper_mass + load, **self.c
        )

    def _release_held(self) -> None:
        self._collide_with(self.held, True)
        self.held = {}
        self.grasped = None
        self.p.changeDynamics(self.robot.body, self.gripper_link, mass=self.gripper_mass, **self.c)

    def true_poses(self) -> dict[str, np.ndarray]:
        return {k: v.copy() for k, v in self.poses.items()}

    def body_pose(self, part: str) -> np.ndarray:
        return body_pose(self.p, self.client, self.bodies.parts[part])
