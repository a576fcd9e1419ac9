"""``foonkit eval pose``: the model's poses against the true poses of synthetic recordings.

Each visible part instance of each frame (true instance masks, see :mod:`.data`) is
estimated on its own, as a pose benchmark does (no tracking, no smoothing), and scored with
ADD, ADD-S and ADD under the part's best symmetry (:mod:`foonkit.metrics.pose`); figures per
object model and over all. ADD-S finds each moved model point's nearest point on a dense
sample of the true surface (1.5 mm spacing), so that the spacing of the 2,000 model points
(1-2 cm on a table top) is not counted as error.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from foonkit.io.recording import Recording
from foonkit.metrics.pose import add, adds, summarise
from foonkit.plugins import Progress

from .data import _truth, instance_masks, recordings_of
from .estimate import Estimator
from .objects import dense_surface, model_key


def evaluate(
    data: Path,
    *,
    split: str,
    weights: Path,
    device: str = "cpu",
    refine: int | None = None,
    stride: int = 1,
    progress: Progress | None = None,
) -> dict:
    estimator = Estimator(weights, device=device, refine=refine)
    recordings = recordings_of(data, split)
    rows: dict[str, dict[str, list[float]]] = {}
    frames = 0
    seconds = 0.0
    for r, path in enumerate(recordings):
        rec = Recording(path)
        furniture, truth = _truth(rec)
        for i in range(0, len(rec), stride):
            if not truth[i].poses:
                continue
            rgb, depth = rec.rgb(i), rec.depth(i)
            masks = instance_masks(rec, i, furniture, truth[i], estimator.models, depth)
            jobs = [
                (part, m, model_key(furniture, part))
                for part, m in sorted(masks.items())
                if part in truth[i].poses and estimator.knows(model_key(furniture, part))
            ]
            started = time.perf_counter()
            results = estimator.estimate(
                rgb, depth, rec.camera.K, [(m, key) for _, m, key in jobs], seed=i
            )
            seconds += time.perf_counter() - started
            frames += 1
            for (part, _, key), res in zip(jobs, results, strict=True):
                if res is None:  # too few depth pixels: not an estimate, not scored
                    continue
                model = estimator.models[key]
                T_true = truth[i].poses[part]
                row = rows.setdefault(key, {"add": [], "adds": [], "add_sym": []})
                row["add"].append(add(model.points, res.T, T_true))
                row["adds"].append(adds(model.points, res.T, T_true, dense_surface(key)))
                row["add_sym"].append(
                    min(add(model.points, res.T @ g, T_true) for g in model.symmetries)
                )
        if progress is not None:
            progress(r + 1, len(recordings))
    every = {k: [v for row in rows.values() for v in row[k]] for k in ("add", "adds", "add_sym")}
    result = summarise(every["add"], every["adds"])
    result["add_sym_auc"] = summarise(every["add_sym"], every["add_sym"])["add_auc"]
    result["classes"] = []
    for key, row in sorted(rows.items()):
        entry = {"object": key, **summarise(row["add"], row["adds"])}
        entry["add_sym_auc"] = summarise(row["add_sym"], row["add_sym"])["add_auc"]
        result["classes"].append(entry)
    result.update(
        {
            "recordings": len(recordings),
            "frames": frames,
            "split": split,
            "model": str(weights),
            "config": estimator.config.name,
            "refine": estimator.refine,
            "seconds_per_frame": round(seconds / frames, 4) if frames else None,
            "median_adds_cm": round(100 * float(np.median(every["adds"])), 3)
            if every["adds"]
            else None,
        }
    )
    return result
