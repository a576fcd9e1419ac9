"""How fast the command line starts: ``foonkit --help`` and ``foonkit validate`` of a 2-unit plan.

Baseline, measured in the same run: the same two commands with every foonkit stage imported
before the command line starts (``--eager``), which is what the command line did before its
commands imported their stages lazily. Prints the median wall-clock and CPU time of each over
``--repeat`` runs (separate processes) and the ratio eager / lazy.

    .venv/bin/python bench/cli_startup.py --repeat 10
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PLAN = REPO / "tests" / "fixtures" / "valid" / "pour_water.json"

#: what the command line imported before any command ran, before the imports became lazy
EAGER = (
    "import foonkit.check.load, foonkit.check.domain, foonkit.check.detections, "
    "foonkit.check.scene, foonkit.decode.build, foonkit.decode.viterbi, foonkit.domains, "
    "foonkit.graph.merge, foonkit.graph.retrieve, foonkit.graph.export, foonkit.io.ikea_asm, "
    "foonkit.metrics.actions, foonkit.metrics.plans, foonkit.pipeline, foonkit.synth.generate, "
    "foonkit.plugins; "
)


def run(code: str, args: list[str]) -> tuple[float, float]:
    """Wall-clock and CPU seconds of one fresh process."""
    before = os.times()
    start = time.perf_counter()
    subprocess.run(
        [sys.executable, "-c", code, *args],
        check=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    wall = time.perf_counter() - start
    after = os.times()
    return wall, (after.children_user - before.children_user) + (
        after.children_system - before.children_system
    )


def median_of(repeat: int, code: str, args: list[str]) -> tuple[float, float]:
    walls, cpus = zip(*(run(code, args) for _ in range(repeat)), strict=True)
    return statistics.median(walls), statistics.median(cpus)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=10)
    args = parser.parse_args()
    cli = "import sys; from foonkit.cli import main; sys.exit(main(sys.argv[1:]))"
    cases = {"foonkit --help": ["--help"], "foonkit validate (2 units)": ["validate", str(PLAN)]}
    print(f"median of {args.repeat} runs each; baseline: every stage imported first (eager)")
    print(f"{'command':28s} {'lazy wall':>10s} {'lazy cpu':>9s} {'eager wall':>11s} {'ratio':>6s}")
    for name, argv in cases.items():
        median_of(1, cli, argv)  # warm the file cache
        lazy_wall, lazy_cpu = median_of(args.repeat, cli, argv)
        eager_wall, _ = median_of(args.repeat, EAGER + cli, argv)
        print(
            f"{name:28s} {lazy_wall:9.3f}s {lazy_cpu:8.3f}s {eager_wall:10.3f}s "
            f"{eager_wall / lazy_wall:5.1f}x"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
