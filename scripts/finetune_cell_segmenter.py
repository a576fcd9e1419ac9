"""Fine-tune hfswin's part segmentation on the pybullet cell's setup-camera frames (from
``scripts/cell_dataset.py``) into a separate model for the robot's camera.

Run (under ``nice -n 10``, one thread)::

    .venv/bin/python scripts/finetune_cell_segmenter.py --data DIR \
        -o examples/ikea/models/hfswin_cell.safetensors [--steps 1000] [--max-cpu-minutes 30] \
        [--input-size 256x192] [--weights examples/ikea/models/hfswin.safetensors]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path


def main() -> int:
    from foonkit.recognizers.hfswin.finetune import finetune_segmentation

    from foonkit.errors import FoonkitError
    from foonkit.resources import model_file

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True, type=Path)
    parser.add_argument("-o", "--out", required=True, type=Path)
    parser.add_argument("--weights", type=Path, default=None, help="default: the bundled model")
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--max-cpu-minutes", type=float, default=30.0)
    parser.add_argument("--input-size", default="256x192", help="WIDTHxHEIGHT")
    parser.add_argument("--batch-size", type=int, default=8)
    parser.add_argument("--lr", type=float, default=3e-4)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    try:
        width, height = (int(v) for v in args.input_size.lower().split("x"))
    except ValueError:
        print(
            f"error: expected --input-size WIDTHxHEIGHT, found {args.input_size!r}", file=sys.stderr
        )
        return 2
    started = time.perf_counter()

    def progress(step, total, figures):
        if step % 20 == 0 or step == total:
            elapsed = time.perf_counter() - started
            print(f"step {step}/{total} loss {figures['loss']:.4f} ({elapsed:.0f} s)", flush=True)

    try:
        summary = finetune_segmentation(
            args.data,
            args.weights or model_file("hfswin.safetensors"),
            args.out,
            steps=args.steps,
            max_cpu_seconds=args.max_cpu_minutes * 60.0,
            input_size=(width, height),
            batch_size=args.batch_size,
            lr=args.lr,
            seed=args.seed,
            note="part masks of the pybullet cell's setup camera (foonkit execute --pose-source "
            "estimator); the action heads are the base model's, not trained on these frames",
            progress=progress,
        )
    except FoonkitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(
        f"wrote {args.out}: {summary['steps']} steps on {summary['frames']} frames, "
        f"{summary['cpu_seconds']} CPU s, final loss {summary['final_loss']}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
