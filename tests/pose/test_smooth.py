"""Smoothing over frames: noise of a still part averages out, a turning part is not dragged
back, a low-confidence or jumping estimate is dropped, and symmetric representatives stay
consistent."""

from __future__ import annotations

import numpy as np
from foonkit.recognizers.pose.smooth import (
    Estimate,
    choose_representative,
    follow_representative,
    reject_outliers,
    smooth,
)

from foonkit.geometry import make_transform, rotation_angle, rotation_transform

ID = np.eye(4)[None]


def test_still_part_noise_averages_out():
    rng = np.random.default_rng(0)
    est = [Estimate(f, make_transform(rng.normal(0, 0.002, 3) + [0, 0, 1]), 0.9) for f in range(20)]
    out = smooth(est, ID, 2)
    raw = np.mean([np.linalg.norm(e.T[:3, 3] - [0, 0, 1]) for e in est])
    smoothed = np.mean([np.linalg.norm(e.T[:3, 3] - [0, 0, 1]) for e in out])
    assert smoothed < 0.7 * raw


def test_a_turning_part_is_not_dragged_back():
    est = [Estimate(f, rotation_transform((0, 0, 1), np.radians(18 * f)), 0.9) for f in range(8)]
    est += [
        Estimate(f, rotation_transform((0, 0, 1), np.radians(18 * 7)), 0.9) for f in range(8, 12)
    ]
    out = {e.frame: e for e in smooth(est, ID, 2)}
    assert np.degrees(rotation_angle(out[7].T, est[7].T)) < 0.5


def test_low_confidence_and_jumps_are_dropped():
    est = [Estimate(f, make_transform((0, 0, 1)), 0.9) for f in range(6)]
    est[2] = Estimate(2, make_transform((0, 0, 1)), 0.1)
    est[4] = Estimate(4, make_transform((0.3, 0, 1)), 0.9)
    kept = [e.frame for e in reject_outliers(est)]
    assert kept == [0, 1, 3, 5]


def test_representatives_follow_a_turn_over():
    quarter = rotation_transform((0, 0, 1), np.pi / 2)
    flip = rotation_transform((1, 0, 0), np.pi)
    sym = np.stack([np.eye(4), quarter, quarter @ quarter, quarter.T, flip])
    # a part turned over in steps of 20 degrees about x, reported up to a quarter turn
    est = [
        Estimate(
            f,
            rotation_transform((1, 0, 0), np.radians(20 * f)) @ (quarter if f % 2 else np.eye(4)),
            1.0,
        )
        for f in range(10)
    ]
    follow_representative(est, sym, np.eye(3))
    for f, e in enumerate(est):
        assert (
            np.degrees(rotation_angle(e.T, rotation_transform((1, 0, 0), np.radians(20 * f))))
            < 1e-3
        )
    T = choose_representative(quarter, sym, np.eye(3))
    assert np.allclose(T, np.eye(4))
