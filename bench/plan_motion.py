"""foonkit's RRT-Connect against OMPL's RRTConnect on the same UR5e queries, and TOPP-RA.

The cell is the side-table scene (bench, table top, four legs, the robot's pedestal) with
five extra boxes standing on the bench. Queries: pairs of collision-free configurations with
the tool pointing down somewhere above the bench, drawn from a fixed seed, kept when the
straight joint-space line between them is blocked (the planners' shared first try would
otherwise answer them both alike). Both planners get the same queries, the same validity
check (1.5 cm clearance, pybullet), the same edge resolution (0.05 rad), the same extension
step and sampling box, and the same certification of the result at 0.01 rad. Reported per
planner: success rate, median and p90 planning time, median path length, collision checks;
then TOPP-RA time per trajectory on foonkit's paths.

Baseline (named, same run): OMPL 2's RRTConnect with its path simplifier.

Run: ``.venv/bin/python bench/plan_motion.py [--queries 30] [--seed 0]``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np


def percentile(values, q):
    return float(np.percentile(np.asarray(values, dtype=float), q)) if values else float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--queries", type=int, default=30)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--time-limit", type=float, default=3.0)
    args = parser.parse_args()

    from foonkit.executors.pybullet.collision import CollisionWorld
    from foonkit.executors.pybullet.kinematics import Kinematics
    from foonkit.executors.pybullet.ompl_planner import OMPLRRTConnect
    from foonkit.executors.pybullet.planner import RRTConnect, certified, edge_valid, path_length
    from foonkit.executors.pybullet.robot_model import (
        ACCELERATION_LIMIT,
        TCP_OFFSET,
        VELOCITY_LIMIT,
    )
    from foonkit.executors.pybullet.timing import retime

    from foonkit.check.load import load_document
    from foonkit.compile.cell import nominal_placements
    from foonkit.geometry import make_transform, pose_to_matrix, rotation_transform
    from foonkit.io.furniture import load_furniture
    from foonkit.resources import furniture_dir

    scene = load_document(furniture_dir("side_table") / "scene.json", "scene")
    furniture = load_furniture(furniture_dir("side_table"))
    T_base = pose_to_matrix(scene.robot.base_pose)
    world = CollisionWorld(scene, furniture, nominal_placements(scene), T_base, None)
    robot = world.bodies.robot
    kin = Kinematics(T_base, TCP_OFFSET, robot.lower, robot.upper)
    world.kin = kin
    p, c = world.p, {"physicsClientId": world.client}
    rng = np.random.default_rng(args.seed)
    for k in range(5):  # five boxes on the bench
        half = rng.uniform([0.03, 0.03, 0.06], [0.06, 0.06, 0.15])
        at = [rng.uniform(-0.35, 0.35), rng.uniform(-0.25, 0.0), half[2]]
        body = p.createMultiBody(
            0,
            p.createCollisionShape(p.GEOM_BOX, halfExtents=half.tolist(), **c),
            basePosition=at,
            **c,
        )
        world.names[body] = f"box{k}"

    clearance = 0.015
    checks = {"n": 0}

    def valid(q) -> bool:
        checks["n"] += 1
        return world.valid(q, clearance)

    def free_config():
        while True:
            T = make_transform(
                (rng.uniform(-0.4, 0.4), rng.uniform(-0.25, 0.25), rng.uniform(0.08, 0.35))
            )
            yaw = rotation_transform((0, 0, 1), rng.uniform(-np.pi, np.pi))[:3, :3]
            T[:3, :3] = yaw @ np.diag([1.0, -1.0, -1.0])  # the tool points down
            for q in kin.ik(T, near=np.array([-1.57, -1.3, 1.6, -1.9, -1.57, 0.0]))[:2]:
                if world.valid(q, clearance):
                    return q

    queries, straight = [], 0
    while len(queries) < args.queries:
        a, b = free_config(), free_config()
        if edge_valid(a, b, lambda q: world.valid(q, clearance)):
            straight += 1
            continue
        queries.append((a, b))
    print(
        f"{len(queries)} queries with the straight line blocked ({straight} drawn pairs were "
        f"free in a straight line and skipped); clearance {clearance * 100:.1f} cm"
    )
    lower, upper = kin.lower, kin.upper
    results = {}
    for planner in (RRTConnect(), OMPLRRTConnect()):
        rows = []
        for i, (a, b) in enumerate(queries):
            checks["n"] = 0
            started = time.perf_counter()
            result = planner.plan(
                a, b, valid, lower=lower, upper=upper, seed=args.seed * 1000 + i,
                time_limit=args.time_limit,
            )  # fmt: skip
            seconds = time.perf_counter() - started
            ok = result.ok and certified(result.path, lambda q: world.valid(q, 0.0))
            rows.append(
                {
                    "ok": ok,
                    "time": seconds,
                    "length": path_length(result.path) if result.ok else None,
                    "checks": checks["n"],
                    "path": result.path,
                }
            )
        results[planner.name] = rows
    print()
    print("| planner | success | median time ms | p90 time ms | median path rad | median checks |")
    print("|---|---|---|---|---|---|")
    medians = {}
    for name, rows in results.items():
        times = [r["time"] * 1000 for r in rows]
        lengths = [r["length"] for r in rows if r["ok"]]
        success = sum(r["ok"] for r in rows)
        medians[name] = statistics.median(times)
        print(
            f"| {name} | {success}/{len(rows)} | {statistics.median(times):.1f} | "
            f"{percentile(times, 90):.1f} | {statistics.median(lengths):.2f} | "
            f"{statistics.median([r['checks'] for r in rows]):.0f} |"
        )
    ratio = medians["rrtconnect"] / medians["ompl"]
    print(f"\nmedian planning time, foonkit / OMPL: {ratio:.2f}x (below 1: foonkit is faster)")
    timings = []
    for r in results["rrtconnect"]:
        if r["ok"]:
            started = time.perf_counter()
            retime(r["path"], VELOCITY_LIMIT, ACCELERATION_LIMIT)
            timings.append((time.perf_counter() - started) * 1000)
    print(
        f"TOPP-RA per trajectory: median {statistics.median(timings):.1f} ms, p90 "
        f"{percentile(timings, 90):.1f} ms over {len(timings)} paths"
    )
    world.close()


if __name__ == "__main__":
    main()
