"""The renderer honours the intrinsics exactly: a box at a known point covers exactly the
pixels whose centres its projection covers."""

import numpy as np
import pytest

from foonkit.geometry import invert, look_at, transform_points
from foonkit.synth.render import CameraModel


@pytest.mark.parametrize("offset", [(0.0, 0.0), (7.3, -4.2)])
def test_box_covers_the_pixels_its_projection_covers(offset):
    import pybullet as p

    client = p.connect(p.DIRECT)
    try:
        W, H = 160, 120
        cam = CameraModel(W, H, 150, 140, (W - 1) / 2 + offset[0], (H - 1) / 2 + offset[1], look_at([0.1, -1, 0.3], [0, 0, 0]))
        shape = p.createVisualShape(p.GEOM_BOX, halfExtents=[0.03] * 3, physicsClientId=client)
        for centre in ([0, 0, 0], [0.2, 0.1, 0.05], [-0.3, -0.1, 0.1]):
            body = p.createMultiBody(0, -1, shape, basePosition=centre, physicsClientId=client)
            *_, seg = p.getCameraImage(W, H, cam.view_gl(), cam.projection_gl(), renderer=p.ER_TINY_RENDERER, physicsClientId=client)
            v, u = np.nonzero(np.asarray(seg).reshape(H, W) == body)
            corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * 0.03 + centre
            uvw = transform_points(invert(cam.T_world_camera), corners) @ cam.K.T
            uv = uvw[:, :2] / uvw[:, 2:]
            # the box's silhouette is convex: its pixel extent matches the projected corners
            assert abs(u.min() - np.ceil(uv[:, 0].min())) <= 0 + (np.ceil(uv[:, 0].min()) - uv[:, 0].min() < 0.1)
            assert abs(u.max() - np.floor(uv[:, 0].max())) <= 0 + (uv[:, 0].max() - np.floor(uv[:, 0].max()) < 0.1)
            assert abs(v.min() - np.ceil(uv[:, 1].min())) <= 0 + (np.ceil(uv[:, 1].min()) - uv[:, 1].min() < 0.1)
            assert abs(v.max() - np.floor(uv[:, 1].max())) <= 0 + (uv[:, 1].max() - np.floor(uv[:, 1].max()) < 0.1)
            p.removeBody(body, physicsClientId=client)
    finally:
        p.disconnect(client)
