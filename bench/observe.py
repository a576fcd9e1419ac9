"""How well the pybullet executor localises the parts of its cell from the setup camera.

For each placement seed the cell is built as ``foonkit execute --sim pybullet --seed N`` builds
it, and every part is observed once at the start, by two pose sources measured in the same
run:

* ``estimator`` (``--pose-source estimator``): hfswin part masks and the pose estimator on the
  setup camera's rendered RGB-D image, instances matched to the part ids, legs placed along
  their axis by the ends the camera sees (printed: how many by both ends, one end, ...);
* ``simulation`` (the default, the baseline): the simulation's poses with the default noise
  (2 mm, 0.5 degrees), averaged over the 8 frames a skill takes, as the skills see them.

Errors are against the simulation's true poses: the distance between box centres and the
smallest rotation over the part's box symmetries (a leg turned a quarter about its axis is
the same leg). Also printed: whether the identical legs got the right ids, and the CPU time
of one look through the chain.

Run: ``.venv/bin/python bench/observe.py [--seeds 1-5]``.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from bench.execute import seeds_of  # noqa: E402


def program():
    from foonkit.check.load import load_document
    from foonkit.compile import compile_plan
    from foonkit.resources import default_scene, example

    plan = load_document(example("ikea/demo") / "plan.json", "plan")
    return compile_plan(plan, default_scene("side_table"))


def measure(seed: int, prog) -> dict:
    """Part -> {source: (position m, rotation rad)} and the chain's CPU seconds."""
    from foonkit.executors.pybullet.observe import PartShape, SimulatedPoses
    from foonkit.executors.pybullet.skills import FRAMES
    from scipy.spatial.transform import Rotation

    from foonkit.plugins import executor

    backend = executor("pybullet", seed=seed, pose_source="estimator")
    backend.setup(prog)
    try:
        parts = sorted(backend.cell.true_poses())
        T_camera_world = np.linalg.inv(backend.T_world_camera)
        truth = {k: T_camera_world @ T for k, T in backend.cell.true_poses().items()}
        shapes = {p.id: PartShape.of(p) for p in backend.furniture.parts}
        started = time.process_time()
        estimated = backend.pose_source.observe(parts)
        cpu = time.process_time() - started
        along = dict(backend.pose_source.along)
        simulated = SimulatedPoses(
            backend.cell.true_poses, backend.T_world_camera, np.random.default_rng([seed, 1])
        )
        looks = [simulated.observe(parts) for _ in range(FRAMES)]
        averaged = {}
        for k in parts:
            T = np.eye(4)
            T[:3, 3] = np.mean([look[k][:3, 3] for look in looks], axis=0)
            R = Rotation.from_matrix(np.array([look[k][:3, :3] for look in looks]))
            T[:3, :3] = R.mean().as_matrix()
            averaged[k] = T
    finally:
        backend.teardown()
    out = {}
    for k in parts:
        out[k] = {
            "estimator": shapes[k].error(estimated[k], truth[k]),
            "simulation": shapes[k].error(averaged[k], truth[k]),
        }
    # the right id: the estimate of leg#k is nearer leg#k's true centre than any other leg's
    swapped = 0
    for k in parts:
        same = [j for j in parts if shapes[j].label == shapes[k].label]
        centre = shapes[k].centre_of(estimated[k])
        nearest = min(same, key=lambda j: np.linalg.norm(shapes[j].centre_of(truth[j]) - centre))
        swapped += nearest != k
    return {"errors": out, "cpu": cpu, "swapped": swapped, "along": along}


def summary(values: list[float]) -> str:
    values = sorted(values)
    p90 = values[min(len(values) - 1, math.ceil(0.9 * len(values)) - 1)]
    return f"{statistics.median(values):7.2f} {p90:7.2f} {values[-1]:7.2f}"


def main() -> None:
    from foonkit.executors.pybullet.observe import ObservationFailed

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="1-5", help="placement seeds, e.g. 1-5 or 1,3,7")
    args = parser.parse_args()
    prog = program()
    rows = {}
    cpu, swapped, failed, along = [], 0, [], {}
    for seed in seeds_of(args.seeds):
        try:
            result = measure(seed, prog)
        except ObservationFailed as exc:
            failed.append(seed)
            print(f"seed {seed}: the estimator's first look failed: {exc}")
            continue
        cpu.append(result["cpu"])
        swapped += result["swapped"]
        for how, n in result["along"].items():
            along[how] = along.get(how, 0) + n
        worst = max(e["estimator"][0] for e in result["errors"].values())
        print(
            f"seed {seed}: worst estimator error {worst * 1000:.1f} mm, "
            f"{result['swapped']} ids swapped, one look {result['cpu']:.2f} CPU s"
        )
        for part, errors in result["errors"].items():
            label = part.split("#")[0]
            for source, (position, rotation) in errors.items():
                rows.setdefault((label, source), []).append((position, rotation))
    print()
    print(
        f"{'part':10} {'source':11} {'n':>3}  position mm: median p90 max"
        "  rotation deg: median p90 max"
    )
    for (label, source), values in sorted(rows.items()):
        pos = summary([1000 * p for p, _ in values])
        rot = summary([math.degrees(r) for _, r in values])
        print(f"{label:10} {source:11} {len(values):3}  {pos}   {rot}")
    print()
    for label in sorted({label for label, _ in rows}):
        est = statistics.median(p for p, _ in rows[(label, "estimator")])
        sim = statistics.median(p for p, _ in rows[(label, "simulation")])
        print(f"{label}: median position error estimator / simulation-with-noise {est / sim:.2f}x")
    print(f"ids swapped among identical parts: {swapped}")
    print(f"legs placed along their axis by: {along or 'nothing (no leg estimated)'}")
    print(f"seeds whose first look failed (a part missing or implausible): {failed or 'none'}")
    print(f"CPU seconds per look (render, hfswin, pose): median {statistics.median(cpu):.2f}")


if __name__ == "__main__":
    main()
