"""The bundled models on the bundled demo: hfswin's predicted masks into the pose estimator,
over the first 80 frames (the table top is turned over in frames 9-16, the legs lie side by
side in one mask, the first leg is screwed in by frame 71), scored against the recording's
true poses."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("torch", reason="the recognizers need the 'vision' extra (torch)")

#: Through the first leg's tighten step: while the hand turns the top over and hides half of
#: it, its masks are poor (IoU 0.2-0.4) and its estimates there 15-25 degrees off, too weak
#: to tell which way it turned; the leg attached to it decides (a clip that ends before any
#: leg is attached has the top upside down after the flip).
FRAMES = 80


@pytest.fixture(scope="module")
def demo_masks():
    from foonkit.plugins import recognizer
    from foonkit.resources import example

    demo = example("ikea/demo")
    return demo, recognizer("hfswin").recognize(demo)


def _frames(detections, first: int, last: int):
    return detections.model_copy(
        update={"frames": [f for f in detections.frames if first <= f.index <= last]}
    )


@pytest.fixture(scope="module")
def demo_poses(demo_masks):
    from foonkit.plugins import recognizer

    demo, masks = demo_masks
    out = recognizer("pose").recognize(demo, detections=_frames(masks, 0, FRAMES - 1))
    truth = json.loads((demo / "annotations.json").read_text(encoding="utf-8"))
    return demo, out, truth


def test_poses_from_predicted_masks_hold_up(demo_poses):
    from foonkit.recognizers.pose.score import compare, recording_models, visible_instances

    demo, out, truth = demo_poses
    scores = compare(
        out.model_dump(mode="json"), truth, recording_models("side_table"), visible_instances(demo)
    )
    for label in ("table_top", "leg"):
        row = scores[label].row()
        assert row["median_cm"] < 2.0 and row["p90_cm"] < 5.0, (label, row)
        assert row["rot_p90_deg"] < 10.0, (label, row)
        assert row["unmatched"] == 0, (label, row)
    # the top was turned over in the frames the hand hid half of it, and is followed: not one
    # estimate has it the wrong way up before or after (the first attached leg votes)
    assert scores["table_top"].row()["turned_over"] == 0
    assert scores["table_top"].row()["coverage_pct"] > 85
    top = [f for f in out.frames if any(o.label == "table_top" and o.pose for o in f.objects)]
    assert {f.index for f in top} >= set(range(17, FRAMES))


def test_frames_without_a_verified_pose_are_filled_at_a_lower_score(demo_poses):
    from foonkit.recognizers.pose.smooth import HELD

    _, out, _ = demo_poses
    seen = [o for f in out.frames for o in f.objects if o.pose and o.mask is not None]
    filled = [o for f in out.frames for o in f.objects if o.pose and o.mask is None]
    assert seen and filled  # legs hidden in one mask with the others are held where they lie
    best = {}
    for o in seen:
        best[o.id] = max(best.get(o.id, 0.0), o.score)
    assert all(o.score <= HELD * best[o.id] + 1e-6 for o in filled)
    assert "hold or interpolate" in out.source
    legs = {o.id for f in out.frames for o in f.objects if o.label == "leg" and o.pose}
    assert legs <= {f"leg#{k}" for k in range(1, 5)}


#: The demo's last leg is screwed in over frames 194-227 (align, spin, tighten) while the
#: hand hides its middle; the predicted top mask takes its lower half.
LAST_LEG = (196, 227)


def _last_leg_found(demo, detections) -> float:
    """Share of the frames of :data:`LAST_LEG` in which an estimated leg is within 2 cm of the
    last leg's true pose (model centres)."""
    import numpy as np
    from foonkit.recognizers.pose.score import recording_models

    from foonkit.geometry import pose_to_matrix
    from foonkit.schema.common import Pose

    centre = recording_models("side_table")["leg"][0]
    truth = json.loads((demo / "annotations.json").read_text(encoding="utf-8"))
    true = {f["index"]: f for f in truth["frames"]}
    found = []
    for f in detections.frames:
        obj = next(o for o in true[f.index]["objects"] if o.get("id") == "leg#1")
        T = pose_to_matrix(Pose.model_validate(obj["pose"]))
        c_true = T[:3, :3] @ centre + T[:3, 3]
        legs = [pose_to_matrix(o.pose) for o in f.objects if o.label == "leg" and o.pose]
        d = [np.linalg.norm(E[:3, :3] @ centre + E[:3, 3] - c_true) for E in legs]
        found.append(bool(d) and min(d) <= 0.02)
    return sum(found) / len(found)


def test_a_leg_whose_lower_half_the_top_mask_took_is_found_again(demo_masks, monkeypatch):
    """The pixels of the top's mask in front of the verified top are not the top: with them
    the last leg gets its pose in most frames of its assembly; without them (the pieces the
    leg mask gives alone), in far fewer."""
    from foonkit.recognizers.pose.frame import FrameEstimator

    from foonkit.plugins import recognizer

    demo, masks = demo_masks
    with_spare = recognizer("pose").recognize(demo, detections=_frames(masks, *LAST_LEG))
    found_with = _last_leg_found(demo, with_spare)
    assert found_with >= 0.65  # 0.72 measured
    monkeypatch.setattr(FrameEstimator, "reclaim", lambda self, frame, parts: parts)
    without = recognizer("pose").recognize(demo, detections=_frames(masks, *LAST_LEG))
    found_without = _last_leg_found(demo, without)
    assert found_without <= 0.5 and found_with - found_without >= 0.2  # 0.41 measured
