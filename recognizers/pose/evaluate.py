"""``foonkit eval pose``: the model's poses against the true poses of synthetic recordings.

Each visible part instance of each frame (true instance masks, see :mod:`.data`) is
estimated on its own, as a pose benchmark does (no tracking, no smoothing), and scored with
ADD, ADD-S and ADD under the part's best symmetry (:mod:`foonkit.metrics.pose`); figures per
object model and over all. ADD-S finds each moved model point's nearest point on a dense
sample of the true surface (1.5 mm spacing), so that the spacing of the 2,000 model points
(1-2 cm on a table top) is not counted as error.

With ``masks_from`` (a recognizer's detections of each recording) the masks are predicted,
as in the YCB-Video protocol, where the pose networks see PoseCNN's segmentation: each
predicted class mask is split into pieces as at inference (:func:`.instances.split_instances`,
:func:`.instances.drop_bleed`), and each true instance is matched to the piece of its class
it overlaps most (one piece per instance, IoU at least :data:`MATCH_IOU`). Every visible
true instance is scored: one without a matched piece, or whose piece gives no estimate, is
a miss and counts as a failure (an error above every threshold); ``found`` holds the figures
over the instances that were not missed. Both masks give the same instances to every model,
so models compare fairly under either.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from foonkit.errors import InputError
from foonkit.io.recording import Recording
from foonkit.metrics.pose import add, adds, summarise
from foonkit.plugins import Progress
from foonkit.schema.detections import Detections

from .data import _truth, instance_masks, recordings_of
from .estimate import Estimator
from .instances import drop_bleed, split_instances
from .objects import bundled_furniture_object, dense_surface, model_key
from .pipeline import class_masks_of_detections

#: A true instance is found when a predicted piece of its class overlaps it by this IoU.
MATCH_IOU = 0.5


def matched_pieces(
    class_masks: dict[str, np.ndarray],
    depth: np.ndarray,
    true_masks: dict[str, np.ndarray],
    label_of: dict[str, str],
) -> dict[str, np.ndarray]:
    """True part id -> the predicted piece it is matched to (see the module docstring).

    ``class_masks``: class label -> predicted (H, W) bool mask; ``true_masks``: part id ->
    true instance mask; ``label_of``: part id -> class label. Pairs are taken by IoU, highest
    first, each piece and each part at most once; parts left without one are absent."""
    everything = np.zeros(depth.shape, dtype=bool)
    for m in class_masks.values():
        everything |= m
    pairs = []
    pieces: list[np.ndarray] = []
    for label, mask in sorted(class_masks.items()):
        mine = drop_bleed(split_instances(mask, depth), everything, depth)
        first = len(pieces)
        pieces += mine
        for part, truth in true_masks.items():
            if label_of.get(part) != label:
                continue
            area = int(truth.sum())
            for k, piece in enumerate(mine, start=first):
                inter = int((piece & truth).sum())
                if inter:
                    pairs.append((inter / (area + int(piece.sum()) - inter), part, k))
    out: dict[str, np.ndarray] = {}
    used: set[int] = set()
    for iou, part, k in sorted(pairs, key=lambda p: (-p[0], p[1], p[2])):
        if iou < MATCH_IOU or part in out or k in used:
            continue
        out[part] = pieces[k]
        used.add(k)
    return out


def evaluate(
    data: Path,
    *,
    split: str,
    weights: Path,
    device: str = "cpu",
    refine: int | None = None,
    stride: int = 1,
    masks_from: Callable[[Path], Detections] | None = None,
    masks_name: str = "truth",
    progress: Progress | None = None,
) -> dict:
    """The figures of the module docstring; ``masks_from`` gives a recording's detections
    with predicted part masks (``masks_name`` names where they come from), or None for the
    recordings' true instance masks."""
    estimator = Estimator(weights, device=device, refine=refine)
    recordings = recordings_of(data, split)
    rows: dict[str, dict[str, list[float]]] = {}
    frames = 0
    missed = 0
    seconds = 0.0
    for r, path in enumerate(recordings):
        rec = Recording(path)
        furniture, truth = _truth(rec)
        predicted = None
        if masks_from is not None:
            detections = masks_from(path)
            if not any(o.mask is not None for f in detections.frames or [] for o in f.objects):
                raise InputError(
                    f"expected detections with part masks from {masks_name!r}, found none",
                    where=str(path),
                )
            predicted = {f.index: f for f in detections.frames or []}
            furn = bundled_furniture_object(furniture)
            label_of = {p.id: p.label for p in furn.parts}
            shape = (rec.camera.height, rec.camera.width)
        for i in range(0, len(rec), stride):
            if not truth[i].poses:
                continue
            rgb, depth = rec.rgb(i), rec.depth(i)
            masks = instance_masks(rec, i, furniture, truth[i], estimator.models, depth)
            masks = {
                part: m
                for part, m in masks.items()
                if part in truth[i].poses and estimator.knows(model_key(furniture, part))
            }
            scored = sorted(masks)
            if predicted is not None:
                frame = predicted.get(i)
                class_masks = (
                    class_masks_of_detections(frame, shape, f"{path}: /frames/{i}")
                    if frame is not None
                    else {}
                )
                masks = matched_pieces(class_masks, depth, masks, label_of)
            jobs = [
                (part, masks[part], model_key(furniture, part)) for part in scored if part in masks
            ]
            started = time.perf_counter()
            results = estimator.estimate(
                rgb, depth, rec.camera.K, [(m, key) for _, m, key in jobs], seed=i
            )
            seconds += time.perf_counter() - started
            frames += 1
            estimates = {part: res for (part, _, _), res in zip(jobs, results, strict=True)}
            for part in scored:
                key = model_key(furniture, part)
                res = estimates.get(part)
                if res is None and predicted is None:
                    continue  # too few depth pixels in the true mask: not scored
                row = rows.setdefault(key, {"add": [], "adds": [], "add_sym": []})
                if res is None:  # no matched piece, or no estimate from it: a failure
                    missed += 1
                    for values in row.values():
                        values.append(np.inf)
                    continue
                model = estimator.models[key]
                T_true = truth[i].poses[part]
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
    if masks_from is not None:  # the same figures over the instances that were found
        hit = {k: [v for v in values if np.isfinite(v)] for k, values in every.items()}
        result["found"] = summarise(hit["add"], hit["adds"])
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
            "masks": masks_name,
            "missed": missed,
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
