"""Joint-space motion planning: the planner interface and foonkit's own RRT-Connect.

RRT-Connect (Kuffner and LaValle 2000) as robot motion planners commonly run it: try the
straight line first; otherwise grow one tree from the start and one from the goal, extending
one towards a random sample by at most ``step`` radians and greedily connecting the other to
the new node, swapping roles each iteration. Every edge is checked at a fixed resolution
(``resolution`` radians on the joint that moves most), interior points in bisection order so
that a blocked edge is found early. An attempt that draws ``attempt_samples`` samples without
connecting starts over with fresh trees (random restarts), up to ``attempts`` times; the
budget is counted in samples, not seconds, so the same seed gives the same path on any
machine (the time limit is only a safety net). The path is
then shortened by shortcut smoothing (random pairs of waypoints joined when the straight edge
between them is free).

A planner never returns a path it has not checked: a start or goal in collision, or no path
within the time limit, is a failure with the reason.
"""

from __future__ import annotations

import math
import time
from abc import ABC, abstractmethod
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cache
from typing import ClassVar

import numpy as np

Valid = Callable[[np.ndarray], bool]

#: Edge checking resolution (radians on the joint that moves most between two checks).
RESOLUTION = 0.05
#: Resolution a planned path is certified at before it is returned (radians).
CERTIFY_RESOLUTION = 0.01
#: Largest extension of a tree in one step (radians, Euclidean in joint space).
STEP = 1.5
#: Joint-space margin around start and goal that samples are drawn from (radians).
SAMPLING_MARGIN = math.pi


@dataclass
class PlanResult:
    """A collision-free joint path (start ... goal), or None with the reason."""

    path: list[np.ndarray] | None
    planning_time: float
    message: str = ""
    straight: bool = False
    nodes: int = 0
    extra: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.path is not None


def path_length(path) -> float:
    """Sum of Euclidean joint-space segment lengths (radians)."""
    if not path or len(path) < 2:
        return 0.0
    arr = np.asarray(path, dtype=float)
    return float(np.linalg.norm(np.diff(arr, axis=0), axis=1).sum())


@cache
def _bisection_fractions(steps: int) -> np.ndarray:
    """Interior fractions i/steps (0 < i < steps) in an order that halves the gaps first."""
    order, queue = [], deque([(1, steps - 1)])
    while queue:
        lo, hi = queue.popleft()
        if lo > hi:
            continue
        mid = (lo + hi) // 2
        order.append(mid)
        queue.append((lo, mid - 1))
        queue.append((mid + 1, hi))
    return np.asarray(order, dtype=float) / steps


