"""Part masks on the robot's setup camera: the cell's fine-tuned hfswin against the bundled
demonstration model (the baseline), on held-out frames of the pybullet cell.

The frames come from ``scripts/cell_dataset.py`` (labels from pybullet's segmentation
buffer); the held-out split's placement seeds are not among the training seeds. Printed: per
class IoU and the mean over background, table top and leg, for both models, measured in the
same run, and the ratio of their mean IoUs.

Run: ``.venv/bin/python bench/cell_segmenter.py --data DIR [--split val]``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path


def main() -> None:
    from foonkit.recognizers.hfswin.finetune import segmentation_scores

    from foonkit.resources import model_file

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True, type=Path, help="from scripts/cell_dataset.py")
    parser.add_argument("--split", default="val")
    args = parser.parse_args()
    results = {}
    for name in ("hfswin.safetensors", "hfswin_cell.safetensors"):
        started = time.process_time()
        scores = segmentation_scores(model_file(name), args.data, args.split)
        seconds = (time.process_time() - started) / max(1, scores["frames"])
        results[name] = scores
        ious = "  ".join(f"{k} {v:.3f}" for k, v in scores["iou"].items())
        print(
            f"{name:24} {scores['frames']} frames  mIoU {scores['miou']:.3f}  ({ious})  "
            f"{seconds:.2f} CPU s/frame"
        )
    base = results["hfswin.safetensors"]["miou"]
    cell = results["hfswin_cell.safetensors"]["miou"]
    print(f"mIoU cell model / bundled model: {cell / base:.2f}x")


if __name__ == "__main__":
    main()
