"""Iterative refinement of a pose against the depth points: ICP, point-to-plane.

The observed points of the object (camera frame) are matched to their nearest model points
(under the current pose), pairs much further apart than the median are dropped, and the small
rigid motion that brings the observed points onto the tangent planes of their matches (linear
least squares) updates the pose; point-to-plane converges in a few iterations where
point-to-point ICP crawls along large flat faces (a table top). ``icp(..., normals=None)`` is
point-to-point (Kabsch). This is a geometric refiner, not DenseFusion's learned one: with
metric depth it pulls a pose that is within a few centimetres and degrees onto the surface.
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
    normals: np.ndarray | None = None,
) -> np.ndarray:
    """Refined ``T_camera_part``. ``observed``: (P, 3) camera-frame points; ``model_tree``: a
    ``cKDTree`` of ``model_points`` (part frame); ``normals``: the model's normals
    (point-to-plane), or None (point-to-point)."""
    T = np.asarray(T_camera_part, dtype=float).copy()
    for _ in range(iterations):
        R, t = T[:3, :3], T[:3, 3]
        local = (observed - t) @ R  # observed points in the part frame
        dist, idx = model_tree.query(local)
        keep = dist < min(max_distance, 3.0 * float(np.median(dist)) + 1e-3)
        if keep.sum() < 6:
            break
        if normals is not None:
            T_new = T @ invert_small(
                _plane_step(local[keep], model_points[idx[keep]], normals[idx[keep]])
            )
        else:
            T_new = kabsch(model_points[idx[keep]], observed[keep])
        moved = np.linalg.norm(T_new[:3, 3] - T[:3, 3])
        T = T_new
        if moved < 1e-5:
            break
    return T


def _plane_step(
    local: np.ndarray,
    target: np.ndarray,
    normal: np.ndarray,
    local_b: np.ndarray | None = None,
    target_b: np.ndarray | None = None,
) -> np.ndarray:
    """The small motion M (4x4) minimising sum(((M @ local_i) - target_i) . normal_i)^2,
    plus sum |M @ local_b_j - target_b_j|^2 when given (point-to-point pairs), linearised
    in the rotation."""
    A = np.concatenate([np.cross(local, normal), normal], axis=1)  # (P, 6)
    b = -np.einsum("ij,ij->i", local - target, normal)
    if local_b is not None and len(local_b):
        x0, x1, x2 = local_b[:, 0], local_b[:, 1], local_b[:, 2]
        zero, one = np.zeros(len(local_b)), np.ones(len(local_b))
        # (I + [w]x) p + v = p - [p]x w + v, per axis
        rows = [
            np.stack([zero, x2, -x1, one, zero, zero], axis=1),
            np.stack([-x2, zero, x0, zero, one, zero], axis=1),
            np.stack([x1, -x0, zero, zero, zero, one], axis=1),
        ]
        A = np.concatenate([A, *rows])
        b = np.concatenate([b, *(target_b[:, k] - local_b[:, k] for k in range(3))])
    if len(A) < 6:
        return np.eye(4)
    # the normal equations (6 x 6, slightly damped): as exact as lstsq here and some 20x
    # faster on these small systems
    AtA = A.T @ A
    x = np.linalg.solve(AtA + (1e-9 * np.trace(AtA) + 1e-12) * np.eye(6), A.T @ b)
    from scipy.spatial.transform import Rotation

    M = np.eye(4)
    M[:3, :3] = Rotation.from_rotvec(x[:3]).as_matrix()
    M[:3, 3] = x[3:]
    return M


def invert_small(M: np.ndarray) -> np.ndarray:
    """Inverse of a rigid transform."""
    out = np.eye(4)
    out[:3, :3] = M[:3, :3].T
    out[:3, 3] = -M[:3, :3].T @ M[:3, 3]
    return out
