"""Kinematics, planners and retiming of the pybullet executor, on the real UR5e cell."""

import math

import numpy as np
import pytest

pytest.importorskip("pybullet")
pytest.importorskip("ur_analytic_ik")
pytest.importorskip("toppra")

from foonkit.executors.pybullet.collision import CollisionWorld  # noqa: E402
from foonkit.executors.pybullet.kinematics import Kinematics  # noqa: E402
from foonkit.executors.pybullet.planner import (  # noqa: E402
    RRTConnect,
    densify,
    edge_valid,
    path_length,
)
from foonkit.executors.pybullet.robot_model import (  # noqa: E402
    ACCELERATION_LIMIT,
    TCP_OFFSET,
    VELOCITY_LIMIT,
)
from foonkit.executors.pybullet.timing import retime  # noqa: E402

from foonkit.check.load import load_document  # noqa: E402
from foonkit.compile.cell import nominal_placements  # noqa: E402
from foonkit.geometry import make_transform, pose_to_matrix  # noqa: E402
from foonkit.io.furniture import load_furniture  # noqa: E402
from foonkit.resources import furniture_dir  # noqa: E402

SCENE = furniture_dir("side_table") / "scene.json"
LIMITS = (-2 * math.pi * np.ones(6), 2 * math.pi * np.ones(6))


def planners():
    out = [RRTConnect()]
    try:
        from foonkit.executors.pybullet.ompl_planner import OMPLRRTConnect

        out.append(OMPLRRTConnect())
    except Exception:  # OMPL is an optional extra
        pass
    return out


@pytest.fixture(scope="module")
def cell():
    scene = load_document(SCENE, "scene")
    furniture = load_furniture(furniture_dir("side_table"))
    T_base = pose_to_matrix(scene.robot.base_pose)
    world = CollisionWorld(scene, furniture, nominal_placements(scene), T_base, None)
    robot = world.bodies.robot
    kin = Kinematics(T_base, TCP_OFFSET, robot.lower, robot.upper)
    world.kin = kin
    # a known obstacle: a wall across the bench between the legs and the table top
    p, c = world.p, {"physicsClientId": world.client}
    wall = p.createMultiBody(
        0,
        p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.03, 0.15, 0.12], **c),
        basePosition=[-0.01, -0.05, 0.12],
        **c,
    )
    world.names[wall] = "wall"
    yield world, kin, wall
    world.close()


def down_at(x, y, z) -> np.ndarray:
    T = make_transform((x, y, z))
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])  # tool pointing down
    return T


def test_ik_round_trip_and_the_base_frame(cell):
    world, kin, _ = cell
    rng = np.random.default_rng(3)
    p, c = world.p, {"physicsClientId": world.client}
    tool0 = world.bodies.robot.links["tool0"]
    for _ in range(25):
        q = rng.uniform(-math.pi, math.pi, 6)
        q[2] = rng.uniform(-2.8, 2.8)
        T = kin.fk(q)
        solutions = kin.ik(T, near=q)
        assert solutions, q
        assert np.allclose(solutions[0], q, atol=1e-6)  # the nearest is the one we came from
        for s in solutions:
            assert np.allclose(kin.fk(s), T, atol=1e-6)
            assert np.all(s >= kin.lower - 1e-9) and np.all(s <= kin.upper + 1e-9)
        # analytic FK agrees with pybullet's tool0 on the airo-models URDF (base pi about z)
        world.set_config(q)
        state = p.getLinkState(world.robot, tool0, computeForwardKinematics=True, **c)
        T_pb = make_transform(state[4], state[5]) @ make_transform((0, 0, TCP_OFFSET))
        assert np.allclose(T_pb, T, atol=1e-5)


def test_ik_reports_no_solution_out_of_reach(cell):
    _, kin, _ = cell
    assert kin.ik(down_at(2.0, -1.5, 0.1)) == []