def edge_valid(a, b, valid: Valid, resolution: float = RESOLUTION) -> bool:
    """Whether the straight joint-space edge a -> b is free at ``resolution`` (the end points
    are the caller's to check)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    delta = b - a
    steps = int(math.ceil(float(np.abs(delta).max()) / resolution))
    if steps <= 1:
        return True
    for q in a + np.outer(_bisection_fractions(steps), delta):
        if not valid(q):
            return False
    return True


def densify(path, resolution: float = RESOLUTION) -> list[np.ndarray]:
    """The path with points inserted so consecutive points are at most ``resolution`` apart
    on every joint (the points an edge check visited)."""
    out = [np.asarray(path[0], dtype=float)]
    for a, b in zip(path[:-1], path[1:], strict=True):
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        steps = max(1, int(math.ceil(float(np.abs(b - a).max()) / resolution)))
        out += [a + (b - a) * (i / steps) for i in range(1, steps + 1)]
    return out


def _point_at(path, cumulative, s: float) -> tuple[int, np.ndarray]:
    """(segment index, point) at arc length ``s`` along ``path``."""
    i = int(np.searchsorted(cumulative, s, side="right")) - 1
    i = min(max(i, 0), len(path) - 2)
    span = cumulative[i + 1] - cumulative[i]
    t = 0.0 if span <= 0 else (s - cumulative[i]) / span
    return i, path[i] + (path[i + 1] - path[i]) * t


def shortcut(
    path, valid: Valid, rng: np.random.Generator, iterations: int = 60, resolution=RESOLUTION
):
    """Shortcut smoothing: first drop waypoints whose neighbours see each other, then join
    random points along the path (not only waypoints) whose straight edge is free."""
    path = [np.asarray(q, dtype=float) for q in path]
    i = 0
    while i + 2 < len(path):
        if edge_valid(path[i], path[i + 2], valid, resolution):
            del path[i + 1]
        else:
            i += 1
    for _ in range(iterations):
        if len(path) <= 2:
            break
        lengths = np.linalg.norm(np.diff(np.asarray(path), axis=0), axis=1)
        cumulative = np.concatenate([[0.0], np.cumsum(lengths)])
        s1, s2 = np.sort(rng.uniform(0.0, cumulative[-1], 2))
        i, a = _point_at(path, cumulative, s1)
        j, b = _point_at(path, cumulative, s2)
        if j <= i:
            continue  # on one segment: already straight
        if valid(a) and valid(b) and edge_valid(a, b, valid, resolution):
            path = path[: i + 1] + [a, b] + path[j + 1 :]
    return path


def sampling_bounds(start, goal, lower, upper, margin: float = SAMPLING_MARGIN):
    """The box samples are drawn from: start and goal widened by ``margin``, within limits."""
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    lo = np.maximum(np.minimum(start, goal) - margin, lower)
    hi = np.minimum(np.maximum(start, goal) + margin, upper)
    return lo, hi


def certified(path, valid: Valid, resolution: float = CERTIFY_RESOLUTION) -> bool:
    """Whether every edge of ``path`` is free at the fine ``resolution``."""
    return all(
        edge_valid(a, b, valid, resolution) for a, b in zip(path[:-1], path[1:], strict=True)
    )


class Planner(ABC):
    """A joint-space planner. ``valid(q)`` is the collision check of one configuration.

    ``plan`` searches with edges checked at ``resolution`` and certifies the result at
    :data:`CERTIFY_RESOLUTION`: a coarse check can step over a thin obstacle between two free
    points; a path that fails the certificate is planned again with every edge checked at
    the fine resolution, so what comes back was checked at it.
    """

    name: ClassVar[str] = ""
    resolution: float = RESOLUTION

    def plan(
        self,
        start,
        goal,
        valid: Valid,
        *,
        lower,
        upper,
        seed: int = 0,
        time_limit: float = 2.0,
    ) -> PlanResult:
        """A checked path from ``start`` to ``goal``, or a failure with the reason."""
        started = time.perf_counter()
        result = self._plan(start, goal, valid, lower, upper, seed, time_limit, self.resolution)
        if not result.ok or certified(result.path, valid):
            result.planning_time = time.perf_counter() - started
            return result
        result = self._plan(
            start, goal, valid, lower, upper, seed + 1, time_limit, CERTIFY_RESOLUTION
        )
        result.planning_time = time.perf_counter() - started
        result.extra["recertified"] = True
        return result

    @abstractmethod
    def _plan(self, start, goal, valid, lower, upper, seed, time_limit, resolution):
        """One search with edges checked at ``resolution``."""


class _Tree:
    def __init__(self, root: np.ndarray) -> None:
        self.nodes = np.empty((64, root.size))
        self.nodes[0] = root
        self.parent = [-1]
        self.size = 1

    def add(self, q: np.ndarray, parent: int) -> int:
        if self.size == len(self.nodes):
            self.nodes = np.vstack([self.nodes, np.empty_like(self.nodes)])
        self.nodes[self.size] = q
        self.parent.append(parent)
        self.size += 1
        return self.size - 1

    def nearest(self, q: np.ndarray) -> int:
        d = self.nodes[: self.size] - q
        return int(np.einsum("ij,ij->i", d, d).argmin())

    def branch(self, i: int) -> list[np.ndarray]:
        """Nodes from the root to node ``i``."""
        out = []
        while i != -1:
            out.append(self.nodes[i].copy())
            i = self.parent[i]
        return out[::-1]


TRAPPED, ADVANCED, REACHED = 0, 1, 2


class RRTConnect(Planner):
    """foonkit's RRT-Connect (see the module docstring)."""

    name = "rrtconnect"

    def __init__(
        self,
        step: float = STEP,
        resolution: float = RESOLUTION,
        attempt_samples: int = 300,
        attempts: int = 8,
        smoothing: int = 15,
    ) -> None:
        self.step, self.resolution = step, resolution
        self.attempt_samples, self.attempts = attempt_samples, attempts
        self.smoothing = smoothing

    def _extend(self, tree: _Tree, q: np.ndarray, valid: Valid, resolution) -> tuple[int, int]:
        near = tree.nearest(q)
        q_near = tree.nodes[near]
        delta = q - q_near
        dist = float(np.linalg.norm(delta))
        reached = dist <= self.step
        q_new = q.copy() if reached else q_near + delta * (self.step / dist)
        if not valid(q_new) or not edge_valid(q_near, q_new, valid, resolution):
            return TRAPPED, -1
        return (REACHED if reached else ADVANCED), tree.add(q_new, near)

    def _connect(self, tree: _Tree, q: np.ndarray, valid: Valid, resolution) -> tuple[int, int]:
        status, node = ADVANCED, -1
        while status == ADVANCED:
            status, new = self._extend(tree, q, valid, resolution)
            if new >= 0:
                node = new
        return status, node

    def _plan(self, start, goal, valid, lower, upper, seed, time_limit, resolution):
        started = time.perf_counter()
        start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)

        def done(path, message="", straight=False, nodes=0) -> PlanResult:
            return PlanResult(path, time.perf_counter() - started, message, straight, nodes)

        if not valid(start):
            return done(None, "the start configuration is in collision")
        if not valid(goal):
            return done(None, "the goal configuration is in collision")
        if edge_valid(start, goal, valid, resolution):
            return done([start, goal], straight=True)
        rng = np.random.default_rng(seed)
        lo, hi = sampling_bounds(start, goal, lower, upper)
        nodes = 0
        for _ in range(self.attempts):  # random restarts: fresh trees, the same generator
            if time.perf_counter() - started >= time_limit:
                break
            trees = [_Tree(start), _Tree(goal)]
            for _ in range(self.attempt_samples):
                if time.perf_counter() - started >= time_limit:
                    break
                a, b = trees
                status, new = self._extend(a, rng.uniform(lo, hi), valid, resolution)
                if status != TRAPPED:
                    status_b, joined = self._connect(b, a.nodes[new], valid, resolution)
                    if status_b == REACHED:
                        path = a.branch(new) + b.branch(joined)[::-1][1:]
                        if not np.array_equal(path[0], start):
                            path = path[::-1]  # the goal tree was the one extended
                        nodes += a.size + b.size
                        path = shortcut(path, valid, rng, self.smoothing, resolution)
                        return done(path, nodes=nodes)
                trees.reverse()
            nodes += trees[0].size + trees[1].size
        return done(
            None,
            f"no path found ({self.attempts} attempts of {self.attempt_samples} samples, "
            f"{time_limit:.0f} s at most)",
            nodes=nodes,
        )
