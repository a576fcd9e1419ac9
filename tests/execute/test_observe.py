"""The executor's estimated part poses (``--pose-source estimator``): hfswin masks and the pose
estimator on the setup camera's rendered image, matched to the part ids; and its failures."""

from __future__ import annotations

import math

import numpy as np
import pytest
from foonkit.executors.pybullet.observe import (
    ObservationFailed,
    PartShape,
    box_entry_depth,
    box_rotations,
    depth_jumps,
    label_pieces,
    match_parts,
    split_bars,
)

from foonkit.geometry import make_transform, rotation_transform
from foonkit.io.furniture import load_furniture
from foonkit.resources import furniture_dir

SIDE = load_furniture(furniture_dir("side_table"))
SHAPES = {p.id: PartShape.of(p) for p in SIDE.parts}


def test_box_symmetries_of_the_parts():
    assert len(box_rotations((0.04, 0.04, 0.33))) == 8  # leg: square section
    assert len(box_rotations((0.35, 0.35, 0.04))) == 8  # top: square slab
    assert len(box_rotations((0.1, 0.2, 0.3))) == 4
    leg = SHAPES["leg#1"]
    T = make_transform((0.1, 0.2, 0.9))
    for E in leg.equivalents(T):  # every equivalent puts the box in the same place
        np.testing.assert_allclose(leg.centre_of(E), leg.centre_of(T), atol=1e-12)
    flipped = T @ leg.equivalents(np.eye(4))[3]
    assert leg.error(flipped, T)[1] < 1e-9  # symmetry-aware rotation error


def test_identical_legs_take_the_ids_of_the_nearest_beliefs_and_the_right_ends():
    priors = {
        f"leg#{k}": rotation_transform((0, 1, 0), math.pi / 2, (0.08 * k, 0.1, 0.8))
        for k in (1, 2, 3)
    }
    leg = SHAPES["leg#1"]
    # estimates in another order, each read end for end (a symmetric equivalent), 5 mm off
    estimates = []
    for k in (3, 1, 2):
        T = priors[f"leg#{k}"] @ leg.equivalents(np.eye(4))[5]
        T[:3, 3] += (0.005, 0.0, 0.0)
        estimates.append(T)
    shapes = {k: SHAPES[k] for k in priors}
    matched = match_parts({"leg": estimates}, priors, shapes)
    assert sorted(matched) == ["leg#1", "leg#2", "leg#3"]
    for part, (T, offset, index) in matched.items():
        assert index == (3, 1, 2).index(int(part[-1]))  # the instance it was given
        assert offset == pytest.approx(0.005)
        np.testing.assert_allclose(T[:3, :3], priors[part][:3, :3], atol=1e-9)  # same end


def test_depth_jumps_cut_outlines_not_slanted_planes():
    slanted = np.tile(np.linspace(0.5, 1.5, 80), (60, 1))  # 1.3 cm per pixel
    assert not depth_jumps(slanted).any()
    step = slanted.copy()
    step[:, 40:] += 0.05
    edge = depth_jumps(step)
    assert edge[:, 38:42].all() and not edge[:, :38].any() and not edge[:, 42:].any()


def test_a_part_seen_against_nothing_keeps_its_outline():
    depth = np.zeros((20, 40))
    depth[:, 14:27] = 1.6  # a leg standing up, 13 pixels wide, with no reading around it
    edge = depth_jumps(depth)
    assert not edge.any()  # nothing to tell it apart from: no pixel of it is cut
    depth[:, :14] = 2.4  # the bench far behind it on one side: that side is an edge
    edge = depth_jumps(depth)
    assert edge[:, 13:15].all() and not edge[:, 16:].any()


def test_a_part_sized_region_of_another_class_keeps_its_pixels():
    keep = np.zeros((60, 80), dtype=bool)
    keep[10:50, 5:75] = True  # one piece: a top with a leg standing on it, no depth edge
    top = keep.copy()
    top[10:50, 60:75] = False
    leg = keep & ~top  # 600 pixels of leg, 2200 of top: the top has 79 % of the votes
    stray = np.zeros_like(keep)
    stray[30:33, 20:23] = True  # a few pixels of the top the segmenter called leg
    out = label_pieces({"table_top": top & ~stray, "leg": leg | stray}, keep, min_pixels=100)
    np.testing.assert_array_equal(out["leg"], leg)  # the leg stays a leg (the stray
    assert out["table_top"].sum() == top.sum() - stray.sum()  # pixels are too few for one)
    # a piece with only stray pixels of another class is that class whole
    out = label_pieces({"table_top": top | leg, "leg": stray}, keep, min_pixels=100)
    assert "leg" not in out and out["table_top"].sum() == keep.sum()


def test_rays_enter_a_box_at_its_near_face():
    K = np.array([[100.0, 0.0, 50.0], [0.0, 100.0, 50.0], [0.0, 0.0, 1.0]])
    T = make_transform((0.0, 0.0, 1.0))
    lo, hi = np.array([-0.1, -0.1, -0.05]), np.array([0.1, 0.1, 0.05])
    depth = box_entry_depth([50, 55, 95], [50, 50, 50], K, T, lo, hi)
    np.testing.assert_allclose(depth[:2], 0.95)
    assert depth[2] == np.inf  # that ray passes beside the box


