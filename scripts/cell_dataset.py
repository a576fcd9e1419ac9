"""Render the setup camera's training frames of the pybullet cell (see
``foonkit.executors.pybullet.cell_frames``) for the cell's part segmenter.

Run: ``.venv/bin/python scripts/cell_dataset.py -o DIR [--train 1-8] [--val 101-102]
[--random 30] [--no-execute] [--overwrite]``; the seeds of the two splits must differ from
each other (and from the seeds the executor is measured on, to keep the figures honest).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def seeds_of(text: str) -> list[int]:
    out = []
    for part in filter(None, text.split(",")):
        lo, _, hi = part.partition("-")
        out += list(range(int(lo), int(hi or lo) + 1))
    return out


def main() -> int:
    from foonkit.executors.pybullet.cell_frames import render_cell_dataset

    from foonkit.check.load import load_document
    from foonkit.compile import compile_plan
    from foonkit.errors import FoonkitError
    from foonkit.resources import default_scene, example

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--out", required=True, type=Path)
    parser.add_argument("--train", default="201-208", help="placement seeds of the train split")
    parser.add_argument("--val", default="301-302", help="placement seeds of the val split")
    parser.add_argument("--random", type=int, default=30, help="random-state frames per seed")
    parser.add_argument("--no-execute", action="store_true", help="random-state frames only")
    parser.add_argument("--overwrite", action="store_true")
    args = parser.parse_args()
    train, val = seeds_of(args.train), seeds_of(args.val)
    if set(train) & set(val):
        print(f"error: seeds in both splits: {sorted(set(train) & set(val))}", file=sys.stderr)
        return 2
    try:
        plan = load_document(example("ikea/demo") / "plan.json", "plan")
        program = compile_plan(plan, default_scene("side_table"))
        summary = render_cell_dataset(
            args.out,
            program,
            train_seeds=train,
            val_seeds=val,
            random_frames=args.random,
            execute=not args.no_execute,
            overwrite=args.overwrite,
            progress=lambda line: print(line, flush=True),
        )
    except FoonkitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    total = sum(r["frames"] for r in summary["recordings"].values())
    print(f"wrote {args.out}: {total} frames, {summary['cpu_seconds']} CPU s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
