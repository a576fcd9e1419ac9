"""Time-optimal retiming of a joint path under velocity and acceleration limits (TOPP-RA).

The checked polyline is densified first (a spline through sparse planner corners strays from
the path that was checked), duplicate points are dropped, a clamped cubic spline is fit over
chord-length parameters and TOPP-RA (toppra, ``seidel`` solver, at least 500 grid points)
finds the fastest timing within the joint limits, turned into a trajectory with
``ParametrizeConstAccel``. The trajectory is sampled at the control rate; the caller checks
those samples for collisions again.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...errors import InputError
from .planner import densify

#: Control rate of the simulation (Hz).
CONTROL_RATE = 240.0
GRID_POINTS = 500
#: TOPP-RA meets the limits at its grid points; between them the spline's curvature can add a
#: little (up to ~20% measured at 240 Hz with 500 points), so it is given this share of them.
LIMIT_MARGIN = 0.85
DENSIFY = 0.1  # radians between points the spline goes through


@dataclass
class Trajectory:
    """Joint positions and velocities sampled every ``dt`` seconds."""

    q: np.ndarray  # (n, dof)
    qd: np.ndarray
    dt: float

    @property
    def duration(self) -> float:
        return (len(self.q) - 1) * self.dt


def _toppra():
    try:
        import toppra
        import toppra.algorithm
        import toppra.constraint
    except ImportError:
        raise InputError("the pybullet executor needs toppra: pip install 'foonkit[sim]'") from None
    import logging

    logging.getLogger("toppra").setLevel(logging.ERROR)  # infeasible paths are reported here
    return toppra


def retime(
    path, velocity_limit, acceleration_limit, rate: float = CONTROL_RATE, spacing=DENSIFY
) -> Trajectory | None:
    """The time-optimal trajectory along ``path`` (None when TOPP-RA finds it infeasible)."""
    ta = _toppra()
    points = np.asarray(densify(path, spacing), dtype=float)
    keep = [0]
    for i in range(1, len(points)):
        if np.linalg.norm(points[i] - points[keep[-1]]) > 1e-6:
            keep.append(i)
    points = points[keep]
    dof = points.shape[1]
    dt = 1.0 / rate
    if len(points) < 2:
        return Trajectory(points[:1].copy(), np.zeros((1, dof)), dt)
    ss = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    ss /= ss[-1]
    spline = ta.SplineInterpolator(ss, points, bc_type="clamped")
    v = np.broadcast_to(np.asarray(velocity_limit, dtype=float), (dof,)) * LIMIT_MARGIN
    a = np.broadcast_to(np.asarray(acceleration_limit, dtype=float), (dof,)) * LIMIT_MARGIN
    constraints = [
        ta.constraint.JointVelocityConstraint(np.stack([-v, v], axis=1)),
        ta.constraint.JointAccelerationConstraint(np.stack([-a, a], axis=1)),
    ]
    grid = np.linspace(0.0, 1.0, max(GRID_POINTS, 8 * len(points)))
    instance = ta.algorithm.TOPPRA(
        constraints,
        spline,
        gridpoints=grid,
        solver_wrapper="seidel",
        parametrizer="ParametrizeConstAccel",
    )
    result = instance.compute_trajectory(0.0, 0.0)
    if result is None:
        return None
    duration = float(result.duration)
    times = np.arange(0.0, duration + dt, dt)
    times[-1] = min(times[-1], duration)
    q = np.asarray(result(times), dtype=float)
    qd = np.asarray(result(times, 1), dtype=float)
    q[-1], qd[-1] = points[-1], 0.0
    return Trajectory(q, qd, dt)


def retime_segments(path, velocity_limit, acceleration_limit, rate: float = CONTROL_RATE):
    """Each straight segment of ``path`` retimed on its own and the pieces joined, stopping
    at every corner: slower, but it follows the checked polyline exactly (a spline through
    collinear points stays on their line)."""
    pieces = []
    for a, b in zip(path[:-1], path[1:], strict=True):
        piece = retime([a, b], velocity_limit, acceleration_limit, rate)
        if piece is None:
            return None
        pieces.append(piece)
    if not pieces:
        return retime(path, velocity_limit, acceleration_limit, rate)
    q = np.vstack([pieces[0].q] + [p.q[1:] for p in pieces[1:]])
    qd = np.vstack([pieces[0].qd] + [p.qd[1:] for p in pieces[1:]])
    return Trajectory(q, qd, pieces[0].dt)
