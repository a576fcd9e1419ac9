"""UR5e kinematics: analytic inverse kinematics (ur-analytic-ik) in the cell's world frame.

ur-analytic-ik works in UR's controller base frame, which is airo-models' ``base_link``
turned by pi about z (``T_baselink_urbase = Rz(pi)``); its flange frame equals ``tool0``.
Solutions come in (-pi, pi]; each joint may also be reached 2 pi away within the UR5e's
limits, and the copy nearest the current configuration is chosen.
"""

from __future__ import annotations

import math

import numpy as np

from ...geometry import invert, make_transform

#: airo-models ``base_link`` -> UR controller base (pi about z).
T_BASELINK_URBASE = np.diag([-1.0, -1.0, 1.0, 1.0])


class Kinematics:
    """Forward and inverse kinematics of the arm to its tool centre point, in world."""

    def __init__(self, T_world_base, tcp_offset: float, lower, upper, model: str = "ur5e"):
        try:
            import ur_analytic_ik
        except ImportError:
            from ...errors import InputError

            raise InputError(
                "the pybullet executor needs ur-analytic-ik: pip install 'foonkit[sim]'"
            ) from None
        self.solver = getattr(ur_analytic_ik, model)
        self.T_world_urbase = np.asarray(T_world_base, dtype=float) @ T_BASELINK_URBASE
        self.T_urbase_world = invert(self.T_world_urbase)
        self.T_tool0_tcp = make_transform((0.0, 0.0, tcp_offset))
        self.T_tcp_tool0 = invert(self.T_tool0_tcp)
        self.lower, self.upper = np.asarray(lower, float), np.asarray(upper, float)

    def fk(self, q) -> np.ndarray:
        """``T_world_tcp`` at joint positions ``q``."""
        T = self.solver.forward_kinematics(*[float(v) for v in q])
        return self.T_world_urbase @ T @ self.T_tool0_tcp

    def fk_tool0(self, q) -> np.ndarray:
        return self.T_world_urbase @ self.solver.forward_kinematics(*[float(v) for v in q])

    def ik(self, T_world_tcp, near=None) -> list[np.ndarray]:
        """Every solution for ``T_world_tcp`` within the joint limits, nearest ``near`` first
        (each joint shifted by 2 pi where that brings it nearer and stays within limits; the
        base joint also the other way round when that is not much further)."""
        T = self.T_urbase_world @ np.asarray(T_world_tcp, dtype=float) @ self.T_tcp_tool0
        sols = self.solver.inverse_kinematics(np.ascontiguousarray(T))
        near = np.zeros(6) if near is None else np.asarray(near, dtype=float)
        out = []
        for q in sols:
            q = np.asarray(q, dtype=float)
            if not np.all(np.isfinite(q)):
                continue
            q = self.nearest_copy(q, near)
            if q is None:
                continue
            out.append(q)
            # the base joint turned the other way round reaches the same pose; the nearer
            # turn may be blocked (the arm would sweep through the bench or its pedestal)
            for turn in (-2.0 * math.pi, 2.0 * math.pi):
                other = q.copy()
                other[0] += turn
                if (
                    self.lower[0] <= other[0] <= self.upper[0]
                    and abs(other[0] - near[0]) < 1.5 * math.pi
                ):
                    out.append(other)
        out.sort(key=lambda q: float(np.abs(q - near).sum()))
        return out

    def nearest_copy(self, q, near) -> np.ndarray | None:
        """``q`` with each joint moved by a multiple of 2 pi to be nearest ``near`` within the
        limits; None when a joint cannot be brought within them."""
        out = np.empty(6)
        for j in range(6):
            best = None
            for k in (-2, -1, 0, 1, 2):
                v = q[j] + 2.0 * math.pi * k
                if self.lower[j] - 1e-9 <= v <= self.upper[j] + 1e-9:
                    if best is None or abs(v - near[j]) < abs(best - near[j]):
                        best = v
            if best is None:
                return None
            out[j] = best
        return out
