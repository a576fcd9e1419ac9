"""Instance masks: splitting by components and depth, numbering over frames, RLE."""

from __future__ import annotations

import numpy as np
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
