"""Benchmark: load, merge and validate real FOON data.

Loads FOON-111 (111 files) and the 13,574-unit MPII FOON from ../shared/data/foon, merges each
at level 3 and validates the merged network. The baseline, measured in the same run, is a naive
loader: the same parser, then duplicate removal by comparing each new unit with every unit kept
so far (the quadratic scan the reference FOON tools do). Prints times and the ratio.

    .venv/bin/python bench/foon_load.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import sys
import time
from functools import partial
from pathlib import Path

from foonkit.check.plan import check_plan
from foonkit.graph.identity import object_key
from foonkit.graph.merge import merge_plans
from foonkit.io.foon_text import read_foon_text

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "foon"
FOON_111 = DATA / "davidpaulius-foon_api" / "FOON-111"
MPII = DATA / "davidpaulius-foon_api-java-prototype" / "max_planck_revised-3.1.2017.txt"


def load(paths):
    return [read_foon_text(p)[0] for p in paths]


def naive_dedupe(plans):
    """Quadratic baseline: each unit is compared with every unit kept so far."""

    def unit_view(plan, unit, objects, actions):
        return (
            [object_key(objects[r.object]) for r in unit.inputs],
            actions[unit.action].label,
            [object_key(objects[r.object]) for r in unit.outputs],
        )

    def same(a, b):
        return (
            a[1] == b[1]
            and len(a[0]) == len(b[0])
            and len(a[2]) == len(b[2])
            and all(x in b[0] for x in a[0])
            and all(x in a[0] for x in b[0])
            and all(x in b[2] for x in a[2])
            and all(x in a[2] for x in b[2])
        )

    kept = []
    for plan in plans:
        objects = {n.id: n for n in plan.objects}
        actions = {a.id: a for a in plan.actions}
        for unit in plan.units:
            view = unit_view(plan, unit, objects, actions)
            if not any(same(view, k) for k in kept):
                kept.append(view)
    return kept


def best_of(repeat, fn):
    best, result = float("inf"), None
    for _ in range(repeat):
        start = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - start)
    return best, result


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    if not FOON_111.is_dir() or not MPII.is_file():
        print(f"shared FOON data not found under {DATA}", file=sys.stderr)
        return 2
    files = sorted(FOON_111.glob("*.txt"))
    rows = []
    inputs = (("FOON-111 (111 files)", files, 0.5), ("MPII (1 file)", [MPII], 2.0))
    for name, paths, target in inputs:
        t_load, plans = best_of(args.repeat, partial(load, paths))
        t_merge, merged = best_of(args.repeat, partial(merge_plans, plans, level=3))
        t_validate, _ = best_of(args.repeat, partial(check_plan, merged))
        t_naive, kept = best_of(1, partial(naive_dedupe, plans))
        assert len(kept) == len(merged.units), (len(kept), len(merged.units))
        ours = t_load + t_merge
        rows.append(
            (
                name,
                sum(len(p.units) for p in plans),
                len(merged.units),
                t_load,
                t_merge,
                ours,
                target,
                t_validate,
                t_load + t_naive,
                (t_load + t_naive) / ours,
            )
        )
    print(
        f"{'input':22} {'units':>6} {'distinct':>8} {'load s':>7} {'merge s':>7} "
        f"{'total s':>7} {'target':>6} {'valid. s':>8} {'naive s':>8} {'speed-up':>8}"
    )
    for r in rows:
        print(
            f"{r[0]:22} {r[1]:6d} {r[2]:8d} {r[3]:7.3f} {r[4]:7.3f} {r[5]:7.3f} "
            f"{'<' + str(r[6]):>6} {r[7]:8.3f} {r[8]:8.2f} {r[9]:7.1f}x"
        )
    print("speed-up = naive (same parser + quadratic pairwise dedupe) / foonkit (load + merge)")
    ok = all(r[5] < r[6] and r[7] < 1.0 for r in rows)
    print("targets met" if ok else "TARGETS MISSED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
