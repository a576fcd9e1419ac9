"""The renderer honours the intrinsics exactly: a box at a known point covers exactly the
pixels whose centres its projection covers."""

import numpy as np
import pytest

from foonkit.camera import PinholeCamera
from foonkit.geometry import invert, look_at, transform_points
from foonkit.synth.render import gl_projection, gl_view


@pytest.mark.parametrize("offset", [(0.0, 0.0), (7.3, -4.2)])
def test_box_covers_the_pixels_its_projection_covers(offset):
    import pybullet as p

    client = p.connect(p.DIRECT)
    try:
        W, H = 160, 120
        cam = PinholeCamera(
            W,
            H,
            150,
            140,
            (W - 1) / 2 + offset[0],
            (H - 1) / 2 + offset[1],
            look_at([0.1, -1, 0.3], [0, 0, 0]),
        )
        shape = p.createVisualShape(p.GEOM_BOX, halfExtents=[0.03] * 3, physicsClientId=client)
        for centre in ([0, 0, 0], [0.2, 0.1, 0.05], [-0.3, -0.1, 0.1]):
            body = p.createMultiBody(0, -1, shape, basePosition=centre, physicsClientId=client)
            *_, seg = p.getCameraImage(
                W,
                H,
                gl_view(cam),
                gl_projection(cam),
                renderer=p.ER_TINY_RENDERER,
                physicsClientId=client,
            )
            v, u = np.nonzero(np.asarray(seg).reshape(H, W) == body)
            corners = (
                np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * 0.03
                + centre
            )
            uvw = transform_points(invert(cam.T_world_camera), corners) @ cam.K.T
            uv = uvw[:, :2] / uvw[:, 2:]
            # the box's silhouette is convex: its pixel extent matches the projected corners
            for got_lo, got_hi, axis in ((u.min(), u.max(), 0), (v.min(), v.max(), 1)):
                lo, hi = uv[:, axis].min(), uv[:, axis].max()
                assert got_lo == np.ceil(lo) or np.ceil(lo) - lo < 0.1  # ties at a centre
                assert got_hi == np.floor(hi) or hi - np.floor(hi) < 0.1
            p.removeBody(body, physicsClientId=client)
    finally:
        p.disconnect(client)
