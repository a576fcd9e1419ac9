"""Iterative refinement of a pose against the depth points: point-to-point ICP.

The observed points of the object (camera frame) are matched to their nearest model points
(under the current pose), pairs much further apart than the median are dropped, and the
rigid transform that best maps the matched model points onto the observed ones (Kabsch) is
the next pose. This is a geometric refiner, not DenseFusion's learned one: with metric depth
it pulls a pose that is within a few centimetres and degrees onto the surface.
"""

from __future__ import annotations

import numpy as np


def kabsch(source: np.ndarray, target: np.ndarray) -> np.ndarray:
    """4x4 ``T`` minimising ``sum |T @ source_i - target_i|^2`` (both (N, 3))."""
    cs, ct = source.mean(0), target.mean(0)
    H = (source - cs).T @ (target - ct)
    U, _, Vt = np.linalg.svd(H)
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T))])
    R = Vt.T @ D @ U.T
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, ct - R @ cs
    return T


def icp(
    T_camera_part: np.ndarray,
    observed: np.ndarray,
    model_tree,
    model_points: np.ndarray,
    iterations: int = 10,
    max_distance: float = 0.05,
) -> np.ndarray:
    """Refined ``T_camera_part``. ``observed``: (P, 3) camera-frame points; ``model_tree``: a
    ``cKDTree`` of ``model_points`` (part frame)."""
    T = np.asarray(T_camera_part, dtype=float).copy()
    for _ in range(iterations):
        R, t = T[:3, :3], T[:3, 3]
        local = (observed - t) @ R  # observed points in the part frame
        dist, idx = model_tree.query(local)
        keep = dist < min(max_distance, 3.0 * float(np.median(dist)) + 1e-3)
        if keep.sum() < 6:
            break
        T_new = kabsch(model_points[idx[keep]], observed[keep])
        moved = np.linalg.norm(T_new[:3, 3] - T[:3, 3])
        T = T_new
        if moved < 1e-5:
            break
    return T
