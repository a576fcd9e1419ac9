"""Datasets made by ``foonkit synth --count K``: recordings listed by split in splits.json.

A dataset is a folder with ``splits.json`` (``train``, ``val``, ``test``: recording folder
names) beside its recordings; a folder whose sub-folders are datasets (one per furniture,
say) is read as their union. The names in splits.json are folders inside the dataset (no
absolute paths, no ``..``, no links out), so a dataset from elsewhere reads only itself.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import InputError, UnknownName
from .jsonfile import load_json_file
from .paths import inside
from .quote import found_text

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
        splits = load_json_file(path, "splits.json")
        if not isinstance(splits, dict):
            raise InputError(
                f"expected splits.json to hold an object of split lists, found "
                f"{type(splits).__name__}",
                where=str(path),
            )
        names = (
            [n for k in ("train", "val", "test") for n in _split(splits, k, path) or []]
            if split == "all"
            else _split(splits, split, path)
        )
        if names is None:
            raise InputError(f"splits.json has no {split!r} list", where=str(path))
        for name in names:
            rec, outside = inside(ds, name)
            if outside is not None:
                raise InputError(f"splits.json names {outside}", where=str(path))
            if not rec.is_dir():
                raise InputError(
                    f"splits.json names {found_text(name)}, which is not there", where=str(path)
                )
            out.append(rec)
    return sorted(out)


def _split(splits: dict, name: str, path: Path) -> list[str] | None:
    """The recording names of split ``name`` (None when it is absent); names must be strings."""
    names = splits.get(name)
    if names is None:
        return None
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise InputError(
            f"expected splits.json {name!r} to be a list of recording folder names, found "
            f"{found_text(names)}",
            where=str(path),
        )
    return names
