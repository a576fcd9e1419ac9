"""How fast the command line starts: ``foonkit --help`` and ``foonkit validate`` of a 2-unit plan.

Baseline, measured in the same run: the same two commands run by an earlier foonkit taken from
git (``--baseline REV``, by default the last commit before the command line's start-up work,
whose ``--help`` took about 0.6 s), in the same environment. Both run with their bytecode
compiled first, as an installed package has it (``PYTHONDONTWRITEBYTECODE`` would otherwise
make every run compile foonkit's modules again). Prints the median wall-clock and CPU time of
each over ``--repeat`` runs (separate processes) and the ratio baseline / now.

    .venv/bin/python bench/cli_startup.py --repeat 20
"""

from __future__ import annotations

import argparse
import compileall
import io
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PLAN = REPO / "tests" / "fixtures" / "valid" / "pour_water.json"
#: the last commit before the command line imported its stages lazily
BASELINE = "477a59c^"
#: runs the foonkit found in the folder given first: an editable install's finder, which would
#: take precedence over the path, is removed from the import system first
CLI = (
    "import sys; root = sys.argv.pop(1); "
    "sys.meta_path[:] = [f for f in sys.meta_path if 'editable' not in repr(f)]; "
    "sys.path.insert(0, root); from foonkit.cli import main; sys.exit(main(sys.argv[1:]))"
)


def run(root: Path, args: list[str], env: dict[str, str]) -> tuple[float, float]:
    """Wall-clock and CPU seconds of one fresh process running the foonkit under ``root``."""
    before = os.times()
    start = time.perf_counter()
    subprocess.run(
        [sys.executable, "-c", CLI, str(root), *args],
        check=True,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    wall = time.perf_counter() - start
    after = os.times()
    return wall, (after.children_user - before.children_user) + (
        after.children_system - before.children_system
    )


def median_of(repeat: int, root: Path, args: list[str], env: dict[str, str]) -> tuple[float, float]:
    walls, cpus = zip(*(run(root, args, env) for _ in range(repeat)), strict=True)
    return statistics.median(walls), statistics.median(cpus)


def extract(rev: str, folder: Path) -> Path:
    """The ``foonkit`` package of ``rev``, unpacked under ``folder`` and byte-compiled."""
    archive = subprocess.run(
        ["git", "-C", str(REPO), "archive", rev, "foonkit"], check=True, capture_output=True
    ).stdout
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(folder, filter="data")
    compileall.compile_dir(folder / "foonkit", quiet=1)
    return folder


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=10)
    parser.add_argument("--baseline", default=BASELINE, help="git revision to compare against")
    args = parser.parse_args()
    compileall.compile_dir(REPO / "foonkit", quiet=1)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    cases = {"foonkit --help": ["--help"], "foonkit validate (2 units)": ["validate", str(PLAN)]}
    with tempfile.TemporaryDirectory() as tmp:
        old = extract(args.baseline, Path(tmp))
        print(f"median of {args.repeat} runs each; baseline: foonkit at {args.baseline}")
        print(
            f"{'command':28s} {'now wall':>9s} {'now cpu':>8s} {'baseline wall':>14s} "
            f"{'baseline / now':>15s}"
        )
        for name, argv in cases.items():
            median_of(1, REPO, argv, env)  # warm the file cache
            median_of(1, old, argv, env)
            now_wall, now_cpu = median_of(args.repeat, REPO, argv, env)
            old_wall, _ = median_of(args.repeat, old, argv, env)
            print(
                f"{name:28s} {now_wall:8.3f}s {now_cpu:7.3f}s {old_wall:13.3f}s "
                f"{old_wall / now_wall:14.1f}x"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