def _query(world, kin, a, b, goal_clearance=0.01):
    """The nearest pair of free configurations with the tool down at a and at b (the goal
    need not be free when ``goal_clearance`` is None)."""
    best = None
    for qa in kin.ik(down_at(*a)):
        if not world.valid(qa, 0.01):
            continue
        for qb in kin.ik(down_at(*b), near=qa):
            if goal_clearance is not None and not world.valid(qb, goal_clearance):
                continue
            d = float(np.abs(qb - qa).sum())
            if best is None or d < best[0]:
                best = (d, qa, qb)
    return best[1], best[2]


@pytest.mark.parametrize("planner", planners(), ids=lambda p: p.name)
def test_planned_paths_are_collision_free_around_a_known_obstacle(cell, planner):
    world, kin, wall = cell

    def valid(q):
        return world.valid(q, 0.01)

    # from above the legs to above the table top: the wall is in the way
    qa, qb = _query(world, kin, (0.2, -0.05, 0.12), (-0.22, -0.05, 0.12))
    assert valid(qa) and valid(qb)
    assert not edge_valid(qa, qb, valid)  # the straight line hits the wall
    for seed in range(3):
        result = planner.plan(qa, qb, valid, lower=LIMITS[0], upper=LIMITS[1], seed=seed)
        assert result.ok, result.message
        path = result.path
        assert np.allclose(path[0], qa) and np.allclose(path[-1], qb)
        # every point of the path, at 0.01 rad, is free of contact (without the clearance)
        assert all(world.valid(q) for q in densify(path, 0.01))
        assert path_length(path) >= float(np.linalg.norm(qb - qa)) - 1e-9


@pytest.mark.parametrize("planner", planners(), ids=lambda p: p.name)
def test_a_goal_in_collision_is_a_failure_not_a_path(cell, planner):
    world, kin, _ = cell
    qa, q_wall = _query(world, kin, (0.2, -0.05, 0.12), (-0.01, -0.05, 0.15), None)  # in the wall
    result = planner.plan(
        qa, q_wall, world.valid, lower=LIMITS[0], upper=LIMITS[1], seed=0, time_limit=0.5
    )
    assert not result.ok and result.path is None and "goal" in result.message


@pytest.mark.parametrize("planner", planners(), ids=lambda p: p.name)
def test_an_unreachable_goal_is_a_failure_not_a_path(planner):
    goal = np.array([1.0, 0.5, 0.0, 0.0, 0.0, 0.0])

    def valid(q):  # the goal sits in a free pocket walled off by a shell
        return not (0.2 < np.linalg.norm(q - goal) < 0.5)

    result = planner.plan(
        np.zeros(6), goal, valid, lower=-np.pi * np.ones(6), upper=np.pi * np.ones(6),
        seed=0, time_limit=0.5,
    )  # fmt: skip
    assert not result.ok and result.path is None and "no path" in result.message.lower()


def test_the_straight_line_is_tried_first(cell):
    world, kin, _ = cell
    qa, qb = _query(world, kin, (0.15, 0.0, 0.15), (0.25, 0.05, 0.15))
    result = RRTConnect().plan(qa, qb, world.valid, lower=LIMITS[0], upper=LIMITS[1])
    assert result.ok and result.straight and len(result.path) == 2


def test_trajectories_respect_the_joint_limits():
    rng = np.random.default_rng(0)
    for _ in range(6):
        path = [rng.uniform(-2, 2, 6) for _ in range(rng.integers(2, 6))]
        trajectory = retime(path, VELOCITY_LIMIT, ACCELERATION_LIMIT)
        assert trajectory is not None
        assert np.allclose(trajectory.q[0], path[0]) and np.allclose(trajectory.q[-1], path[-1])
        assert np.abs(trajectory.qd[[0, -1]]).max() < 1e-6  # at rest at both ends
        assert np.abs(trajectory.qd).max() <= VELOCITY_LIMIT * (1 + 1e-6)
        acceleration = np.diff(trajectory.qd, axis=0) / trajectory.dt
        assert np.abs(acceleration).max() <= ACCELERATION_LIMIT * (1 + 1e-6)
