"""``foonkit eval pose`` on predicted masks: pieces matched to true instances by IoU, misses
counted as failures, and the errors of a mask source that gives no masks."""

from __future__ import annotations

import json

import numpy as np
import pytest

from foonkit.errors import InputError
from foonkit.io.recording import Recording


def _box(shape, rows, cols):
    m = np.zeros(shape, dtype=bool)
    m[rows[0] : rows[1], cols[0] : cols[1]] = True
    return m


def test_pieces_are_matched_to_true_instances_by_iou():
    from foonkit.recognizers.pose.evaluate import matched_pieces

    shape = (40, 60)
    depth = np.full(shape, 2.0, dtype=np.float32)
    a = _box(shape, (5, 35), (5, 11))
    b = _box(shape, (5, 35), (30, 36))
    top = _box(shape, (36, 40), (0, 60))
    truth = {"leg#1": a, "leg#2": b, "table_top": top}
    label_of = {"leg#1": "leg", "leg#2": "leg", "table_top": "table_top"}

    exact = matched_pieces({"leg": a | b, "table_top": top}, depth, truth, label_of)
    assert set(exact) == {"leg#1", "leg#2", "table_top"}
    assert (exact["leg#1"] == a).all() and (exact["leg#2"] == b).all()

    # a third of leg 1 (IoU 0.33) is not it; leg 2 is still found
    part = _box(shape, (5, 15), (5, 11))
    found = matched_pieces({"leg": part | b}, depth, truth, label_of)
    assert set(found) == {"leg#2"}

    # two legs merged into one piece: it goes to the leg it overlaps most, once
    c = _box(shape, (5, 35), (11, 13))
    merged = matched_pieces({"leg": a | c}, depth, {"leg#1": a, "leg#2": c}, label_of)
    assert set(merged) == {"leg#1"}

    # a piece of another class never stands for a leg
    assert matched_pieces({"table_top": a}, depth, {"leg#1": a}, label_of) == {}


def _detections_from_truth(path, labels=("table_top", "leg")):
    """Detections whose part masks are the recording's true class masks (``labels`` only)."""
    from foonkit.masks import encode
    from foonkit.plugins import recognizer
    from foonkit.schema.detections import ObjectDetection

    rec = Recording(path)
    chain = recognizer("annotations").recognize(path)
    frames = []
    for f in chain.frames:
        ids = rec.mask(f.index)
        objs = [
            ObjectDetection(label=lab, mask=encode(ids == k))
            for k, lab in ((1, "table_top"), (2, "leg"))
            if lab in labels and (ids == k).any()
        ]
        frames.append(f.model_copy(update={"objects": objs}))
    return chain.model_copy(update={"frames": frames, "source": "truth as detections"})


def test_evaluate_on_predicted_masks_counts_misses_as_failures(pose_recording, untrained_model):
    from foonkit.recognizers.pose.evaluate import evaluate

    common = {"split": "all", "weights": untrained_model, "refine": 0, "stride": 3}
    truth = evaluate(pose_recording, **common)
    assert truth["masks"] == "truth" and truth["missed"] == 0

    same = evaluate(pose_recording, masks_from=_detections_from_truth, masks_name="x", **common)
    assert same["masks"] == "x"
    assert same["count"] >= truth["count"]
    # true class masks lose only the legs that touch another at the same depth (here: the
    # legs lying side by side on the bench before they are fitted)
    assert 0 < same["missed"] < 0.5 * same["count"]
    assert same["found"]["count"] == same["count"] - same["missed"]
    assert same["found"]["adds_auc"] >= same["adds_auc"]

    def tops_only(path):
        return _detections_from_truth(path, labels=("table_top",))

    no_legs = evaluate(pose_recording, masks_from=tops_only, masks_name="tops", **common)
    legs = next(c for c in no_legs["classes"] if c["object"] == "side_table/leg")
    assert legs["count"] > 0 and legs["adds_lt_5cm"] == 0.0 and legs["adds_auc"] == 0.0
    assert no_legs["missed"] >= legs["count"]


def test_a_mask_source_without_masks_is_an_error(pose_recording, untrained_model):
    from foonkit.recognizers.pose.evaluate import evaluate

    from foonkit.plugins import recognizer

    def bare(path):
        return recognizer("annotations").recognize(path)

    with pytest.raises(InputError, match="expected detections with part masks from 'annotations'"):
        evaluate(
            pose_recording,
            split="all",
            weights=untrained_model,
            masks_from=bare,
            masks_name="annotations",
        )


def test_eval_pose_cli_with_the_segmenter_masks(pose_recording, untrained_model, cli):
    pytest.importorskip("torch")
    args = ["eval", "pose", "--data", pose_recording, "--weights", untrained_model]
    r = cli(*args, "--masks", "hfswin", "--every", "4", "--refine", "0", "--format", "json")
    assert r.code == 0, r
    doc = json.loads(r.out)
    assert doc["masks"] == "hfswin" and 0 <= doc["missed"] <= doc["count"]
    assert doc["found"]["count"] == doc["count"] - doc["missed"]
    r = cli(*args, "--masks", "hfswin", "--every", "6", "--refine", "0")
    assert r.code == 0, r
    assert "masks: hfswin" in r.out and "parts missed" in r.out and "all found" in r.out
    r = cli(*args, "--masks", "annotations", "--every", "4")
    assert r.code == 2 and "expected detections with part masks" in r.err
    r = cli(*args, "--masks", "hfswinn")
    assert r.code == 2 and "hfswin" in r.err
