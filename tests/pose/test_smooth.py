"""Smoothing over frames: noise of a still part averages out, a turning part is not dragged
back, a low-confidence or jumping estimate is dropped, symmetric representatives follow the
part's motion (and never turn a still part over), and frames without a good estimate are
held or interpolated at a lowered confidence."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from foonkit.recognizers.pose import smooth as S
from foonkit.recognizers.pose.objects import furniture_models
from foonkit.recognizers.pose.smooth import (
    HALF_LIFE,
    HELD,
    Estimate,
    choose_representative,
    fill_gaps,
    reject_outliers,
    representatives,
    smooth,
)
from scipy.spatial.transform import Rotation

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


TOP = furniture_models("side_table")["side_table/table_top"].symmetries  # 8: a square slab


def _flip(frame: int, start: int = 10, rate: float = 18.0) -> np.ndarray:
    """A table top turned over about x at ``rate`` degrees a frame from ``start``."""
    return rotation_transform((1, 0, 0), np.radians(np.clip((frame - start) * rate, 0, 180)))


def _reported(T: np.ndarray, rng, symmetries=TOP) -> np.ndarray:
    """``T`` as a network reports a symmetric part: any of its equivalent rotations."""
    return T @ symmetries[rng.integers(len(symmetries))]


def _errors(out, truth) -> list[float]:
    return [round(np.degrees(rotation_angle(e.T, truth(e.frame)))) for e in out]


def test_representatives_follow_a_turn_over_seen_all_the_way():
    rng = np.random.default_rng(0)
    est = [Estimate(f, _reported(_flip(f), rng), 1.0) for f in range(30)]
    out = representatives(est, TOP, np.eye(3))
    assert _errors(out, _flip) == [0] * 30
    assert np.allclose(choose_representative(TOP[3], TOP, np.eye(3)), np.eye(4))


def test_a_fast_turn_over_is_followed_through_frames_nobody_saw():
    """Frames 12-16 of a 180-degree flip at 18 degrees a frame are missing and three on the
    way are weak (failed verification): the fewest degrees turned would keep the top where it
    was (from 11 at 18 degrees to 17 at 126, the nearer representative is 54 degrees back),
    but a top that was turning keeps turning."""
    rng = np.random.default_rng(1)
    frames = [f for f in range(30) if not 12 <= f <= 16]
    est = [Estimate(f, _reported(_flip(f), rng), 1.0, good=f not in (10, 11, 17)) for f in frames]
    out = representatives(est, TOP, np.eye(3))
    assert _errors(out, _flip) == [0] * len(frames)


def test_a_still_part_is_not_turned_over_by_wrong_rotations():
    """A top lying still; a good estimate 60 degrees off at frame 8 and, at frames 15-17, weak
    estimates turning it over (45, 90, 135 degrees: taken in, they would leave the track
    upside down, which looks the same): the track stays where it was."""
    rng = np.random.default_rng(2)
    still = np.eye(4)
    est = []
    for f in range(30):
        T, good, weight = still, True, 1.0
        if f == 8:
            T = rotation_transform((0, 1, 0), np.radians(60))
        if 15 <= f <= 17:
            T = rotation_transform((1, 0, 0), np.radians(45 * (f - 14)))
            good, weight = False, 0.2
        est.append(Estimate(f, _reported(T, rng), 1.0, good, weight))
    out = representatives(est, TOP, np.eye(3))
    errors = dict(zip([e.frame for e in out], _errors(out, lambda f: still), strict=True))
    assert all(errors[f] == 0 for f in range(30) if f != 8 and not 15 <= f <= 17)
    assert errors[8] == 60


def _path_cost(seq, R_start):
    """The cost :func:`representatives` minimises, of one path of (frame, rotation)."""
    cost = S.angle_deg(R_start, seq[0][1])
    rate_before = None
    for (f0, R0), (f1, R1) in itertools.pairwise(seq):
        turn = np.degrees(Rotation.from_matrix(R1 @ R0.T).as_rotvec())
        cost += S.TURN_WEIGHT * np.linalg.norm(turn)
        rate = turn / (f1 - f0)
        if rate_before is not None:
            cost += S.RATE_WEIGHT * np.linalg.norm(rate - rate_before) * (f1 - f0)
        rate_before = rate
    return cost


@pytest.mark.parametrize("seed", range(4))
def test_representatives_are_the_cheapest_path(seed):
    """Against every choice of representatives and of weak estimates left out, on random
    rotations of a part with four symmetries."""
    rng = np.random.default_rng(seed)
    sym = furniture_models("coffee_table")["coffee_table/table_top"].symmetries
    frames = sorted(rng.choice(10, 5, replace=False))
    est = [
        Estimate(
            int(f),
            make_transform(
                quaternion=Rotation.random(random_state=int(rng.integers(1e9))).as_quat()
            ),
            1.0,
            bool(rng.random() < 0.5),
            float(rng.random()),
        )
        for f in frames
    ]
    R_start = np.eye(3)
    best = np.inf
    for used in itertools.product([False, True], repeat=len(est)):
        if not any(used) or any(e.good and not u for e, u in zip(est, used, strict=True)):
            continue
        skipped = sum(S.SKIP_DEG * e.weight for e, u in zip(est, used, strict=True) if not u)
        kept = [e for e, u in zip(est, used, strict=True) if u]
        for gs in itertools.product(range(len(sym)), repeat=len(kept)):
            seq = [(e.frame, e.T[:3, :3] @ sym[g][:3, :3]) for e, g in zip(kept, gs, strict=True)]
            best = min(best, _path_cost(seq, R_start) + skipped)
    out = representatives(est, sym, R_start)
    found = np.inf
    for used in itertools.product([False, True], repeat=len(est)):
        if not any(used) or any(e.good and not u for e, u in zip(est, used, strict=True)):
            continue
        skipped = sum(S.SKIP_DEG * e.weight for e, u in zip(est, used, strict=True) if not u)
        seq = [(o.frame, o.T[:3, :3]) for o, u in zip(out, used, strict=True) if u]
        found = min(found, _path_cost(seq, R_start) + skipped)
    assert found == pytest.approx(best, abs=1e-6)


def test_gaps_are_held_and_interpolated_at_a_lowered_confidence():
    a = Estimate(4, make_transform((0, 0, 1)), 0.8)
    b = Estimate(8, make_transform((0.04, 0, 1)) @ rotation_transform((0, 0, 1), np.pi / 2), 0.6)
    weak = Estimate(6, make_transform((0.5, 0, 1)), 0.9, good=False)
    out, filled = fill_gaps([a, weak, b], list(range(12)), fps=8.0)
    assert sorted(out) == list(range(12)) and filled == set(range(12)) - {4, 8}
    assert out[4] is a and out[8] is b
    # before the first and after the last: held
    assert np.allclose(out[0].T, a.T) and np.allclose(out[11].T, b.T)
    # between: interpolated (the weak estimate is not a pose)
    assert np.allclose(out[6].T[:3, 3], [0.02, 0, 1])
    assert np.degrees(rotation_angle(out[6].T, a.T)) == pytest.approx(45)
    # a lowered confidence, halved every HALF_LIFE seconds from the nearer estimate
    assert out[5].confidence == pytest.approx(0.8 * HELD * 0.5 ** (1 / 8.0 / HALF_LIFE))
    assert out[11].confidence == pytest.approx(0.6 * HELD * 0.5 ** (3 / 8.0 / HALF_LIFE))
    assert all(out[f].confidence < min(a.confidence, b.confidence) for f in filled)
    assert fill_gaps([weak], list(range(12)), fps=8.0) == ({}, set())
