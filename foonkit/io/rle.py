"""COCO-style run-length masks (``foonkit.schema.detections.RLEMask``).

``counts`` are the lengths of alternating runs of 0 and 1 over the mask read column by column
(Fortran order), starting with a run of 0 (possibly of length 0), as COCO's uncompressed RLE.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError


def encode_rle(mask: np.ndarray) -> dict:
    """``{"size": [H, W], "counts": [...]}`` of a 2-D boolean mask."""
    mask = np.asarray(mask, dtype=bool)
    if mask.ndim != 2:
        raise InputError(f"expected a 2-D mask, found shape {mask.shape}")
    flat = mask.ravel(order="F").astype(np.int8)
    change = np.flatnonzero(np.diff(flat)) + 1
    bounds = np.concatenate(([0], change, [flat.size]))
    counts = np.diff(bounds).tolist()
    if flat.size and flat[0] == 1:
        counts = [0, *counts]
    return {"size": [int(mask.shape[0]), int(mask.shape[1])], "counts": [int(c) for c in counts]}


def decode_rle(rle, where: str = "") -> np.ndarray:
    """The boolean (H, W) mask of an RLE (a dict or an ``RLEMask``)."""
    size = rle["size"] if isinstance(rle, dict) else rle.size
    counts = rle["counts"] if isinstance(rle, dict) else rle.counts
    if isinstance(counts, str):
        raise InputError("compressed (string) RLE counts are not supported", where=where)
    H, W = int(size[0]), int(size[1])
    counts = np.asarray(counts, dtype=np.int64)
    if counts.sum() != H * W or (counts < 0).any():
        raise InputError(
            f"RLE counts sum to {int(counts.sum())}, expected {H * W} for size {H}x{W}",
            where=where,
        )
    values = np.zeros(len(counts), dtype=bool)
    values[1::2] = True
    flat = np.repeat(values, counts)
    return flat.reshape((W, H)).T
