"""Where a leg lies along its axis, from the ends the setup camera sees
(``foonkit.executors.pybullet.bar_ends``), on depth images rendered here from boxes: a leg on
the bench seen from the side, with things beside, in front of and across its ends."""

from __future__ import annotations

import math

import numpy as np
import pytest
from foonkit.executors.pybullet.bar_ends import BarShape, along, measure_ends
from foonkit.executors.pybullet.observe import box_entry_depth, frame_view

from foonkit.geometry import invert, rotation_transform
from foonkit.io.furniture import load_furniture
from foonkit.resources import furniture_dir

LEG = BarShape.of(load_furniture(furniture_dir("side_table")).part("leg#1").model.mesh.vertices)
BENCH = (0.9, 0.6, 0.75)
W, H = 320, 240
K = np.array([[280.0, 0.0, W / 2], [0.0, 280.0, H / 2], [0.0, 0.0, 1.0]])
BODY = (np.array([-0.02, -0.02, -0.30]), np.array([0.02, 0.02, 0.0]))
SCREW = (np.array([-0.004, -0.004, 0.0]), np.array([0.004, 0.004, 0.03]))


def look_at(eye, target) -> np.ndarray:
    """``T_world_camera`` of a camera at ``eye`` looking at ``target`` (z forward, y down)."""
    eye, target = np.asarray(eye, float), np.asarray(target, float)
    z = (target - eye) / np.linalg.norm(target - eye)
    x = np.cross(z, (0.0, 0.0, 1.0))
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    T[:3, 3] = eye
    return T


CAMERA = look_at((0.0, -0.9, 0.75), (0.0, 0.0, 0.0))


def lying_leg(x=0.0, y=0.0, yaw=0.0) -> np.ndarray:
    """``T_world_leg`` of a leg lying on the bench, its axis along world x turned by ``yaw``,
    its screw end towards +x."""
    T = rotation_transform((0, 0, 1), yaw) @ rotation_transform((0, 1, 0), math.pi / 2)
    T[:3, 3] = rotation_transform((0, 0, 1), yaw)[:3, :3] @ (0.15, 0.0, 0.0) + (x, y, 0.02)
    return T


def render(boxes):
    """(depth, id of the nearest box per pixel, -1 for none) of boxes [(T_world_box, lo, hi)]
    and the bench, seen from :data:`CAMERA`."""
    ys, xs = np.mgrid[0:H, 0:W]
    xs, ys = xs.ravel(), ys.ravel()
    T_camera_world = invert(CAMERA)
    bench = (np.eye(4), np.array([-0.45, -0.3, -0.75]), np.array([0.45, 0.3, 0.0]))
    depths = [
        box_entry_depth(xs, ys, K, T_camera_world @ T, lo, hi) for T, lo, hi in [bench, *boxes]
    ]
    stack = np.stack(depths)
    nearest = np.argmin(stack, axis=0)
    depth = stack.min(axis=0)
    ids = np.where(np.isfinite(depth), nearest - 1, -2)
    depth = np.where(np.isfinite(depth), depth, 0.0)
    return depth.reshape(H, W), ids.reshape(H, W)


def leg_boxes(T):
    return [(T, *BODY), (T, *SCREW)]


def view_of(depth, robot=None, parts=None):
    robot = np.zeros(depth.shape, dtype=bool) if robot is None else robot
    view = frame_view(depth, robot, K, CAMERA, BENCH)
    if parts is not None:
        view.parts = parts
    return view


def estimate(T_world_leg, shift):
    """The leg's ``T_camera_leg``, ``shift`` metres off along its axis (an estimate)."""
    return along(invert(CAMERA) @ T_world_leg, LEG, shift)


def placed(T_estimate, ends):
    shift, how = ends.shift(T_estimate, LEG)
    return (None if shift is None else along(T_estimate, LEG, shift)), how


def axial_error(T_camera_leg, T_world_leg) -> float:
    T = CAMERA @ T_camera_leg
    return float((T[:3, 3] - T_world_leg[:3, 3]) @ T_world_leg[:3, 2])


def leg_local_points(depth, mask, T_world_leg):
    """(rows, columns, (N, 3) points in the leg's frame) of the depth pixels in ``mask``."""
    T_camera_leg = invert(CAMERA) @ T_world_leg
    ys, xs = np.nonzero(mask)
    rays = np.stack([(xs - K[0, 2]) / K[0, 0], (ys - K[1, 2]) / K[1, 1], np.ones(len(xs))], 1)
    local = (rays * depth[ys, xs][:, None] - T_camera_leg[:3, 3]) @ T_camera_leg[:3, :3]
    return ys, xs, local


def test_the_leg_model_has_a_full_section_body_and_a_thin_screw():
    assert LEG.axis == 2 and LEG.body == pytest.approx((-0.30, 0.0))
    assert LEG.tips[0] == pytest.approx((0.0, 0.0))
    assert LEG.tips[1] == pytest.approx((0.03, 0.004))


