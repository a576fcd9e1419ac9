"""Run-length encoded masks, as detections files store them (COCO's RLE).

A mask of ``height`` x ``width`` is read column by column (Fortran order) and stored as the
lengths of alternating runs of 0 and 1, starting with 0 (a mask whose first pixel is set
starts with a run of length 0). ``counts`` is that list of integers, or COCO's compressed
string form (6 bits a character, continuation bit, differences to the run two back), which
``decode`` reads too.
"""

from __future__ import annotations

import numpy as np

from .errors import InputError
from .schema.detections import RLEMask


def encode(mask: np.ndarray) -> RLEMask:
    """The RLE of a boolean (H, W) mask, with integer counts."""
    mask = np.asarray(mask, dtype=bool)
    if mask.ndim != 2:
        raise ValueError(f"expected a 2-D mask, found shape {mask.shape}")
    flat = mask.ravel(order="F").astype(np.int8)
    changes = np.flatnonzero(np.diff(flat)) + 1
    edges = np.concatenate(([0], changes, [flat.size]))
    counts = np.diff(edges).tolist()
    if flat.size and flat[0] == 1:
        counts = [0, *counts]
    return RLEMask(size=(int(mask.shape[0]), int(mask.shape[1])), counts=counts)


def _uncompress(text: str) -> list[int]:
    """COCO's compressed counts string -> run lengths."""
    counts: list[int] = []
    i = 0
    while i < len(text):
        value, shift, more = 0, 0, True
        while more:
            c = ord(text[i]) - 48
            if not 0 <= c < 64:
                raise ValueError(f"character {text[i]!r} is not in COCO's RLE alphabet")
            value |= (c & 0x1F) << (5 * shift)
            more = bool(c & 0x20)
            i += 1
            shift += 1
            if not more and c & 0x10:
                value |= -1 << (5 * shift)
            if more and i >= len(text):
                raise ValueError("the counts string ends inside a number")
        if len(counts) > 2:
            value += counts[-2]
        counts.append(value)
    return counts


def decode(rle: RLEMask, where: str = "") -> np.ndarray:
    """The boolean (H, W) mask of an RLE; a one-line error when its counts do not add up."""
    height, width = rle.size
    try:
        counts = _uncompress(rle.counts) if isinstance(rle.counts, str) else list(rle.counts)
    except ValueError as exc:
        raise InputError(f"malformed RLE mask: {exc}", where=where) from None
    if any(c < 0 for c in counts) or sum(counts) != height * width:
        raise InputError(
            f"RLE mask counts add up to {sum(counts)} pixels, expected {height} x {width}",
            where=where,
        )
    values = np.zeros(len(counts), dtype=bool)
    values[1::2] = True
    flat = np.repeat(values, counts)
    return flat.reshape((height, width), order="F")


def bbox(mask: np.ndarray) -> tuple[float, float, float, float] | None:
    """``(x, y, width, height)`` in pixels of a mask's set pixels, None when it is empty."""
    ys, xs = np.nonzero(mask)
    if len(xs) == 0:
        return None
    x, y = int(xs.min()), int(ys.min())
    return (float(x), float(y), float(xs.max() + 1 - x), float(ys.max() + 1 - y))
