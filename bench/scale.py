"""Benchmark: how foonkit's cost grows with its input.

Each step is one ``foonkit`` command in its own process; the bench prints its wall-clock and
CPU time and its peak memory (the process's maximum resident set), against input size:

* the MPII FOON network (13,574 units) at 1x, 10x and 50x (``bench/scale_inputs.py``: copies
  with their own object labels), as FOON text and as plan JSON: ``info`` and ``validate``.
  Baseline, measured in the same run: the 1x time of the same step; the bench prints each
  step's ratio to it (linear cost: the ratio equals the size) and bytes of peak memory per unit;
* a state shared by 3,000 producers and 3,000 consumers (``validate``, was 79 s), and a chain
  of 5,000 units listed goal first (``retrieve``);
* a side-table recording as 10^6 per-frame detections (97 MB): ``validate`` and ``build``.

    .venv/bin/python bench/scale.py [--sizes 1,10,50] [--no-json] [--no-extra] [--keep DIR]

It needs ``../shared/data/foon`` (the MPII file). 50x takes a few minutes and 2 GB of disk.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from bench.scale_inputs import hub_network, long_detections, reversed_chain, scaled_foon_text  # noqa: E402

FOON_DATA = REPO.parent / "shared" / "data" / "foon"
MPII = FOON_DATA / "davidpaulius-foon_api-java-prototype" / "max_planck_revised-3.1.2017.txt"
MPII_UNITS = 13_574


def measure(args: list[str]) -> dict:
    """Run ``foonkit ARGS`` once: exit code, wall and CPU seconds, peak resident MB."""
    started = time.perf_counter()
    proc = subprocess.Popen(
        [sys.executable, "-m", "foonkit", *map(str, args)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - started
    stderr = proc.stderr.read().decode(errors="replace") if proc.stderr else ""
    code = os.waitstatus_to_exitcode(status)
    return {
        "code": code,
        "wall": wall,
        "cpu": usage.ru_utime + usage.ru_stime,
        "peak_mb": usage.ru_maxrss / 1024,  # Linux: KiB
        "stderr": stderr.strip().splitlines()[-1:] if code not in (0, 1) else [],
    }


#: peak MB of a command on a two-unit plan (the process itself: Python, pydantic, foonkit)
FLOOR = {"peak_mb": 0.0}


def row(name: str, units: int | None, result: dict, baseline: dict | None, size: float) -> str:
    ratio = f"{result['wall'] / baseline['wall']:6.1f}" if baseline else "     -"
    held = (result["peak_mb"] - FLOOR["peak_mb"]) * 2**20
    per_unit = f"{held / units:7.0f}" if units else "      -"
    flag = "" if result["code"] in (0, 1) else f"  exit {result['code']}: {result['stderr']}"
    return (
        f"{name:<28} {size:>5g}x {units or 0:>9,} {result['wall']:8.2f} {result['cpu']:8.2f} "
        f"{result['peak_mb']:8.0f} {per_unit} {ratio}{flag}"
    )


HEADER = (
    f"{'step':<28} {'size':>6} {'units':>9} {'wall s':>8} {'cpu s':>8} {'peak MB':>8} "
    f"{'B/unit':>7} {'x 1x':>6}"
)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="1,10,50", help="multiples of the MPII network")
    parser.add_argument("--no-json", action="store_true", help="FOON text only")
    parser.add_argument("--no-extra", action="store_true", help="skip hub, chain, detections")
    parser.add_argument("--keep", type=Path, help="write the inputs here (default: a temp dir)")
    args = parser.parse_args()
    if not MPII.is_file():
        print(f"the MPII network is not here: {MPII}", file=sys.stderr)
        return 2
    sizes = [int(s) for s in args.sizes.split(",")]
    folder = args.keep or Path(tempfile.mkdtemp(prefix="foonkit-scale-"))
    folder.mkdir(parents=True, exist_ok=True)
    load = os.getloadavg()[0]
    print(f"inputs in {folder}; load average {load:.1f} on {os.cpu_count()} CPUs at the start")
    FLOOR.update(measure(["validate", REPO / "tests" / "fixtures" / "valid" / "pour_water.json"]))
    floor = f"{FLOOR['wall']:.2f} s, {FLOOR['peak_mb']:.0f} MB"
    print(f"a two-unit plan: validate {floor} (the floor that B/unit leaves out)")
    print(HEADER)
    text = MPII.read_text(encoding="utf-8")
    baselines: dict[str, dict] = {}
    for size in sizes:
        foon = folder / f"mpii_{size}x.txt"
        if not foon.exists():
            foon.write_text(scaled_foon_text(text, size), encoding="utf-8")
        inputs = [("FOON text", foon)]
        if not args.no_json:
            plan = folder / f"mpii_{size}x.json"
            if not plan.exists():
                made = measure(["convert", foon, "-o", plan, "--overwrite"])
                if made["code"] != 0:
                    print(f"convert {size}x failed: {made['stderr']}", file=sys.stderr)
                    return 1
            inputs.append(("plan JSON", plan))
        for form, path in inputs:
            for step in ("info", "validate"):
                name = f"{step} ({form})"
                result = measure([step, path])
                baselines.setdefault(name, result)
                base = baselines[name] if size != sizes[0] else None
                print(row(name, size * MPII_UNITS, result, base, size), flush=True)
    if not args.no_extra:
        hub = folder / "hub_3000.json"
        hub.write_text(json.dumps(hub_network(3000)))
        print(row("validate (hub 3,000)", 6000, measure(["validate", hub]), None, 1), flush=True)
        chain = folder / "chain_5000.json"
        chain.write_text(json.dumps(reversed_chain(5000)))
        kitchen = folder / "kitchen.txt"
        kitchen.write_text("item 0\n")
        goal = ["--goal", "item 5000", "--kitchen", kitchen, "-o", folder / "tree.json"]
        result = measure(["retrieve", chain, *goal, "--overwrite"])
        print(row("retrieve (chain 5,000)", 5000, result, None, 1), flush=True)
        detections = folder / "detections_1e6.json"
        if not detections.exists():
            detections.write_text(long_detections(1_000_000))
        mb = detections.stat().st_size / 2**20
        print(f"10^6-frame detections: {mb:.0f} MB")
        print(row("validate (10^6 frames)", None, measure(["validate", detections]), None, 1))
        result = measure(["build", detections, "-o", folder / "long_plan.json", "--overwrite"])
        print(row("build (10^6 frames)", None, result, None, 1), flush=True)
    print(f"load average {os.getloadavg()[0]:.1f} at the end")
    return 0


if __name__ == "__main__":
    sys.exit(main())