def _bars_image(ends):
    """Points (H x W x 3, a plane 1 m away, 1 mm a pixel) and the mask of 4 cm wide bars
    lying on it between the given pixel ``ends`` [((x0, y0), (x1, y1))]."""
    H, W = 200, 400
    v, u = np.mgrid[0:H, 0:W]
    points = np.stack([u * 0.001, v * 0.001, np.ones((H, W))], axis=-1)
    mask = np.zeros((H, W), dtype=bool)
    for (x0, y0), (x1, y1) in ends:
        a, b = np.array([x0, y0], float), np.array([x1, y1], float)
        d = (b - a) / np.linalg.norm(b - a)
        rel = np.stack([u - a[0], v - a[1]], axis=-1)
        along = rel @ d
        across = np.abs(rel @ np.array([-d[1], d[0]]))
        mask |= (along >= 0) & (along <= np.linalg.norm(b - a)) & (across <= 20)
    return points, mask


def test_legs_touching_in_the_image_are_cut_apart_and_a_single_leg_is_not():
    from scipy import ndimage

    radius = math.hypot(0.04, 0.04) / 2
    # two legs in a V, touching at their left ends (no depth step between them)
    points, mask = _bars_image([((40, 60), (360, 60)), ((40, 100), (360, 150))])
    assert ndimage.label(mask)[1] == 1
    split = split_bars(mask, points, radius, most=4)
    pieces, count = ndimage.label(split)
    assert count == 2
    sizes = np.bincount(pieces.ravel())[1:]
    assert sizes.min() > 0.4 * mask.sum() / 2  # each about one leg, not a sliver
    assert split.sum() > 0.95 * mask.sum()  # only the seam is cut away
    # one leg stays whole, and so does a V when the class has no leg to spare
    points, single = _bars_image([((40, 60), (360, 90))])
    np.testing.assert_array_equal(split_bars(single, points, radius, most=4), single)
    points, mask = _bars_image([((40, 60), (360, 60)), ((40, 100), (360, 150))])
    np.testing.assert_array_equal(split_bars(mask, points, radius, most=1), mask)


# ---------------------------------------------------------------------- on a rendered frame

pytest.importorskip("pybullet")
pytest.importorskip("torch")
pytest.importorskip("safetensors")


@pytest.fixture(scope="module")
def cell():
    """The cell of placement seed 6 (bench/observe.py: the chain's first look finds every
    part on seeds 1-6; on 6 every part within 1 mm)."""
    from foonkit.check.load import load_document
    from foonkit.compile import compile_plan
    from foonkit.plugins import executor
    from foonkit.resources import default_scene, example

    plan = load_document(example("ikea/demo") / "plan.json", "plan")
    program = compile_plan(plan, default_scene("side_table"))
    backend = executor("pybullet", seed=6, pose_source="estimator")
    backend.setup(program)
    yield backend
    backend.teardown()


def test_the_chain_finds_every_part_near_its_true_pose(cell):
    source = cell.pose_source
    assert "hfswin" in source.description and "pose" in source.description
    assert "hfswin_cell.safetensors" in source.description  # the cell's own segmenter
    parts = sorted(cell.cell.true_poses())
    seen = source.observe(parts)
    T_camera_world = np.linalg.inv(cell.T_world_camera)
    errors = {}
    for part in parts:
        truth = T_camera_world @ cell.cell.true_poses()[part]
        errors[part] = SHAPES[part].error(seen[part], truth)
    assert errors["table_top"][0] < 0.005 and errors["table_top"][1] < math.radians(3), errors
    legs = sorted(errors[k][0] for k in parts if k.startswith("leg"))
    assert legs[2] < 0.005, errors  # three of the four legs within 5 mm
    assert legs[3] < 0.03, errors  # and none further off than 3 cm
    assert max(errors[k][1] for k in parts) < math.radians(5), errors
    # the same image is not run through the chain again
    looks = source.looks
    source.observe(["leg#2"])
    assert source.looks == looks


def test_a_part_the_camera_cannot_see_fails_the_observation(cell):
    source = cell.pose_source
    saved = cell.cell.poses["leg#4"].copy()
    try:
        cell.cell.set_part("leg#4", make_transform((3.0, 3.0, -2.0)))  # far out of view
        with pytest.raises(ObservationFailed, match="has no leg#4.*found 3 of 4 leg"):
            source.observe(["leg#4"])
    finally:
        cell.cell.set_part("leg#4", saved)


def test_an_estimate_far_from_where_the_robot_put_the_part_fails(cell):
    source = cell.pose_source
    believed = cell.cell.poses["leg#2"] @ make_transform((0.0, 0.0, 0.2))  # 20 cm along it
    with pytest.raises(ObservationFailed, match=r"leg#2 \d+\.\d cm from where the robot"):
        source.observe(["leg#2"], {"leg#2": believed})


