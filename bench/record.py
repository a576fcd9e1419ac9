"""What a motion record costs: the demo's true plan executed with and without ``--record``.

Runs ``foonkit execute examples/ikea/demo/plan.json --sim pybullet --seed N -o t.json`` through
the CLI (as a user would), alternately without (the baseline) and with ``--record rec/``, and
reports per variant the CPU seconds of the command (user + system, from the child's rusage:
less sensitive than wall time to other jobs on a shared machine), the wall seconds and
whether the traces agree. For the recorded runs: the size of motion.json, of the snapshots
and of the whole folder, the number of samples, the seconds spent rendering snapshots, and
then the size of the .rrd that ``foonkit view`` writes of the record and the seconds it takes.

Run: ``.venv/bin/python bench/record.py [--seed 0] [--repeats 2] [--keep DIR]``.
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def run(command: list[str]) -> tuple[float, float]:
    """(CPU seconds, wall seconds) of ``command``, which must succeed."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    started = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True)
    wall = time.perf_counter() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        sys.exit(f"failed ({done.returncode}): {' '.join(command)}\n{done.stderr[-2000:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, wall


def strip_times(data):
    """A trace without the figures that differ from run to run (timings)."""
    if isinstance(data, dict):
        return {
            k: strip_times(v)
            for k, v in data.items()
            if k not in ("planning_time", "wall_time", "cpu_seconds", "program")
        }
    if isinstance(data, list):
        return [strip_times(v) for v in data]
    return data


def size(path: Path) -> int:
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file()) if path.is_dir() else (
        path.stat().st_size
    )  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--keep", type=Path, help="keep the runs' outputs here")
    args = parser.parse_args()

    from foonkit.resources import example

    plan = example("ikea/demo") / "plan.json"
    foonkit = [sys.executable, "-m", "foonkit"]
    cpu = {"plain": [], "record": []}
    wall = {"plain": [], "record": []}
    traces = {}
    with tempfile.TemporaryDirectory() as tmp:
        root = args.keep or Path(tmp)
        for k in range(args.repeats):
            for variant in ("plain", "record"):
                folder = root / f"{variant}{k}"
                command = foonkit + ["--quiet", "execute", str(plan), "--sim", "pybullet"]
                command += ["--seed", str(args.seed), "-o", str(folder / "t.json"), "--overwrite"]
                if variant == "record":
                    command += ["--record", str(folder / "rec")]
                c, w = run(command)
                cpu[variant].append(c)
                wall[variant].append(w)
                trace = strip_times(json.loads((folder / "t.json").read_text()))
                traces.setdefault(variant, trace)
                print(f"{variant} run {k}: {c:.1f} s CPU, {w:.1f} s wall", flush=True)
        record = root / "record0" / "rec"
        motion = json.loads((record / "motion.json").read_text())
        rrd = root / "record0" / "execution.rrd"
        c, w = run(foonkit + ["view", str(record), "-o", str(rrd), "--overwrite"])
        print()
        print(f"traces agree with and without --record: {traces['plain'] == traces['record']}")
        base, rec = statistics.median(cpu["plain"]), statistics.median(cpu["record"])
        print(
            f"CPU seconds, median of {args.repeats}: {base:.1f} without (baseline), {rec:.1f} "
            f"with --record: +{rec - base:.1f} s, {rec / base:.3f}x"
        )
        print(
            f"wall seconds, median: {statistics.median(wall['plain']):.1f} without, "
            f"{statistics.median(wall['record']):.1f} with"
        )
        print(
            f"record: {motion['duration']:.1f} s simulated, {len(motion['samples'])} samples at "
            f"{motion['rate']:g} Hz, motion.json {size(record / 'motion.json') / 1e6:.2f} MB, "
            f"snapshots {size(record / 'snapshots') / 1e6:.2f} MB "
            f"({len(list((record / 'snapshots').glob('*.png')))} images), folder "
            f"{size(record) / 1e6:.2f} MB"
        )
        print(f"foonkit view of the record: {size(rrd) / 1e6:.1f} MB .rrd in {w:.1f} s wall")


if __name__ == "__main__":
    main()
