"""Run-length encoded masks: round trips, COCO's compressed strings, and bad counts."""

import numpy as np
import pytest

from foonkit.errors import InputError
from foonkit.masks import bbox, decode, encode
from foonkit.schema.detections import RLEMask


def coco_string(counts: list[int]) -> str:
    """COCO's ``rleToString``, written from its description, to check the reader against."""
    out = []
    for i, x in enumerate(counts):
        if i > 2:
            x -= counts[i - 2]
        more = True
        while more:
            c = x & 0x1F
            x >>= 5
            more = (x != -1) if (c & 0x10) else (x != 0)
            if more:
                c |= 0x20
            out.append(chr(c + 48))
    return "".join(out)


@pytest.mark.parametrize("seed", range(5))
def test_round_trip(seed):
    rng = np.random.default_rng(seed)
    mask = rng.random((13, 17)) < rng.uniform(0.1, 0.9)
    rle = encode(mask)
    assert rle.size == (13, 17) and sum(rle.counts) == 13 * 17
    assert np.array_equal(decode(rle), mask)
    compressed = RLEMask(size=rle.size, counts=coco_string(list(rle.counts)))
    assert np.array_equal(decode(compressed), mask)


def test_edges_column_order_and_bbox():
    mask = np.zeros((3, 4), dtype=bool)
    mask[0, 0] = mask[2, 1] = True
    rle = encode(mask)
    assert rle.counts[:3] == [0, 1, 4]  # column-major: first pixel set, then 4 unset
    assert bbox(mask) == (0.0, 0.0, 2.0, 3.0)
    assert bbox(np.zeros((2, 2), dtype=bool)) is None
    full = encode(np.ones((2, 2), dtype=bool))
    assert full.counts == [0, 4]


def test_counts_that_do_not_add_up_are_refused():
    with pytest.raises(InputError, match="add up to 5 pixels, expected 2 x 3"):
        decode(RLEMask(size=(2, 3), counts=[2, 3]), "d.json:/frames/0/objects/0/mask")
    with pytest.raises(InputError, match="malformed RLE"):
        decode(RLEMask(size=(2, 3), counts="\x01"))
