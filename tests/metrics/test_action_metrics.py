"""IKEA ASM action metrics on hand-computed cases, and against the published numbers."""

from __future__ import annotations

import json

import numpy as np
import pytest

from foonkit.metrics.actions import action_metrics, classification_map, interpolated_ap, rasterise
from foonkit.schema.track import Track
from tests.support import shared_path

CLASSES = ["NA", "a", "b", "c"]


def run_track(video, runs, probs=None):
    """runs = [(label index, start, end)]."""
    return Track(
        video=video,
        labels=CLASSES,
        starts=np.array([r[1] for r in runs]),
        ends=np.array([r[2] for r in runs]),
        label_idx=np.array([r[0] for r in runs]),
        probs=None if probs is None else np.array(probs, dtype=float),
    )


def test_rasterise_official_drops_the_last_frame():
    idx = {c: i for i, c in enumerate(CLASSES)}
    segs = [("a", 0, 3), ("b", 4, 4), ("c", 5, 7)]
    assert rasterise(segs, 9, idx, official=True).tolist() == [1, 1, 1, 0, 0, 3, 3, 0, 0]
    assert rasterise(segs, 9, idx, official=False).tolist() == [1, 1, 1, 1, 2, 3, 3, 3, 0]


def test_top1_top3_macro_recall_hand_computed():
    gt = {"v": [("a", 0, 4), ("b", 5, 9)]}  # plain: a a a a a b b b b b
    probs = [
        [0.1, 0.6, 0.2, 0.1],
        [0.1, 0.2, 0.3, 0.4],
    ]  # run 1 says a, run 2 says c (b second? no: NA < b < c)
    pred = {"v": run_track("v", [(1, 0, 6), (3, 7, 9)], probs)}
    r = action_metrics(gt, pred, CLASSES, official=False)
    # top-1: frames 0-4 right (a), 5-6 wrong (a), 7-9 wrong (c): 5/10
    assert r["top1"] == pytest.approx(50.0)
    # top-3 of run 1 = {a, b, c}: frames 0-6 hit; run 2 top-3 = {c, b, a}: frames 7-9 hit (b)
    assert r["top3"] == pytest.approx(100.0)
    # recall a = 5/5, b = 0/5 -> 50
    assert r["macro_recall"] == pytest.approx(50.0)
    official = action_metrics(gt, pred, CLASSES, official=True)
    # official truth: a a a a NA b b b b NA; top-1 right on frames 0-3 only -> 4/10
    assert official["top1"] == pytest.approx(40.0)
    # classes present: a (4 frames, 4 right), NA (frames 4 and 9, both wrong), b (0/4) -> 1/3
    assert official["macro_recall"] == pytest.approx(100 / 3)


def test_interpolated_ap_and_classification_map_hand_computed():
    assert interpolated_ap(np.array([1.0, 0.5]), np.array([0.5, 0.5])) == pytest.approx(0.5)
    gt = {"v1": {1}, "v2": {1}, "v3": {2}}
    # class 1: scores v1 .9 (TP), v3 .8 (FP), v1 .7 (FP: second hit in v1), v2 .6 (TP)
    preds = {"v1": [(1, 0.9), (1, 0.7)], "v2": [(1, 0.6)], "v3": [(1, 0.8), (2, 0.5)]}
    mean_ap, aps = classification_map(gt, preds)
    # precision/recall: (1, .5), (.5, .5), (1/3, .5), (.5, 1): AP = .5*1 + .5*.5 = .75
    assert aps[1] == pytest.approx(0.75)
    assert aps[2] == pytest.approx(1.0)
    assert mean_ap == pytest.approx(0.875)


def test_one_frame_runs_are_no_segments_officially():
    gt = {"v": [("a", 0, 9)]}
    pred = {
        "v": run_track(
            "v",
            [(1, 0, 4), (2, 5, 5), (1, 6, 9)],
            [[0, 0.9, 0.1, 0], [0, 0.1, 0.9, 0], [0, 0.8, 0.2, 0]],
        )
    }
    off = action_metrics(gt, pred, CLASSES, official=True)
    plain = action_metrics(gt, pred, CLASSES, official=False)
    assert off["mAP"] == pytest.approx(100.0)  # the 1-frame 'b' run is no false positive
    # plain: GT classes {a}; 'b' predictions in a video without 'b' do not matter for a's AP
    assert plain["mAP"] == pytest.approx(100.0)


def test_missing_predictions_is_an_error():
    from foonkit.errors import InputError

    with pytest.raises(InputError, match="have no predictions"):
        action_metrics({"v": [("a", 0, 3)]}, {}, CLASSES)


@pytest.mark.parametrize("model,published", [("p3d", 60.4), ("c3d", 45.73)])
def test_published_top1(model, published):
    """The IKEA ASM README's top-1 (P3D 60.4, C3D 45.73) reproduced within 0.5 from the
    released predictions; the remaining gap comes from the derived ground truth (see
    bench/README.md)."""
    from foonkit.io.ikea_asm import ACTION_CLASSES, read_predictions_csv, segments_from_json

    gt_path = shared_path("ikea_asm", "gt_segments_test_derived.json")
    pred_path = shared_path("ikea_asm", "predictions", f"{model}_rgb_top__segments_pred.csv.gz")
    gt = segments_from_json(json.loads(gt_path.read_text()), str(gt_path))
    result = action_metrics(gt, read_predictions_csv(pred_path), ACTION_CLASSES)
    assert len(result["videos"]) == 117
    assert abs(result["top1"] - published) < 0.5
