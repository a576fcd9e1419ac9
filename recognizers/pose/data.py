"""Training and evaluation data: the objects of synthetic recordings with their true poses.

A data folder is a ``foonkit synth --count`` dataset (``splits.json`` and its recordings), a
folder of such datasets (one per furniture), or a single recording. Each visible part
instance of each frame (every ``stride``-th frame) is one sample: its network inputs
(:func:`foonkit.recognizers.pose.samples.make_sample`) and its true pose in the camera frame
(``annotations.json``). Instance masks come from ``instances/``; recordings made before
``foonkit synth`` wrote them get them from the class masks and the true poses.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from foonkit.errors import InputError
from foonkit.geometry import pose_to_matrix
from foonkit.io.recording import Recording
from foonkit.schema.common import Pose

from .config import PoseConfig
from .instances import instances_from_truth
from .objects import ObjectModel, bundled_furniture_object, furniture_of_domain, model_key
from .samples import Sample, make_sample

SPLITS = ("train", "val", "test", "all")


def recordings_of(data: Path, split: str) -> list[Path]:
    """The recordings of ``split`` under ``data`` (see the module docstring)."""
    data = Path(data)
    if split not in SPLITS:
        raise InputError(f"expected a split among {', '.join(SPLITS)}, found {split!r}")
    if (data / "camera.json").is_file():
        return [data]
    sets = (
        [data]
        if (data / "splits.json").is_file()
        else sorted(p for p in data.iterdir() if (p / "splits.json").is_file())
        if data.is_dir()
        else []
    )
    if not sets:
        raise InputError(
            "expected a recording (camera.json), a dataset (splits.json) or a folder of "
            "datasets, found none",
            where=str(data),
        )
    out = []
    for folder in sets:
        try:
            splits = json.loads((folder / "splits.json").read_text(encoding="utf-8"))
            names = (
                splits["train"] + splits["val"] + splits["test"]
                if split == "all"
                else splits[split]
            )
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise InputError(f"malformed splits.json: {exc!r}", where=str(folder)) from None
        out += [folder / n for n in names]
    if not out:
        raise InputError(f"the {split!r} split holds no recordings", where=str(data))
    return out


@dataclass
class TruthFrame:
    """What one frame of a synthetic recording says about its parts."""

    poses: dict[str, np.ndarray]  #: part id -> T_camera_part of the visible parts


def _truth(rec: Recording) -> tuple[str, list[TruthFrame]]:
    ann = rec.annotations()
    if ann is None:
        raise InputError(
            "expected annotations.json with true poses (a recording made by foonkit synth)",
            where=str(rec.folder),
        )
    furniture = furniture_of_domain(ann.get("domain"), str(rec.folder))
    frames = {}
    for f in ann.get("frames", []):
        frames[int(f["index"])] = TruthFrame(
            {
                o["id"]: pose_to_matrix(Pose.model_validate(o["pose"]))
                for o in f.get("objects", [])
                if o.get("pose") is not None and o.get("id")
            }
        )
    return furniture, [frames.get(i, TruthFrame({})) for i in range(len(rec))]


def instance_masks(
    rec: Recording,
    index: int,
    furniture: str,
    truth: TruthFrame,
    models: dict[str, ObjectModel],
    depth: np.ndarray,
) -> dict[str, np.ndarray]:
    """Part id -> instance mask of frame ``index`` (true instances, or derived from the class
    mask and the true poses for recordings without ``instances/``)."""
    if rec.has_instances:
        ids = rec.instance_mask(index)
        names = rec.instance_parts()
        return {names[int(k)]: ids == k for k in np.unique(ids) if k != 0 and int(k) in names}
    furn = bundled_furniture_object(furniture)
    parts = []
    for part_id, T in truth.poses.items():
        part = furn.part(part_id)
        parts.append(
            (part_id, part.model.class_id, T, models[model_key(furniture, part_id)].points)
        )
    return instances_from_truth(rec.mask(index), depth, rec.camera.K, parts)


@dataclass
class Item:
    sample: Sample
    recording: str
    frame: int
    part: str
    key: str  #: object model key


def load_items(
    recordings: list[Path],
    config: PoseConfig,
    objects: list[str],
    models: dict[str, ObjectModel],
    stride: int = 1,
    seed: int = 0,
    progress: Callable[[int, int], None] | None = None,
) -> list[Item]:
    """Every visible part instance of every ``stride``-th frame, as samples with true poses."""
    items: list[Item] = []
    index_of = {k: i for i, k in enumerate(objects)}
    for r, path in enumerate(recordings):
        rec = Recording(path)
        furniture, truth = _truth(rec)
        rng = np.random.default_rng([seed, r])
        for i in range(0, len(rec), stride):
            if not truth[i].poses:
                continue
            rgb, depth = rec.rgb(i), rec.depth(i)
            masks = instance_masks(rec, i, furniture, truth[i], models, depth)
            for part_id, mask in sorted(masks.items()):
                T = truth[i].poses.get(part_id)
                key = model_key(furniture, part_id)
                if T is None or key not in index_of:
                    continue
                s = make_sample(rgb, depth, mask, rec.camera.K, config, rng)
                if s is None:
                    continue
                s.obj, s.R_true, s.t_true = index_of[key], T[:3, :3], T[:3, 3]
                s.cloud = s.cloud[: 2 * config.points]
                s.cells = s.cells[: 2 * config.points]
                items.append(Item(s, path.name, i, part_id, key))
        if progress is not None:
            progress(r + 1, len(recordings))
    return items
