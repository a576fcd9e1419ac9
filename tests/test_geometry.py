import numpy as np
import pytest

from foonkit.geometry import (
    compose,
    interpolate,
    invert,
    look_at,
    make_transform,
    matrix_to_pose,
    matrix_to_quat,
    pose_to_matrix,
    quat_to_matrix,
    rotation_angle,
    rotation_transform,
    transform_points,
)


def random_T(rng):
    q = rng.normal(size=4)
    return make_transform(rng.normal(size=3), q / np.linalg.norm(q))


def test_quaternion_is_xyzw():
    # 90 degrees about z: x -> y
    R = quat_to_matrix([0, 0, np.sqrt(0.5), np.sqrt(0.5)])
    assert np.allclose(R @ [1, 0, 0], [0, 1, 0])
    assert np.allclose(matrix_to_quat(R), [0, 0, np.sqrt(0.5), np.sqrt(0.5)])


def test_quaternion_round_trip_and_sign():
    rng = np.random.default_rng(0)
    for _ in range(20):
        T = random_T(rng)
        q = matrix_to_quat(T)
        assert q[3] >= 0
        assert np.allclose(quat_to_matrix(q), T[:3, :3])


def test_compose_and_invert():
    rng = np.random.default_rng(1)
    T_a_b, T_b_c = random_T(rng), random_T(rng)
    T_a_c = compose(T_a_b, T_b_c)
    p_c = rng.normal(size=(5, 3))
    assert np.allclose(
        transform_points(T_a_c, p_c), transform_points(T_a_b, transform_points(T_b_c, p_c))
    )
    assert np.allclose(compose(invert(T_a_b), T_a_b), np.eye(4))


def test_pose_round_trip_is_rounded_and_canonical():
    T = rotation_transform((1, 2, 3), 2.5, (0.1, -0.2, 0.3))
    pose = matrix_to_pose(T, "demo_camera", 6)
    assert pose.frame == "demo_camera"
    assert np.allclose(pose_to_matrix(pose), T, atol=1e-5)
    assert pose.model_dump() == matrix_to_pose(T, "demo_camera", 6).model_dump()


def test_look_at_uses_opencv_axes():
    T = look_at([1, 0, 0], [0, 0, 0])
    assert np.allclose(T[:3, 2], [-1, 0, 0])  # z forward, towards the target
    assert T[2, 1] < 0  # y points down in the world
    with pytest.raises(ValueError):
        look_at([0, 0, 1], [0, 0, 0])


def test_interpolate_end_points_and_midpoint():
    T0 = make_transform((0, 0, 0))
    T1 = rotation_transform((0, 0, 1), np.pi / 2, (1, 0, 0))
    assert np.allclose(interpolate(T0, T1, 0.0), T0)
    assert np.allclose(interpolate(T0, T1, 1.0), T1)
    mid = interpolate(T0, T1, 0.5)
    assert np.isclose(rotation_angle(T0, mid), np.pi / 4)
    assert np.allclose(mid[:3, 3], [0.5, 0, 0])


def test_relative_pose_round_trips_through_a_common_frame():
    from foonkit.geometry import compose, make_transform, relative_pose, rotation_transform

    rng = np.random.default_rng(3)
    for _ in range(20):
        T_a_b = rotation_transform(rng.normal(size=3), rng.uniform(-3, 3), rng.normal(size=3))
        T_b_c = rotation_transform(rng.normal(size=3), rng.uniform(-3, 3), rng.normal(size=3))
        T_a_c = compose(T_a_b, T_b_c)
        np.testing.assert_allclose(relative_pose(T_a_b, T_a_c), T_b_c, atol=1e-12)
        np.testing.assert_allclose(compose(T_a_b, relative_pose(T_a_b, T_a_c)), T_a_c, atol=1e-12)
    assert np.allclose(
        relative_pose(make_transform((1, 2, 3)), make_transform((1, 2, 3))), np.eye(4)
    )


def test_object_frames_name_the_instance():
    from foonkit.geometry import frame_object, object_frame

    assert object_frame("leg#2") == "object:leg#2"
    assert frame_object("object:table_top") == "table_top"
    assert frame_object("world") is None
