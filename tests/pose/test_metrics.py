"""ADD, ADD-S and the AUC on hand-made cases."""

from __future__ import annotations

import numpy as np
import pytest

from foonkit.geometry import make_transform, rotation_transform
from foonkit.metrics.pose import add, adds, auc, fraction_below, summarise


def test_auc_of_perfect_and_hopeless_poses():
    assert auc(np.zeros(10)) == pytest.approx(100.0)
    assert auc(np.full(10, 0.11)) == 0.0
    assert auc([0.2, np.inf]) == 0.0


def test_auc_of_a_spread():
    # half at 0, half at 0.05 m: the toolbox's step sum takes the accuracy *at* each distance
    # where the curve rises (0.6 at the first 0.05, then 1.0): 0.05 * 0.6 + 0.05 * 1.0 = 0.08
    assert auc([0.0] * 5 + [0.05] * 5) == pytest.approx(80.0)
    # a uniform spread over [0, 0.1] approaches 50
    assert auc(np.linspace(0, 0.1, 10001)[1:]) == pytest.approx(50.0, abs=0.1)


def test_fraction_below_is_strict():
    assert fraction_below([0.005, 0.01, 0.02], 0.01) == pytest.approx(100 / 3)


def test_add_and_adds_of_a_shift():
    pts = np.random.default_rng(0).normal(size=(200, 3)) * 0.1
    T = make_transform((0.03, 0.0, 0.0))
    assert add(pts, T, np.eye(4)) == pytest.approx(0.03)
    assert adds(pts, T, np.eye(4)) <= add(pts, T, np.eye(4))


def test_adds_is_unchanged_by_a_symmetry_of_the_part():
    from foonkit.recognizers.pose.objects import furniture_models

    leg = furniture_models("side_table")["side_table/leg"]
    T_true = rotation_transform((1, 2, 0.5), 0.7, (0.1, -0.2, 1.2))
    quarter = next(g for g in leg.symmetries if not np.allclose(g, np.eye(4)))
    for g in leg.symmetries:
        assert adds(leg.points, T_true @ g, T_true) < 0.004  # within the sample spacing
    assert add(leg.points, T_true @ quarter, T_true) > 0.01  # ADD sees the turn
    off = T_true @ make_transform((0.0, 0.0, 0.02))
    assert adds(leg.points, off @ quarter, T_true) == pytest.approx(
        adds(leg.points, off, T_true), abs=0.002
    )


def test_summary_keys():
    s = summarise([0.0, 0.2], [0.0, 0.005])
    assert s["count"] == 2 and s["adds_lt_1cm"] == 100.0 and s["adds_auc"] == pytest.approx(100)
    assert s["add_auc"] == pytest.approx(50.0)
