"""The pose network (paper section 3.2, Figure 5) and its DenseFusion ablation.

- Pixel embedding: a CNN encoder-decoder on the object's RGB crop (plus its mask as a fourth
  channel), one ``pixel_dim`` feature per cell of a ``crop/2`` grid.
- Geometry embedding: PointNet++ MSG on the object's points (``pointnet2``), or DenseFusion's
  per-point MLP (``pointnet``).
- Fusion (``bidirectional``): pixel-to-point, each point max-pools the features of its K
  nearest pixels (3-D distance of the back-projected pixel grid), a shared MLP, joined with
  the point's feature (Eq. 1-2); point-to-pixel, each pixel max-pools its K nearest points
  (Eq. 3-4). Each point then carries its fused point feature and the fused pixel feature of
  its own pixel. ``dense`` (DenseFusion): the point feature joined with its own pixel's.
- A global feature (shared MLP, average pool) joined with every point; per point a
  quaternion, a translation offset and a confidence, one head output per object model.

The neighbour indices are computed outside the network (:func:`neighbour_indices`, called
by the data loader), so the network is a plain function of its tensors.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from .config import PoseConfig
from .pointnet2 import PointNet2MSG, PointNetGeometry, mlp1d


def _block(cin: int, cout: int, stride: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(cin, cout, 3, stride=stride, padding=1),
        nn.GroupNorm(4 if cout % 4 == 0 else 1, cout),
        nn.ReLU(inplace=True),
        nn.Conv2d(cout, cout, 3, padding=1),
        nn.GroupNorm(4 if cout % 4 == 0 else 1, cout),
        nn.ReLU(inplace=True),
    )


class PixelEncoderDecoder(nn.Module):
    """U-Net-like: ``len(widths)`` scales down (the first at full crop resolution), back up
    with skip connections to half the crop, then a 1x1 convolution to ``out_dim``."""

    def __init__(self, widths: tuple[int, ...], out_dim: int, in_dim: int = 4) -> None:
        super().__init__()
        self.down = nn.ModuleList()
        cin = in_dim
        for i, w in enumerate(widths):
            self.down.append(_block(cin, w, 1 if i == 0 else 2))
            cin = w
        self.up = nn.ModuleList()
        for i in range(len(widths) - 1, 1, -1):  # up to the scale of widths[1] (crop / 2)
            self.up.append(_block(cin + widths[i - 1], widths[i - 1], 1))
            cin = widths[i - 1]
        self.out = nn.Conv2d(cin, out_dim, 1)

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        skips = []
        x = image
        for block in self.down:
            x = block(x)
            skips.append(x)
        for k, block in enumerate(self.up):
            skip = skips[len(skips) - 2 - k]
            x = F.interpolate(x, size=skip.shape[-2:], mode="bilinear", align_corners=False)
            x = block(torch.cat([x, skip], dim=1))
        return self.out(x)


def _pool_neighbours(values: torch.Tensor, index: torch.Tensor) -> torch.Tensor:
    """``values`` (B, C, M) max-pooled over ``index`` (B, Q, K) into M -> (B, C, Q)."""
    B, C, _ = values.shape
    Q, K = index.shape[1:]
    flat = index.reshape(B, 1, Q * K).expand(-1, C, -1)
    return torch.gather(values, 2, flat).reshape(B, C, Q, K).max(dim=-1).values


class PoseNet(nn.Module):
    """Per-point 6-DoF poses and confidences of one object per sample.

    ``forward(batch)`` takes the tensors of :func:`foonkit.recognizers.pose.samples.collate`
    and returns ``quaternion`` (B, N, 4, ``[x, y, z, w]``, unit), ``translation`` (B, N, 3,
    camera frame, metres) and ``confidence`` (B, N) in (0, 1).
    """

    def __init__(self, config: PoseConfig, n_objects: int) -> None:
        super().__init__()
        self.config, self.n_objects = config, n_objects
        c = config
        self.pixels = PixelEncoderDecoder(c.pixel_widths, c.pixel_dim)
        if c.geometry == "pointnet2":
            self.geometry = PointNet2MSG(c.set_abstractions, c.propagation, c.geometry_dim)
        elif c.geometry == "pointnet":
            self.geometry = PointNetGeometry(c.geometry_dim)
        else:
            raise ValueError(f"unknown geometry embedding {c.geometry!r}")
        if c.fusion == "bidirectional":
            self.pixel_to_point = mlp1d((c.fused_dim,), c.pixel_dim)
            self.fuse_point = mlp1d((c.fused_dim,), c.geometry_dim + c.fused_dim)
            self.point_to_pixel = mlp1d((c.fused_dim,), c.geometry_dim)
            self.fuse_pixel = mlp1d((c.fused_dim,), c.pixel_dim + c.fused_dim)
            per_point = 2 * c.fused_dim
        elif c.fusion == "dense":
            per_point = c.geometry_dim + c.pixel_dim
        else:
            raise ValueError(f"unknown fusion {c.fusion!r}")
        self.global_mlp = mlp1d((c.global_dim, c.global_dim), per_point)
        heads_in = per_point + c.global_dim
        self.rotation = nn.Sequential(
            mlp1d(c.head, heads_in), nn.Conv1d(c.head[-1], 4 * n_objects, 1)
        )
        self.translation = nn.Sequential(
            mlp1d(c.head, heads_in), nn.Conv1d(c.head[-1], 3 * n_objects, 1)
        )
        self.confidence = nn.Sequential(
            mlp1d(c.head, heads_in), nn.Conv1d(c.head[-1], n_objects, 1)
        )
        with torch.no_grad():  # start near the identity rotation and no offset
            self.rotation[-1].bias.zero_()
            self.rotation[-1].bias.view(n_objects, 4)[:, 3] = 1.0
            self.translation[-1].weight.mul_(0.1)
            self.translation[-1].bias.zero_()

    def forward(self, batch: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        points = batch["points"]  # (B, N, 3), centred
        B, N, _ = points.shape
        pix = self.pixels(batch["image"]).flatten(2)  # (B, Cp, R*R)
        geo = self.geometry(points)  # (B, Cg, N)
        choose = batch["choose"].unsqueeze(1)  # (B, 1, N)
        if self.config.fusion == "bidirectional":
            pi2p = self.pixel_to_point(_pool_neighbours(pix, batch["knn_pixels"]))
            fused_point = self.fuse_point(torch.cat([geo, pi2p], dim=1))
            p2pi = self.point_to_pixel(_pool_neighbours(geo, batch["knn_points"]))
            fused_pixel = self.fuse_pixel(torch.cat([pix, p2pi], dim=1))
            own_pixel = torch.gather(fused_pixel, 2, choose.expand(-1, fused_pixel.shape[1], -1))
            feat = torch.cat([fused_point, own_pixel], dim=1)
        else:
            own_pixel = torch.gather(pix, 2, choose.expand(-1, pix.shape[1], -1))
            feat = torch.cat([geo, own_pixel], dim=1)
        glob = self.global_mlp(feat).mean(dim=2, keepdim=True).expand(-1, -1, N)
        feat = torch.cat([feat, glob], dim=1)
        obj = batch["object"]
        rows = torch.arange(B, device=points.device)
        q = self.rotation(feat).view(B, self.n_objects, 4, N)[rows, obj].transpose(1, 2)
        t = self.translation(feat).view(B, self.n_objects, 3, N)[rows, obj].transpose(1, 2)
        c = self.confidence(feat).view(B, self.n_objects, N)[rows, obj]
        q = q / q.norm(dim=-1, keepdim=True).clamp_min(1e-8)
        translation = points + batch["centroid"].unsqueeze(1) + t
        return {"quaternion": q, "translation": translation, "confidence": torch.sigmoid(c)}


def quaternion_to_matrix(q: torch.Tensor) -> torch.Tensor:
    """(..., 4) unit quaternions ``[x, y, z, w]`` -> (..., 3, 3) rotation matrices."""
    x, y, z, w = q.unbind(-1)
    rows = [
        1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w),
        2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
        2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y),
    ]  # fmt: skip
    return torch.stack(rows, dim=-1).reshape(*q.shape[:-1], 3, 3)


def best_pose(out: dict[str, torch.Tensor]) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """The most confident point's pose per sample: (B, 4) quaternion, (B, 3), (B,) confidence."""
    conf = out["confidence"]
    best = conf.argmax(dim=1)
    rows = torch.arange(conf.shape[0], device=conf.device)
    return out["quaternion"][rows, best], out["translation"][rows, best], conf[rows, best]
