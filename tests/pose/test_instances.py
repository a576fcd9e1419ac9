"""Instance masks: splitting by components and depth, numbering over frames, RLE."""

from __future__ import annotations

import numpy as np
from foonkit.recognizers.pose import rle
from foonkit.recognizers.pose.instances import InstanceTracker, split_instances


def test_split_by_component_and_by_depth():
    mask = np.zeros((40, 60), dtype=bool)
    depth = np.ones((40, 60), dtype=np.float32)
    mask[5:15, 5:25] = True  # one piece
    mask[25:35, 5:55] = True  # a strip that is two legs at different depths
    depth[25:35, 30:55] = 1.3
    pieces = split_instances(mask, depth, min_pixels=10)
    assert len(pieces) == 3
    assert sorted(int(p.sum()) for p in pieces) == [200, 250, 250]
    assert not any((a & b).any() for i, a in enumerate(pieces) for b in pieces[i + 1 :])


def test_pieces_without_depth_or_too_small_are_dropped():
    mask = np.zeros((20, 20), dtype=bool)
    depth = np.zeros((20, 20), dtype=np.float32)
    mask[2:6, 2:6] = True
    assert split_instances(mask, depth) == []
    depth[:] = 1.0
    assert split_instances(mask, depth, min_pixels=17) == []
    assert len(split_instances(mask, depth, min_pixels=16)) == 1


def test_tracker_numbers_by_distance_to_the_anchor_and_keeps_numbers():
    tr = InstanceTracker(count=3)
    anchor = np.zeros(3)
    first = tr.assign(0, [[0.3, 0, 1], [0.1, 0, 1], [0.2, 0, 1]], anchor)
    assert first == [3, 1, 2]
    # they move a little and come in another order
    assert tr.assign(1, [[0.21, 0, 1], [0.31, 0, 1], [0.11, 0, 1]], anchor) == [2, 3, 1]
    # one is hidden, then comes back far away: it takes the free track, not a 4th number
    assert tr.assign(2, [[0.11, 0, 1], [0.21, 0, 1]], anchor) == [1, 2]
    assert tr.assign(3, [[0.11, 0, 1], [0.21, 0, 1], [0.9, 0.5, 1]], anchor) == [1, 2, 3]


def test_rle_round_trip_and_coco_layout():
    rng = np.random.default_rng(0)
    for _ in range(5):
        m = rng.random((13, 17)) > 0.6
        enc = rle.encode(m)
        assert enc["size"] == [13, 17] and sum(enc["counts"]) == 13 * 17
        assert np.array_equal(rle.decode(enc), m)
    m = np.zeros((2, 2), dtype=bool)
    m[0, 0] = True  # column-major, counts start with zeros
    assert rle.encode(m)["counts"] == [0, 1, 3]


def test_rle_compressed_string_of_coco():
    # pycocotools' encoding of a 3x3 mask with the centre set: counts [4, 1, 4] -> "414"
    m = np.zeros((3, 3), dtype=bool)
    m[1, 1] = True
    assert np.array_equal(rle.decode({"size": [3, 3], "counts": "414"}), m)


def test_rle_with_wrong_counts_is_an_error():
    import pytest

    from foonkit.errors import InputError

    with pytest.raises(InputError, match="add up to 5, expected 3 x 3"):
        rle.decode({"size": [3, 3], "counts": [2, 3]})