def test_a_part_the_robot_hides_is_where_the_robot_put_it(cell, monkeypatch):
    source = cell.pose_source
    parts = sorted(cell.cell.true_poses())
    source.observe(parts)  # the chain's estimates of this image
    rgb, depth, robot = source.render()
    # the same image, with the robot's silhouette over all of it: every part is hidden
    monkeypatch.setattr(source, "render", lambda: (rgb, depth, np.ones_like(robot)))
    T_world_leg = cell.cell.poses["leg#2"] @ make_transform((0.0, 0.0, 0.01))  # 1 cm along it
    hidden = source.hidden
    seen = source.observe(["leg#2"], {"leg#2": T_world_leg})
    np.testing.assert_allclose(cell.T_world_camera @ seen["leg#2"], T_world_leg, atol=1e-9)
    assert source.hidden == hidden + 1
    # a held part is looked at, however much the gripper hides of it
    seen = source.observe(["leg#2"], {"leg#2": T_world_leg}, held="leg#2")
    truth = np.linalg.inv(cell.T_world_camera) @ cell.cell.poses["leg#2"]
    assert SHAPES["leg#2"].error(seen["leg#2"], truth)[0] < 0.005
    # and an estimate far from where the robot put it fails, hidden or not
    far = cell.cell.poses["leg#2"] @ make_transform((0.0, 0.0, 0.2))
    with pytest.raises(ObservationFailed, match=r"leg#2 \d+\.\d cm from where the robot"):
        source.observe(["leg#2"], {"leg#2": far})


def test_a_part_behind_the_held_leg_is_where_the_robot_put_it(cell, monkeypatch):
    source = cell.pose_source
    parts = sorted(cell.cell.true_poses())
    source.observe(parts)
    rgb, depth, robot = source.render()
    T_camera_world = np.linalg.inv(cell.T_world_camera)
    T_top = cell.cell.poses["table_top"]
    believed = T_top @ make_transform((0.004, 0.0, 0.0))  # where the robot put it, 4 mm off
    outline = source._outline("table_top", T_camera_world @ believed)
    # something held up in front of the top covers half its outline (not the robot: the
    # silhouette stays empty)
    nearer = depth.copy()
    cols = np.nonzero(outline.any(axis=0))[0]
    front = outline & (np.arange(depth.shape[1])[None, :] < cols[len(cols) // 2])
    nearer[front] = depth[front] - 0.2
    monkeypatch.setattr(source, "render", lambda: (rgb, nearer, np.zeros_like(robot)))
    kept = source.hidden + source.believed
    seen = source.observe(["table_top"], {"table_top": believed})
    np.testing.assert_allclose(cell.T_world_camera @ seen["table_top"], believed, atol=1e-9)
    # kept as hidden, or (the pose estimator reports the half-covered top's weak estimate)
    # because the belief explains the image better than that estimate
    assert source.hidden + source.believed == kept + 1


def test_a_placed_part_is_where_the_robot_put_it_unless_the_image_says_otherwise(cell):
    source = cell.pose_source
    parts = sorted(cell.cell.true_poses())
    T_camera_world = np.linalg.inv(cell.T_world_camera)
    truth = T_camera_world @ cell.cell.poses["table_top"]
    source.observe(parts)
    estimate = source._estimates["table_top"][0].copy()
    assert SHAPES["table_top"].error(estimate, truth)[0] < 0.003
    try:
        # an estimate 3 cm and 8 degrees off, and the robot's belief where the top is: the
        # belief explains the depth image better and is taken
        bad = rotation_transform((0, 0, 1), math.radians(8)) @ estimate
        bad[:3, 3] += (0.03, 0.0, 0.0)
        source._estimates["table_top"][0] = bad
        believed = source.believed
        seen = source.observe(["table_top"], {"table_top": cell.cell.poses["table_top"]})
        np.testing.assert_allclose(seen["table_top"], truth, atol=1e-9)
        assert source.believed == believed + 1
    finally:
        source._estimates["table_top"][0] = estimate
    # a good estimate and a belief 1.5 cm off: the estimate explains the image better
    off = cell.cell.poses["table_top"] @ make_transform((0.015, 0.0, 0.0))
    seen = source.observe(["table_top"], {"table_top": off})
    assert SHAPES["table_top"].error(seen["table_top"], truth)[0] < 0.003


def test_a_part_let_go_on_the_bench_is_believed_resting_on_it(cell):
    skills = cell.skills
    T_leg = cell.cell.poses["leg#2"]
    try:
        skills.part_belief["leg#2"] = make_transform((0.0, 0.0, 0.004)) @ T_leg  # 4 mm up
        skills.rest_belief("leg#2")
        np.testing.assert_allclose(skills.part_belief["leg#2"], T_leg, atol=1e-9)
        high = make_transform((0.0, 0.0, 0.05)) @ T_leg  # too high to be resting: kept
        skills.part_belief["leg#2"] = high
        skills.rest_belief("leg#2")
        np.testing.assert_allclose(skills.part_belief["leg#2"], high)
    finally:
        skills.part_belief.pop("leg#2", None)
