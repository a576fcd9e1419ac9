"""Verification of a pose against depth and mask, on a constructed scene: a side-table leg
lying on a bench, seen by a 320 x 240 camera, with sky (no depth) above the bench."""

from __future__ import annotations

import numpy as np
import pytest
from foonkit.recognizers.pose.frame import MIN_COVERAGE, MIN_FIT
from foonkit.recognizers.pose.objects import dense_surface, furniture_models
from foonkit.recognizers.pose.verify import MASK_SLACK, box_grid, check_pose, dilate, inside_share

from foonkit.geometry import make_transform, rotation_transform

K = np.array([[262.5, 0.0, 159.5], [0.0, 262.5, 119.5], [0.0, 0.0, 1.0]])
H, W = 240, 320
LEG = "side_table/leg"


def _render(T_camera_leg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(depth, leg mask): the leg's dense surface z-buffered over a bench plane (the lower
    part of the image, 1.4 m away) and sky without depth above it."""
    depth = np.zeros((H, W), dtype=np.float32)
    depth[120:] = 1.4
    surface = dense_surface(LEG).data
    X = surface @ T_camera_leg[:3, :3].T + T_camera_leg[:3, 3]
    u = np.floor(K[0, 0] * X[:, 0] / X[:, 2] + K[0, 2] + 0.5).astype(int)
    v = np.floor(K[1, 1] * X[:, 1] / X[:, 2] + K[1, 2] + 0.5).astype(int)
    ok = (u >= 0) & (u < W) & (v >= 0) & (v < H)
    zbuf = np.full((H, W), np.inf)
    np.minimum.at(zbuf, (v[ok], u[ok]), X[ok, 2])
    mask = np.isfinite(zbuf) & ((depth == 0) | (zbuf < depth))
    depth[mask] = zbuf[mask]
    return depth, mask


@pytest.fixture(scope="module")
def scene():
    leg = furniture_models("side_table")[LEG]
    from scipy.spatial import cKDTree

    # the leg lies across the image below the horizon, 1.3 m away, its long axis along x
    T = make_transform((-0.16, 0.06, 1.3)) @ rotation_transform((0, 1, 0), np.pi / 2)
    depth, mask = _render(T)
    return leg, cKDTree(leg.points), T, depth, mask


def _check(scene, T):
    leg, tree, _, depth, mask = scene
    return check_pose(T, leg.points, tree, mask, dilate(mask, MASK_SLACK), depth, K)


def test_the_true_pose_passes(scene):
    c = _check(scene, scene[2])
    assert c.fit > 0.95 and c.coverage > 0.95 and c.seen > 100
    assert c.fit >= MIN_FIT and c.coverage >= MIN_COVERAGE


@pytest.mark.parametrize(
    "offset", [(0.0, 0.0, 0.06), (0.0, 0.04, 0.0), (0.0, -0.04, 0.0)], ids=["axis", "up", "down"]
)
def test_a_pose_off_the_mask_fails(scene, offset):
    """Slid 6 cm along its axis the leg sticks out of its mask over the bench; 4 cm up it
    hangs in the sky, which has no depth; 4 cm towards the bench it would hide the bench."""
    T = scene[2] @ make_transform(offset)
    assert _check(scene, T).coverage < MIN_COVERAGE


def test_a_pose_hidden_behind_the_bench_counts_nothing_seen(scene):
    """Pushed 30 cm back the whole leg is behind the bench surface: nothing of it would be
    seen, so the image cannot contradict it (seen is 0) and its points explain nothing."""
    T = make_transform((0, 0, 0.3)) @ scene[2]
    c = _check(scene, T)
    assert c.seen == 0 and c.fit < 0.05


def test_two_parts_cannot_share_space():
    leg = furniture_models("side_table")[LEG]
    lo, hi = leg.points.min(0), leg.points.max(0)
    volume = box_grid(lo, hi)
    T = make_transform((0, 0, 1.0))
    beside = make_transform((0.041, 0.0, 1.0))  # touching side by side
    along = make_transform((0.0, 0.0, 1.1))  # the same leg seen 10 cm further along its axis
    assert inside_share(volume, T, beside, lo, hi) == 0.0
    assert inside_share(volume, T, along, lo, hi) > 0.5
    assert inside_share(volume, T, T, lo, hi) > 0.5
