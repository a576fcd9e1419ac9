"""Pixels a class mask gives to the wrong class, on a constructed scene: a side-table top facing
a 320 x 240 camera 1.4 m away, a leg standing 15 cm in front of it and reaching past its
lower edge, the far wall 3 m away. The top's class mask took the leg's pixels in front of the
top (they look alike) and spills two pixels past the top's outline onto the wall; the leg's
mask has only the part below the top."""

from __future__ import annotations

import numpy as np
import pytest
from foonkit.recognizers.pose.estimate import Estimator, Result
from foonkit.recognizers.pose.frame import Candidate, FrameData, FrameEstimator, FrameParts
from foonkit.recognizers.pose.objects import dense_surface
from foonkit.recognizers.pose.recognizer import bundled_weights
from foonkit.recognizers.pose.verify import DEPTH_TOLERANCE, dilate, render_depth

from foonkit.geometry import make_transform, rotation_transform

K = np.array([[262.5, 0.0, 159.5], [0.0, 262.5, 119.5], [0.0, 0.0, 1.0]])
H, W = 240, 320
TOP, LEG = "side_table/table_top", "side_table/leg"
T_TOP = make_transform((0.0, 0.05, 1.4))  # its large face towards the camera
# the leg's long axis (its model's -z) pointing down the image, its screw end inside the top
T_LEG = rotation_transform((1, 0, 0), np.pi / 2, (0.05, 0.0, 1.25))


def _zbuffer(key: str, T: np.ndarray) -> np.ndarray:
    X = dense_surface(key).data @ T[:3, :3].T + T[:3, 3]
    u = np.floor(K[0, 0] * X[:, 0] / X[:, 2] + K[0, 2] + 0.5).astype(int)
    v = np.floor(K[1, 1] * X[:, 1] / X[:, 2] + K[1, 2] + 0.5).astype(int)
    ok = (u >= 0) & (u < W) & (v >= 0) & (v < H)
    zbuf = np.full((H, W), np.inf)
    np.minimum.at(zbuf, (v[ok], u[ok]), X[ok, 2])
    return zbuf


@pytest.fixture(scope="module")
def scene():
    top, leg = _zbuffer(TOP, T_TOP), _zbuffer(LEG, T_LEG)
    depth = np.full((H, W), 3.0)
    depth = np.minimum(depth, np.minimum(top, leg)).astype(np.float32)
    top_px, leg_px = top < np.minimum(leg, 3.0), leg < np.minimum(top, 3.0)
    silhouette = np.isfinite(top)
    leg_on_top = leg_px & silhouette  # the leg in front of the top
    spill = dilate(silhouette, 2) & ~silhouette & ~leg_px  # the top's mask on the wall
    masks = {"table_top": top_px | leg_on_top | spill, "leg": leg_px & ~silhouette}
    frame = FrameData(np.zeros((H, W, 3), np.uint8), depth, K, masks)
    frames = FrameEstimator(Estimator(bundled_weights()), {"table_top": TOP, "leg": LEG},
                            {"table_top": 1, "leg": 4})  # fmt: skip
    return frames, frame, top_px, leg_on_top, spill


def _verified(frames: FrameEstimator, frame: FrameData, label: str, T, piece) -> Candidate:
    check = frames.check(frame, label, T, piece)
    return Candidate(label, piece, Result(T, 1.0, int(piece.sum()), (0, 0, 1)), check, T[:3, 3])


def test_the_scene_is_what_the_docstring_says(scene):
    frames, frame, top_px, leg_on_top, spill = scene
    assert top_px.sum() > 3000 and leg_on_top.sum() > 300 and spill.sum() > 300
    assert frame.masks["leg"].sum() > 100  # the leg below the top's edge
    top = _verified(frames, frame, "table_top", T_TOP, frame.masks["table_top"])
    assert top.possible  # the top's true pose passes verification despite the mask


def test_pixels_the_top_mask_took_from_the_leg_in_front_of_it_are_spare(scene):
    frames, frame, top_px, leg_on_top, spill = scene
    top = _verified(frames, frame, "table_top", T_TOP, frame.masks["table_top"])
    parts = {"table_top": FrameParts([top], []), "leg": FrameParts([], [])}
    spare = frames.spare_pixels(frame, parts)
    assert (spare & leg_on_top).sum() >= 0.95 * leg_on_top.sum()
    assert not (spare & top_px).any()  # the top's own pixels are the top
    assert not (spare & spill).any()  # the mask's outline on the wall is behind, not in front
    assert not (spare & frame.masks["leg"]).any()  # the leg's class gives nothing: 0 of 4 seen


def test_without_a_verified_top_nothing_is_known_not_to_be_the_top(scene):
    frames, frame, *_ = scene
    weak = _verified(frames, frame, "table_top", T_TOP @ make_transform((0.1, 0, 0)),
                     frame.masks["table_top"])  # fmt: skip
    parts = {"table_top": FrameParts([], [weak]), "leg": FrameParts([], [])}
    assert not frames.spare_pixels(frame, parts).any()


def test_a_rendered_pose_fills_its_silhouette_and_no_more(scene):
    surface = render_depth(T_TOP, Estimator(bundled_weights()).models[TOP].points, (H, W), K)
    silhouette = np.isfinite(_zbuffer(TOP, T_TOP))
    inside = np.isfinite(surface)
    assert (inside & silhouette).sum() >= 0.97 * silhouette.sum()
    assert (inside & ~dilate(silhouette, 1)).sum() == 0
    front = np.abs(surface[inside] - 1.38)  # the face towards the camera, 2 cm before its centre
    assert np.median(front) < DEPTH_TOLERANCE
