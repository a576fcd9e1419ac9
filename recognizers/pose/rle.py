"""COCO run-length masks (the detections schema's ``RLEMask``): column-major runs that
start with the count of zeros; ``counts`` as a list or as COCO's compressed string."""

from __future__ import annotations

import numpy as np

from foonkit.errors import InputError


def encode(mask: np.ndarray) -> dict:
    """``{"size": [h, w], "counts": [...]}`` of a boolean (H, W) mask."""
    flat = np.asarray(mask, dtype=bool).flatten(order="F")
    change = np.flatnonzero(flat[1:] != flat[:-1]) + 1
    bounds = np.concatenate(([0], change, [flat.size]))
    counts = np.diff(bounds).tolist()
    if flat.size and flat[0]:
        counts = [0, *counts]
    return {"size": [int(mask.shape[0]), int(mask.shape[1])], "counts": [int(c) for c in counts]}


def _decode_string(s: str) -> list[int]:
    """COCO's compressed counts (pycocotools ``rleFrString``)."""
    counts: list[int] = []
    p = 0
    while p < len(s):
        x, k, more = 0, 0, True
        while more:
            c = ord(s[p]) - 48
            x |= (c & 0x1F) << (5 * k)
            more = bool(c & 0x20)
            p += 1
            k += 1
            if not more and (c & 0x10):
                x |= -1 << (5 * k)
        if len(counts) > 2:
            x += counts[-2]
        counts.append(x)
    return counts


def decode(rle, where: str = "") -> np.ndarray:
    """Boolean (H, W) mask of an RLE (a dict or the schema's ``RLEMask``)."""
    size = rle["size"] if isinstance(rle, dict) else rle.size
    counts = rle["counts"] if isinstance(rle, dict) else rle.counts
    h, w = int(size[0]), int(size[1])
    if isinstance(counts, str):
        counts = _decode_string(counts)
    counts = np.asarray(counts, dtype=np.int64)
    if (counts < 0).any() or counts.sum() != h * w:
        raise InputError(
            f"RLE mask counts add up to {int(counts.sum())}, expected {h} x {w} = {h * w}",
            where=where,
        )
    values = np.arange(len(counts)) % 2 == 1
    flat = np.repeat(values, counts)
    return flat.reshape((h, w), order="F")
