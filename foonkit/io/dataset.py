"""Datasets made by ``foonkit synth --count K``: recordings listed by split in splits.json.

A dataset is a folder with ``splits.json`` (``train``, ``val``, ``test``: recording folder
names) beside its recordings; a folder whose sub-folders are datasets (one per furniture,
say) is read as their union.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..errors import InputError, UnknownName

SPLITS = ("train", "val", "test", "all")


def dataset_recordings(data: Path, split: str) -> list[Path]:
    """The recordings of ``split`` in a dataset or a folder of datasets, sorted."""
    if split not in SPLITS:
        raise UnknownName("split", split, SPLITS)
    data = Path(data)
    if not data.is_dir():
        raise InputError(
            "expected a dataset folder (from 'foonkit synth --count')", where=str(data)
        )
    if (data / "splits.json").is_file():
        datasets = [data]
    else:
        datasets = sorted(p for p in data.iterdir() if (p / "splits.json").is_file())
    if not datasets:
        raise InputError(
            "expected splits.json here or in its sub-folders (a dataset from "
            "'foonkit synth --count K'), found none",
            where=str(data),
        )
    out = []
    for ds in datasets:
        path = ds / "splits.json"
        try:
            splits = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise InputError(f"cannot read splits.json: {exc}", where=str(path)) from None
        names = (
            [n for k in ("train", "val", "test") for n in splits.get(k, [])]
            if split == "all"
            else splits.get(split)
        )
        if not isinstance(names, list):
            raise InputError(f"splits.json has no {split!r} list", where=str(path))
        for name in names:
            rec = ds / str(name)
            if not rec.is_dir():
                raise InputError(f"splits.json names {name!r}, which is not there", where=str(path))
            out.append(rec)
    return sorted(out)
