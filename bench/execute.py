"""The demo's true plan executed in pybullet over many placement seeds.

For each seed it runs ``foonkit execute examples/ikea/demo/plan.json --sim pybullet --seed N``
(the CLI, as a user would) and then checks the run itself, independently of the executor's
verdict: the final poses in ``final_state.json`` against the assembled poses of ``parts.json``
(each leg relative to the table top, within 1 cm and 5 degrees). Reported: success rate (both
ways), per-leg position and rotation errors, wall time per run and simulated time.

Baseline, measured in the same run: the human demonstration the plan came from (its last
action's end time in the plan), against the robot's simulated execution time.

With ``--pose-source simulation,estimator`` each seed runs once per pose source (the
simulation's poses with noise, the default; foonkit's own estimator on the setup camera), so
the estimator is measured against the simulation's poses in the same run.

Run: ``.venv/bin/python bench/execute.py [--seeds 0-9] [--planner rrtconnect|ompl]
[--pose-source simulation,estimator]``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def seeds_of(text: str) -> list[int]:
    out = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out += list(range(int(lo), int(hi or lo) + 1))
    return out


def demo_seconds(plan: dict) -> float:
    """End time of the plan's last action (``m:ss.cc``)."""
    last = max(plan["actions"], key=lambda a: a["span"]["end"])
    minutes, seconds = last["end_time"].split(":")
    return int(minutes) * 60 + float(seconds)


def check_final_state(final_state: Path, furniture_folder: Path) -> dict[str, tuple[float, float]]:
    """Part -> (position error m, rotation error rad) of its pose relative to the table top
    against the assembled one, computed here from the files alone."""
    from foonkit.compile.assembly import read_final_state
    from foonkit.geometry import pose_error, relative_pose
    from foonkit.io.furniture import load_furniture

    furniture = load_furniture(furniture_folder)
    final = read_final_state(final_state)
    top = furniture.part("table_top")
    out = {}
    for part in furniture.legs:
        T_top_part = relative_pose(final["table_top"], final[part.id])
        T_top_assembled = relative_pose(top.T_top_part, part.T_top_part)
        out[part.id] = pose_error(T_top_part, T_top_assembled)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0-9")
    parser.add_argument("--planner", default="rrtconnect")
    parser.add_argument("--keep", type=Path, help="keep each run's trace here")
    parser.add_argument(
        "--pose-source",
        default="simulation",
        help="pose sources to run each seed with, comma-separated: simulation, estimator",
    )
    args = parser.parse_args()
    sources = [s.strip() for s in args.pose_source.split(",") if s.strip()]

    from foonkit.resources import example, furniture_dir

    plan_path = example("ikea/demo") / "plan.json"
    plan = json.loads(plan_path.read_text())
    human = demo_seconds(plan)
    furniture = furniture_dir("side_table")
    rows = []
    for seed, source in ((seed, s) for seed in seeds_of(args.seeds) for s in sources):
        with tempfile.TemporaryDirectory() as tmp:
            name = f"seed{seed}" if len(sources) == 1 else f"{source}-seed{seed}"
            folder = Path(tmp) if args.keep is None else args.keep / name
            folder.mkdir(parents=True, exist_ok=True)
            trace_path = folder / "trace.json"
            started = time.perf_counter()
            cmd = [sys.executable, "-m", "foonkit", "execute", str(plan_path), "--sim"]
            cmd += ["pybullet", "--seed", str(seed), "--planner", args.planner]
            cmd += ["--pose-source", source, "-o", str(trace_path)]
            run = subprocess.run(cmd, capture_output=True, text=True)
            wall = time.perf_counter() - started
            trace = json.loads(trace_path.read_text()) if trace_path.is_file() else {}
            errors = (
                check_final_state(folder / "final_state.json", furniture)
                if (folder / "final_state.json").is_file()
                else {}
            )
        ok = bool(errors) and all(p <= 0.01 and r <= np.radians(5) for p, r in errors.values())
        sim = (trace.get("extra") or {}).get("simulated_seconds") or 0.0
        cpu = (trace.get("extra") or {}).get("cpu_seconds") or 0.0
        planning = sum(
            (rec.get("planning_time") or 0.0)
            for unit in trace.get("units", [])
            for rec in unit.get("primitives", [])
        )
        rows.append(
            {
                "seed": seed,
                "source": source,
                "exit": run.returncode,
                "executor_success": bool(trace.get("success")),
                "checked_success": ok,
                "errors": errors,
                "wall": wall,
                "sim": sim,
                "cpu": cpu,
                "planning": planning,
                "message": trace.get("message"),
            }
        )
        worst = max((e[0] for e in errors.values()), default=float("nan"))
        verdict_text = "ok" if trace.get("success") else "FAIL"
        check_text = "ok" if ok else "FAIL"
        note = f" -- {trace.get('message')}" if trace.get("message") else ""
        print(
            f"seed {seed} ({source}): exit {run.returncode}, executor {verdict_text}, "
            f"final_state check {check_text}, worst leg {worst * 1000:.1f} mm, "
            f"{wall:.0f} s wall, {cpu:.0f} s CPU, "
            f"{sim:.0f} s simulated{note}",
            flush=True,
        )
    for source in sources:
        print()
        summarise([r for r in rows if r["source"] == source], source, human)


def summarise(rows: list[dict], source: str, human: float) -> None:
    n = len(rows)
    checked = sum(r["checked_success"] for r in rows)
    verdict = sum(r["executor_success"] for r in rows)
    pos = [e[0] * 1000 for r in rows for e in r["errors"].values()]
    rot = [np.degrees(e[1]) for r in rows for e in r["errors"].values()]
    walls = [r["wall"] for r in rows]
    sims = [r["sim"] for r in rows if r["sim"]]
    print(
        f"{source}: runs {n}; success (final_state.json vs parts.json): {checked}/{n}; "
        f"executor: {verdict}/{n}"
    )
    if pos:
        print(
            f"leg position error mm: median {statistics.median(pos):.2f}, max {max(pos):.2f}; "
            f"rotation deg: median {statistics.median(rot):.2f}, max {max(rot):.2f}"
        )
    cpus = [r["cpu"] for r in rows if r["cpu"]]
    if cpus:
        print(f"executor CPU s per run: median {statistics.median(cpus):.0f}, max {max(cpus):.0f}")
    print(
        f"wall s per run: median {statistics.median(walls):.0f}, max {max(walls):.0f}; "
        f"planning s per run: median {statistics.median([r['planning'] for r in rows]):.1f}"
    )
    if sims:
        med = statistics.median(sims)
        print(
            f"simulated s per run: median {med:.0f}; baseline (the human demonstration): "
            f"{human:.1f} s -> robot/human {med / human:.2f}x; wall/simulated "
            f"{statistics.median(walls) / med:.2f}x"
        )


if __name__ == "__main__":
    main()
