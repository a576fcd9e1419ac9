"""Farthest point sampling and ball query against brute-force references."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from foonkit.recognizers.pose.config import get_config
from foonkit.recognizers.pose.pointnet2 import PointNet2MSG, ball_query, farthest_point_sample


def fps_reference(points: np.ndarray, count: int) -> list[int]:
    picked = [0]
    for _ in range(count - 1):
        d = np.min([[np.sum((p - points[j]) ** 2) for j in picked] for p in points], axis=1)
        picked.append(int(np.argmax(d)))
    return picked


def ball_reference(points, centres, radius, count) -> list[list[int]]:
    out = []
    for c in centres:
        inside = [j for j, p in enumerate(points) if np.sum((p - c) ** 2) <= radius**2]
        if not inside:
            inside = [int(np.argmin(np.sum((points - c) ** 2, axis=1)))]
        row = inside[:count]
        out.append(row + [row[0]] * (count - len(row)))
    return out


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_fps_matches_brute_force(seed):
    rng = np.random.default_rng(seed)
    pts = rng.normal(size=(2, 60, 3)) * 0.1
    got = farthest_point_sample(torch.tensor(pts, dtype=torch.float64), 12).numpy()
    for b in range(2):
        assert got[b].tolist() == fps_reference(pts[b], 12)


@pytest.mark.parametrize("seed", [0, 1])
def test_ball_query_matches_brute_force(seed):
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-0.2, 0.2, size=(2, 80, 3))
    centres = np.concatenate([pts[:, :5], rng.uniform(-0.3, 0.3, size=(2, 3, 3))], axis=1)
    got = ball_query(
        0.08, 6, torch.tensor(pts, dtype=torch.float64), torch.tensor(centres, dtype=torch.float64)
    ).numpy()
    for b in range(2):
        assert got[b].tolist() == ball_reference(pts[b], centres[b], 0.08, 6)


def test_pointnet2_gives_a_feature_per_point():
    cfg = get_config("small")
    net = PointNet2MSG(cfg.set_abstractions, cfg.propagation, cfg.geometry_dim)
    out = net(torch.randn(3, cfg.points, 3) * 0.1)
    assert out.shape == (3, cfg.geometry_dim, cfg.points)