def test_free_ends_place_a_leg_the_estimate_put_2_cm_off():
    T_leg = lying_leg()
    depth, ids = render(leg_boxes(T_leg))
    mask = (ids == 0) | (ids == 1)
    T_est = estimate(T_leg, 0.02)
    ends = measure_ends(T_est, LEG, view_of(depth, parts=mask), mask, mask)
    assert ends is not None and ends.free == (True, True)
    T, how = placed(T_est, ends)
    assert how == "both ends"
    assert abs(axial_error(T, T_leg)) < 0.003  # the screw (the thin tip) does not count


def test_an_end_behind_a_nearer_part_does_not_fix_the_leg():
    T_leg = lying_leg()
    # a slab standing in front of the screw end, nearer the camera
    slab = (np.eye(4), np.array([0.10, -0.12, 0.0]), np.array([0.25, -0.08, 0.12]))
    depth, ids = render([*leg_boxes(T_leg), slab])
    mask = (ids == 0) | (ids == 1)
    T_est = estimate(T_leg, -0.015)
    ends = measure_ends(T_est, LEG, view_of(depth, parts=mask | (ids == 2)), mask, mask)
    assert ends is not None
    lo_free, hi_free = ends.free
    assert lo_free and not hi_free
    T, how = placed(T_est, ends)
    assert how == "one end" and abs(axial_error(T, T_leg)) < 0.003
    # taking the cut end as the leg's end instead would put it centimetres off
    hidden_end = CAMERA[:3, :3] @ ends.ends[1] + CAMERA[:3, 3]
    assert float((hidden_end - T_leg[:3, 3]) @ T_leg[:3, 2]) < -0.02


def test_an_end_in_the_robots_silhouette_does_not_fix_the_leg_and_two_hidden_ends_none():
    T_leg = lying_leg()
    depth, ids = render(leg_boxes(T_leg))
    mask = (ids == 0) | (ids == 1)
    # the fingers over the screw end: the robot's silhouette covers its last 6 cm
    ys, xs, local = leg_local_points(depth, mask, T_leg)
    robot = np.zeros(depth.shape, dtype=bool)
    grip = local[:, 2] > -0.06
    robot[ys[grip], xs[grip]] = True
    T_est = estimate(T_leg, 0.01)
    ends = measure_ends(T_est, LEG, view_of(depth, robot, mask), mask & ~robot, mask)
    assert ends.free == (True, False)
    T, _ = placed(T_est, ends)
    assert abs(axial_error(T, T_leg)) < 0.003
    # both ends in the silhouette: the image does not fix it along its axis
    far = local[:, 2] < -0.25
    robot[ys[far], xs[far]] = True
    ends = measure_ends(T_est, LEG, view_of(depth, robot, mask), mask & ~robot, mask)
    assert ends.free == (False, False)
    assert placed(T_est, ends) == (None, "no free end")


def test_pieces_the_fingers_cut_a_leg_into_are_one_leg():
    from scipy import ndimage

    T_leg = lying_leg()
    depth, ids = render(leg_boxes(T_leg))
    mask = (ids == 0) | (ids == 1)
    ys, xs, local = leg_local_points(depth, mask, T_leg)
    robot = np.zeros(depth.shape, dtype=bool)
    fingers = (local[:, 2] > -0.17) & (local[:, 2] < -0.13)  # across the middle
    robot[ys[fingers], xs[fingers]] = True
    cut = mask & ~robot
    assert ndimage.label(cut)[1] == 2
    T_est = estimate(T_leg, 0.03)  # fitted to one piece: 3 cm off
    ends = measure_ends(T_est, LEG, view_of(depth, robot, cut), cut, cut)
    lo, hi = (CAMERA[:3, :3] @ e + CAMERA[:3, 3] for e in ends.ends)
    along_leg = sorted(float((p - T_leg[:3, 3]) @ T_leg[:3, 2]) for p in (lo, hi))
    assert along_leg[0] == pytest.approx(-0.30, abs=0.004)  # both pieces: the whole leg
    assert along_leg[1] == pytest.approx(0.0, abs=0.004)
    T, how = placed(T_est, ends)
    assert how == "both ends" and abs(axial_error(T, T_leg)) < 0.003


def test_a_leg_touching_the_end_of_another_does_not_lengthen_it():
    T_leg = lying_leg()
    # a second leg across the far end of the first, its side against that end: its top face
    # continues the first one's
    T_other = lying_leg(x=-0.17, y=0.0, yaw=math.pi / 2)
    depth, ids = render([*leg_boxes(T_leg), *leg_boxes(T_other)])
    mask = ids >= 0
    T_est = estimate(T_leg, 0.0)
    view = view_of(depth, parts=mask)

    def far_end(ends) -> float:
        return min(
            float((CAMERA[:3, :3] @ e + CAMERA[:3, 3] - T_leg[:3, 3]) @ T_leg[:3, 2])
            for e in ends.ends
        )

    alone = measure_ends(T_est, LEG, view, mask, mask)
    assert far_end(alone) < -0.33  # the other leg's top face taken for this one's
    told = measure_ends(T_est, LEG, view, mask, mask, [(invert(CAMERA) @ T_other, LEG)])
    assert far_end(told) == pytest.approx(-0.30, abs=0.004)
