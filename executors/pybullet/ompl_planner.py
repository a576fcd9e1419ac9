"""OMPL's RRTConnect behind foonkit's planner interface (the ``ompl`` extra).

The same queries as foonkit's own planner: the same sampling box, the same straight-line try
first, the same validity check (a Python callback into the collision world), edges checked at
the same resolution (OMPL takes it as a fraction of the state space's extent), the same
extension step (``range``) and OMPL's own path simplification afterwards.
"""

from __future__ import annotations

import time

import numpy as np

from ...errors import InputError
from .planner import RESOLUTION, STEP, Planner, PlanResult, Valid, edge_valid, sampling_bounds


def _ompl():
    try:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou
    except ImportError:
        raise InputError("the 'ompl' planner needs OMPL: pip install 'foonkit[ompl]'") from None
    return ob, og, ou


_SEEDED = False


class OMPLRRTConnect(Planner):
    name = "ompl"

    def __init__(
        self, step: float = STEP, resolution: float = RESOLUTION, simplify=True, time_limit=3.0
    ):
        self.ompl_time = time_limit  # OMPL's budget is in seconds
        self.step, self.resolution, self.simplify = step, resolution, simplify
        ob, og, ou = _ompl()
        self.ob, self.og, self.ou = ob, og, ou
        ou.setLogLevel(ou.LogLevel.LOG_WARN)

    def _plan(self, start, goal, valid: Valid, lower, upper, seed, time_limit, resolution):
        ob, og, ou = self.ob, self.og, self.ou
        started = time.perf_counter()
        start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)

        def done(path, message="", straight=False) -> PlanResult:
            return PlanResult(path, time.perf_counter() - started, message, straight)

        if not valid(start):
            return done(None, "the start configuration is in collision")
        if not valid(goal):
            return done(None, "the goal configuration is in collision")
        if edge_valid(start, goal, valid, resolution):
            return done([start, goal], straight=True)
        global _SEEDED
        if not _SEEDED:  # OMPL takes a seed once, before any space or planner is made
            ou.RNG.setSeed(int(seed) % (2**31 - 1) + 1)
            _SEEDED = True
        n = start.size
        lo, hi = sampling_bounds(start, goal, lower, upper)
        space = ob.RealVectorStateSpace(n)
        bounds = ob.RealVectorBounds(n)
        for i in range(n):
            bounds.setLow(i, float(lo[i]))
            bounds.setHigh(i, float(hi[i]))
        space.setBounds(bounds)
        # OMPL checks motions in steps of a fraction of the space's extent; a Euclidean step
        # of `resolution` is at most `resolution` on any joint, as foonkit's check is
        space.setLongestValidSegmentFraction(resolution / space.getMaximumExtent())
        si = ob.SpaceInformation(space)

        def is_valid(state) -> bool:
            return bool(valid(np.array([state[i] for i in range(n)])))

        si.setStateValidityChecker(is_valid)
        si.setup()
        pdef = ob.ProblemDefinition(si)
        s, g = space.allocState(), space.allocState()
        for i in range(n):
            s[i], g[i] = float(start[i]), float(goal[i])
        pdef.setStartAndGoalStates(s, g)
        planner = og.RRTConnect(si)
        planner.setRange(self.step)
        planner.setProblemDefinition(pdef)
        planner.setup()
        remaining = max(1e-3, min(time_limit, self.ompl_time) - (time.perf_counter() - started))
        status = planner.solve(remaining)
        if not pdef.hasExactSolution():
            return done(None, f"OMPL found no path in {time_limit:.1f} s ({status})")
        path = pdef.getSolutionPath()
        if self.simplify:
            og.PathSimplifier(si).simplifyMax(path)
        states = [np.array([st[i] for i in range(n)]) for st in path.getStates()]
        states[0], states[-1] = start, goal
        return done(states)


__all__ = ["OMPLRRTConnect"]
