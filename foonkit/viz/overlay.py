"""Drawing what was recognised on a frame: part masks tinted by class, part poses as axes and
labels, for the report's pictures."""

from __future__ import annotations

import numpy as np

from ..camera import PinholeCamera
from ..geometry import transform_points

#: mask tint per part class id (IKEA ASM ids; 0 = nothing)
TINTS = {
    1: (220, 120, 40),
    2: (60, 140, 220),
    3: (120, 200, 90),
    4: (200, 80, 160),
    5: (240, 200, 60),
    6: (100, 100, 220),
    7: (160, 160, 160),
}
AXIS_COLOURS = ((230, 40, 40), (40, 200, 40), (40, 90, 230))


def tint_masks(rgb: np.ndarray, class_mask: np.ndarray, alpha: float = 0.45) -> np.ndarray:
    """``rgb`` with each part class's pixels blended towards its tint."""
    out = rgb.astype(np.float32).copy()
    for cls, colour in TINTS.items():
        where = class_mask == cls
        if where.any():
            out[where] = (1 - alpha) * out[where] + alpha * np.asarray(colour, np.float32)
    return out.clip(0, 255).astype(np.uint8)


def draw_axes(
    rgb: np.ndarray,
    camera: PinholeCamera,
    poses: list[tuple[str, np.ndarray]],
    length: float = 0.05,
) -> np.ndarray:
    """``rgb`` with each ``(label, T_camera_part)`` drawn as x/y/z axes and its label."""
    from PIL import Image, ImageDraw

    image = Image.fromarray(np.ascontiguousarray(rgb, dtype=np.uint8))
    pen = ImageDraw.Draw(image)
    for label, T_camera_part in poses:
        points = transform_points(T_camera_part, np.vstack([np.zeros(3), np.eye(3) * length]))
        uv, z = camera.project(points)
        if not np.all(z > 0):
            continue
        origin = tuple(uv[0])
        for k, colour in enumerate(AXIS_COLOURS):
            pen.line([origin, tuple(uv[k + 1])], fill=colour, width=2)
        pen.text((origin[0] + 3, origin[1] + 2), label, fill=(255, 255, 255))
    return np.asarray(image)
