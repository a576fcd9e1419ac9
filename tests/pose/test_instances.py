"""Instance masks: splitting by components and depth, dropping mask spilled onto the
background."""

from __future__ import annotations

import numpy as np
from foonkit.recognizers.pose.instances import drop_bleed, split_instances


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


def test_a_band_of_background_spilled_around_a_part_is_dropped():
    depth = np.full((40, 60), 2.5, dtype=np.float32)  # a far wall
    part = np.zeros((40, 60), dtype=bool)
    part[10:30, 10:20] = True
    depth[part] = 1.2  # the part, in front of it
    # a coarse mask: the part and a 3-pixel band around it, which lies on the wall
    mask = np.zeros_like(part)
    mask[7:33, 7:23] = True
    pieces = split_instances(mask, depth, min_pixels=10)
    assert len(pieces) == 2  # the depth step cuts the band off
    kept = drop_bleed(pieces, mask, depth)
    assert len(kept) == 1 and np.array_equal(kept[0], part)
    # a second part beside the first at the wall's depth is not bleed: it is not all near
    # (and behind) another piece
    other = np.zeros_like(part)
    other[10:30, 40:55] = True
    both = mask | other
    kept = drop_bleed(split_instances(both, depth, min_pixels=10), both, depth)
    assert sorted(int(p.sum()) for p in kept) == [200, 300]
