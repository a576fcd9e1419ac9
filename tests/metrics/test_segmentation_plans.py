"""Segmentation and plan metrics on hand-computed cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from foonkit.metrics.plans import compare_plans, edit_score, levenshtein, normalised_ged, unit_prf
from foonkit.metrics.segmentation import confusion_matrix, segmentation_scores
from tests.plans import make_plan, obj


def test_confusion_matrix_mean_accuracy_and_miou():
    truth = np.array([0, 0, 0, 1, 1, 2])
    pred = np.array([0, 0, 1, 1, 2, 2])
    cm = confusion_matrix(truth, pred, 4)
    assert cm[:3, :3].tolist() == [[2, 1, 0], [0, 1, 1], [0, 0, 1]]
    s = segmentation_scores(cm)
    # accuracy per class: 2/3, 1/2, 1/1 (class 3 absent: nan, left out)
    assert s["mean_accuracy"] == pytest.approx((2 / 3 + 1 / 2 + 1) / 3)
    # IoU: 2/(2+1+0)=2/3, 1/(1+1+1)=1/3, 1/(1+1+0)=1/2
    assert s["mIoU"] == pytest.approx((2 / 3 + 1 / 3 + 1 / 2) / 3)
    assert math.isnan(s["iou_per_class"][3])


def test_levenshtein_and_edit_score():
    assert levenshtein(list("kitten"), list("sitting")) == 3
    assert edit_score(list("kitten"), list("sitting")) == pytest.approx(1 - 3 / 7)
    assert edit_score([], []) == 1.0


def plan(steps):
    """steps = [(action, leg instance)]: pick_up-like units on legs, one object node per state."""
    objects, units = [], []
    for i, (label, k) in enumerate(steps):
        before, after = f"o{2 * i + 1}", f"o{2 * i + 2}"
        objects += [
            obj(before, "leg", f"s{i}", instance=k),
            obj(after, "leg", f"s{i + 1}", instance=k),
        ]
        units.append(([before], label, [after], {"part": before}))
    return make_plan(objects, units)


def test_unit_precision_recall_f1():
    ref = plan([("pick_up", 1), ("align", 1), ("spin", 1), ("pick_up", 2)])
    pred = plan([("pick_up", 1), ("spin", 1), ("spin", 2)])
    r = unit_prf(ref, pred)
    # matched: pick_up(leg#1), spin(leg#1); spin(leg#2) is wrong (instance differs)
    assert r["units_matched"] == 2
    assert r["unit_precision"] == pytest.approx(2 / 3)
    assert r["unit_recall"] == pytest.approx(2 / 4)
    assert r["unit_f1"] == pytest.approx(2 * (2 / 3) * 0.5 / (2 / 3 + 0.5))


def test_graph_edit_distance():
    ref = plan([("pick_up", 1)])
    assert normalised_ged(ref, ref) == 0.0
    other = plan([("spin", 1)])
    # one action node substituted: cost 1 over 3 + 2 + 3 + 2 nodes and edges
    assert normalised_ged(ref, other) == pytest.approx(1 / 10)
    big = plan([("pick_up", 1)] * 20)
    assert normalised_ged(big, big, max_nodes=30) is None
    row = compare_plans(ref, other)
    assert row["unit_f1"] == 0.0 and row["edit_score"] == 0.0
