"""ICP refinement pulls a nearby pose onto the observed surface."""

from __future__ import annotations

import numpy as np
import pytest
from foonkit.recognizers.pose.objects import furniture_models
from foonkit.recognizers.pose.refine import icp
from scipy.spatial import cKDTree

from foonkit.geometry import make_transform, rotation_transform
from foonkit.metrics.pose import adds


@pytest.mark.parametrize("plane", [True, False])
def test_icp_recovers_a_pose_a_few_centimetres_off(plane):
    top = furniture_models("side_table")["side_table/table_top"]
    T_true = rotation_transform((1, 0.2, 0), 2.4, (0.05, -0.02, 1.1))
    # what a camera looking down -z of the camera frame sees: the faces turned towards it
    n_cam = top.normals @ T_true[:3, :3].T
    seen = top.points[n_cam[:, 2] < -0.1]
    observed = seen @ T_true[:3, :3].T + T_true[:3, 3]
    T0 = T_true @ rotation_transform((0, 0, 1), np.radians(6)) @ make_transform((0.02, -0.015, 0))
    T = icp(
        T0, observed, cKDTree(top.points), top.points, 20, normals=top.normals if plane else None
    )
    before, after = adds(top.points, T0, T_true), adds(top.points, T, T_true)
    if plane:  # point-to-plane converges
        assert after < 0.003 and after < 0.3 * before
    else:  # point-to-point improves, but crawls along the large flat faces
        assert after < before
