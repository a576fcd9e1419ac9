"""Network inputs of one object in one frame, and batching them.

:func:`make_sample` crops the object's box (square, a margin around the mask) out of the RGB
image, resamples it to ``crop`` x ``crop`` with the mask as a fourth channel, back-projects
the mask's depth pixels to camera-frame points and keeps up to ``4 * points`` of them with
their cell on the pixel-embedding grid, and back-projects that grid too (the 3-D position of
each cell, for the neighbour search). :func:`collate` stacks samples, draws ``points`` points
per sample and computes the fusion's neighbour indices (K nearest pixels of each point, K
nearest points of each pixel, in 3-D).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from .config import PoseConfig

#: Fewest depth pixels an object needs for a pose.
MIN_PIXELS = 24
#: Where a grid cell without depth is put, so that it is nobody's neighbour (metres).
FAR = 1.0e3


@dataclass
class Sample:
    image: np.ndarray  #: (4, S, S) uint8: RGB and the mask (255 inside)
    cloud: np.ndarray  #: (P, 3) float32 camera-frame points of the mask
    cells: np.ndarray  #: (P,) int64 cell of each point on the R x R grid
    grid: np.ndarray  #: (R*R, 3) float32 camera-frame position of each grid cell
    box: tuple[int, int, int]  #: (x0, y0, side) of the crop in the image
    pixels: int  #: depth pixels in the mask
    obj: int = 0  #: object model index
    R_true: np.ndarray | None = None  #: (3, 3) true rotation (training, evaluation)
    t_true: np.ndarray | None = None  #: (3,) true translation


def crop_box(mask: np.ndarray, margin: float = 0.1) -> tuple[int, int, int]:
    """(x0, y0, side): a square around the mask with ``margin`` of its size on each side."""
    ys, xs = np.nonzero(mask)
    x_lo, x_hi, y_lo, y_hi = xs.min(), xs.max() + 1, ys.min(), ys.max() + 1
    side = int(np.ceil(max(x_hi - x_lo, y_hi - y_lo) * (1 + 2 * margin))) + 2
    cx, cy = (x_lo + x_hi) / 2, (y_lo + y_hi) / 2
    return int(round(cx - side / 2)), int(round(cy - side / 2)), side


def make_sample(
    rgb: np.ndarray,
    depth: np.ndarray,
    mask: np.ndarray,
    K: np.ndarray,
    config: PoseConfig,
    rng: np.random.Generator,
) -> Sample | None:
    """The inputs of the object under ``mask`` (bool, H x W); None when it has fewer than
    :data:`MIN_PIXELS` pixels with depth."""
    valid = mask & (depth > 0)
    count = int(valid.sum())
    if count < MIN_PIXELS:
        return None
    H, W = depth.shape
    x0, y0, side = crop_box(mask)
    S, R = config.crop, config.feature_grid
    # the crop, by nearest-neighbour resampling (pixels outside the image are black)
    u = np.floor(x0 + (np.arange(S) + 0.5) * side / S).astype(np.int64)
    v = np.floor(y0 + (np.arange(S) + 0.5) * side / S).astype(np.int64)
    inside = (v[:, None] >= 0) & (v[:, None] < H) & (u[None, :] >= 0) & (u[None, :] < W)
    uu, vv = np.clip(u, 0, W - 1), np.clip(v, 0, H - 1)
    image = np.zeros((4, S, S), dtype=np.uint8)
    image[:3] = np.where(inside[None], rgb[vv[:, None], uu[None, :]].transpose(2, 0, 1), 0)
    image[3] = np.where(inside & mask[vv[:, None], uu[None, :]], 255, 0)
    # the mask's points
    ys, xs = np.nonzero(valid)
    keep = min(count, 4 * config.points)
    pick = rng.permutation(count)[:keep]
    ys, xs = ys[pick], xs[pick]
    cloud = backproject(xs, ys, depth[ys, xs], K)
    col = np.clip(((xs - x0 + 0.5) * R / side).astype(np.int64), 0, R - 1)
    row = np.clip(((ys - y0 + 0.5) * R / side).astype(np.int64), 0, R - 1)
    # the grid's points: the depth at each cell centre
    gu = np.floor(x0 + (np.arange(R) + 0.5) * side / R).astype(np.int64)
    gv = np.floor(y0 + (np.arange(R) + 0.5) * side / R).astype(np.int64)
    gin = (gv[:, None] >= 0) & (gv[:, None] < H) & (gu[None, :] >= 0) & (gu[None, :] < W)
    gx, gy = np.meshgrid(np.clip(gu, 0, W - 1), np.clip(gv, 0, H - 1))
    gz = np.where(gin, depth[gy, gx], 0.0)
    grid = backproject(gx.ravel(), gy.ravel(), gz.ravel(), K)
    grid[gz.ravel() <= 0] = FAR
    return Sample(
        image=image,
        cloud=cloud.astype(np.float32),
        cells=(row * R + col).astype(np.int64),
        grid=grid.astype(np.float32),
        box=(x0, y0, side),
        pixels=count,
    )


def backproject(xs, ys, z, K) -> np.ndarray:
    """Camera-frame points (OpenCV axes) of pixels (xs, ys) at depth z (metres)."""
    z = np.asarray(z, dtype=np.float64)
    x = (np.asarray(xs, dtype=np.float64) - K[0, 2]) * z / K[0, 0]
    y = (np.asarray(ys, dtype=np.float64) - K[1, 2]) * z / K[1, 1]
    return np.stack([x, y, z], axis=-1)


def collate(
    samples: list[Sample],
    config: PoseConfig,
    rng: np.random.Generator,
    device: str | torch.device = "cpu",
) -> dict[str, torch.Tensor]:
    """Stack samples into the network's batch, drawing ``config.points`` points of each
    (with repetition when it has fewer) and computing the fusion's neighbour indices."""
    N, K = config.points, config.neighbours
    clouds, cells = [], []
    for s in samples:
        P = len(s.cloud)
        idx = rng.choice(P, size=N, replace=P < N)
        clouds.append(s.cloud[idx])
        cells.append(s.cells[idx])
    cloud = torch.from_numpy(np.stack(clouds)).to(device)
    grid = torch.from_numpy(np.stack([s.grid for s in samples])).to(device)
    centroid = cloud.mean(dim=1)
    batch = {
        "image": torch.from_numpy(np.stack([s.image for s in samples])).to(device).float() / 255.0,
        "points": cloud - centroid.unsqueeze(1),
        "centroid": centroid,
        "choose": torch.from_numpy(np.stack(cells)).to(device),
        "object": torch.tensor([s.obj for s in samples], dtype=torch.long, device=device),
    }
    if config.fusion == "bidirectional":
        d = torch.cdist(cloud, grid)  # (B, N, R*R)
        batch["knn_pixels"] = d.topk(K, dim=2, largest=False).indices
        batch["knn_points"] = d.topk(min(K, N), dim=1, largest=False).indices.transpose(1, 2)
    if all(s.R_true is not None for s in samples):
        batch["R_true"] = torch.from_numpy(np.stack([s.R_true for s in samples])).float()
        batch["t_true"] = torch.from_numpy(np.stack([s.t_true for s in samples])).float()
        batch["R_true"], batch["t_true"] = batch["R_true"].to(device), batch["t_true"].to(device)
    return batch
