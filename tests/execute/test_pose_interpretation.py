"""Pose interpretation: demonstration camera -> anchor (table top) -> setup camera -> world."""

import numpy as np

from foonkit.geometry import (
    camera_to_camera,
    compose,
    interpret_pose,
    invert,
    look_at,
    make_transform,
    pose_error,
    relative_pose,
    rotation_transform,
    transfer_pose,
    translation_only_transfer,
)

# the table top on the bench, a leg assembled under one of its corners
T_WORLD_TOP = rotation_transform((0, 0, 1), 0.3, (-0.22, 0.05, 0.02))
T_TOP_LEG = make_transform((0.155, -0.155, -0.02))
T_WORLD_LEG = T_WORLD_TOP @ T_TOP_LEG
# the demonstration camera and the setup camera look at the bench from different sides
T_WORLD_DEMO = look_at((0.9, -0.8, 0.65), (0.0, 0.0, 0.1))
T_WORLD_SETUP = look_at((-0.7, -0.9, 0.9), (0.0, 0.1, 0.0))


def seen_from(T_world_camera, T_world_object):
    return invert(T_world_camera) @ T_world_object


def test_transfer_through_the_anchor_recovers_the_part_in_the_setup_camera():
    T_demo_top, T_demo_leg = (
        seen_from(T_WORLD_DEMO, T_WORLD_TOP),
        seen_from(T_WORLD_DEMO, T_WORLD_LEG),
    )
    T_setup_top = seen_from(T_WORLD_SETUP, T_WORLD_TOP)
    T_setup_leg = transfer_pose(T_demo_leg, T_demo_top, T_setup_top)
    assert np.allclose(T_setup_leg, seen_from(T_WORLD_SETUP, T_WORLD_LEG), atol=1e-12)
    # T_c1_c2 is the setup camera in the demonstration camera's frame
    assert np.allclose(
        camera_to_camera(T_demo_top, T_setup_top), invert(T_WORLD_DEMO) @ T_WORLD_SETUP
    )


def test_anchor_relative_pose_through_the_setup_camera_into_the_world():
    T_top_leg = relative_pose(
        seen_from(T_WORLD_DEMO, T_WORLD_TOP), seen_from(T_WORLD_DEMO, T_WORLD_LEG)
    )
    assert np.allclose(T_top_leg, T_TOP_LEG, atol=1e-12)
    # the anchor has moved in the cell (another placement): the part follows it
    T_world_top_cell = rotation_transform((0, 0, 1), -0.1, (-0.2, -0.02, 0.02))
    T_setup_top = seen_from(T_WORLD_SETUP, T_world_top_cell)
    T_world_leg = interpret_pose(T_top_leg, T_setup_top, T_WORLD_SETUP)
    assert np.allclose(T_world_leg, compose(T_world_top_cell, T_TOP_LEG), atol=1e-12)


def test_the_papers_translation_only_formula_misplaces_a_part_when_the_cameras_differ():
    T_demo_top, T_demo_leg = (
        seen_from(T_WORLD_DEMO, T_WORLD_TOP),
        seen_from(T_WORLD_DEMO, T_WORLD_LEG),
    )
    T_setup_top = seen_from(T_WORLD_SETUP, T_WORLD_TOP)
    truth = seen_from(T_WORLD_SETUP, T_WORLD_LEG)[:3, 3]
    paper = translation_only_transfer(T_demo_leg[:3, 3], T_demo_top[:3, 3], T_setup_top[:3, 3])
    ours = transfer_pose(T_demo_leg, T_demo_top, T_setup_top)[:3, 3]
    assert np.linalg.norm(ours - truth) < 1e-9
    # the leg sits 0.22 m from the top's centre: rotated by the cameras' relative orientation,
    # that offset lands tens of centimetres away
    assert np.linalg.norm(paper - truth) > 0.1


def test_the_papers_formula_holds_when_the_cameras_share_an_orientation():
    T_world_shifted = T_WORLD_DEMO.copy()
    T_world_shifted[:3, 3] += (0.3, -0.2, 0.1)  # same orientation, another place
    T_demo_top, T_demo_leg = (
        seen_from(T_WORLD_DEMO, T_WORLD_TOP),
        seen_from(T_WORLD_DEMO, T_WORLD_LEG),
    )
    T_setup_top = seen_from(T_world_shifted, T_WORLD_TOP)
    truth = seen_from(T_world_shifted, T_WORLD_LEG)[:3, 3]
    paper = translation_only_transfer(T_demo_leg[:3, 3], T_demo_top[:3, 3], T_setup_top[:3, 3])
    assert np.linalg.norm(paper - truth) < 1e-9


def test_pose_error_in_metres_and_radians():
    a = make_transform((0.1, 0.0, 0.0))
    b = rotation_transform((0, 0, 1), np.radians(10), (0.1, 0.03, 0.04))
    position, rotation = pose_error(a, b)
    assert np.isclose(position, 0.05) and np.isclose(rotation, np.radians(10))
