"""PointNet++ with multi-scale grouping (Qi et al. 2017), in plain PyTorch.

Farthest point sampling picks centroids, a ball query at each of three radii gathers their
neighbours, a shared MLP and a max over the neighbours give one feature per scale, and the
scales are concatenated (``SetAbstractionMSG``). Feature propagation interpolates the
features of a coarser level back to the points of a finer one (inverse-distance weights over
the 3 nearest) and mixes them with the finer level's own features, down to every input point.

Shapes: ``xyz`` (B, N, 3), features (B, C, N). Index tensors are ``long``.
"""

from __future__ import annotations

import torch
from torch import nn

from .config import SetAbstraction


def farthest_point_sample(xyz: torch.Tensor, count: int) -> torch.Tensor:
    """(B, count) indices of ``count`` points picked by farthest point sampling, starting from
    point 0 (deterministic): each next point is the one farthest from those picked."""
    B, N, _ = xyz.shape
    picked = torch.zeros(B, count, dtype=torch.long, device=xyz.device)
    nearest = torch.full((B, N), float("inf"), device=xyz.device, dtype=xyz.dtype)
    current = torch.zeros(B, dtype=torch.long, device=xyz.device)
    rows = torch.arange(B, device=xyz.device)
    for i in range(count):
        picked[:, i] = current
        centre = xyz[rows, current].unsqueeze(1)  # (B, 1, 3)
        nearest = torch.minimum(nearest, ((xyz - centre) ** 2).sum(-1))
        current = torch.argmax(nearest, dim=1)
    return picked


def ball_query(radius: float, count: int, xyz: torch.Tensor, centres: torch.Tensor) -> torch.Tensor:
    """(B, S, count) indices of points of ``xyz`` within ``radius`` of each centre: the first
    ``count`` in index order, padded with the first one found (a centre taken from ``xyz``
    always finds itself)."""
    B, N, _ = xyz.shape
    S = centres.shape[1]
    d2 = torch.cdist(centres, xyz) ** 2  # (B, S, N)
    index = torch.arange(N, device=xyz.device).expand(B, S, N).clone()
    index[d2 > radius**2] = N
    index = index.sort(dim=-1).values[:, :, :count]
    first = index[:, :, :1].expand(-1, -1, index.shape[-1])
    index = torch.where(index == N, first, index)
    # a centre with no neighbour at all (not one of the points): take its nearest point
    empty = index == N
    if empty.any():
        nearest = d2.argmin(-1, keepdim=True).expand(-1, -1, index.shape[-1])
        index = torch.where(empty, nearest, index)
    return index


def gather(values: torch.Tensor, index: torch.Tensor) -> torch.Tensor:
    """``values`` (B, N, C) at ``index`` (B, ...) -> (B, ..., C)."""
    B = values.shape[0]
    flat = index.reshape(B, -1)
    out = torch.gather(values, 1, flat.unsqueeze(-1).expand(-1, -1, values.shape[-1]))
    return out.reshape(*index.shape, values.shape[-1])


def mlp2d(widths: tuple[int, ...], in_dim: int) -> nn.Sequential:
    layers: list[nn.Module] = []
    for w in widths:
        layers += [nn.Conv2d(in_dim, w, 1), nn.ReLU(inplace=True)]
        in_dim = w
    return nn.Sequential(*layers)


def mlp1d(widths: tuple[int, ...], in_dim: int, last_relu: bool = True) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i, w in enumerate(widths):
        layers.append(nn.Conv1d(in_dim, w, 1))
        if last_relu or i < len(widths) - 1:
            layers.append(nn.ReLU(inplace=True))
        in_dim = w
    return nn.Sequential(*layers)


class SetAbstractionMSG(nn.Module):
    """Centroids by FPS; per radius a ball query, a shared MLP on (relative xyz, features)
    and a max over the neighbours; the scales concatenated."""

    def __init__(self, spec: SetAbstraction, in_dim: int) -> None:
        super().__init__()
        self.spec = spec
        self.branches = nn.ModuleList(mlp2d(m, in_dim + 3) for m in spec.mlps)
        self.out_dim = sum(m[-1] for m in spec.mlps)

    def forward(
        self, xyz: torch.Tensor, features: torch.Tensor | None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        centres_idx = farthest_point_sample(xyz, self.spec.centroids)
        centres = gather(xyz, centres_idx)  # (B, S, 3)
        feats = None if features is None else features.transpose(1, 2)  # (B, N, C)
        outs = []
        for radius, count, branch in zip(
            self.spec.radii, self.spec.neighbours, self.branches, strict=True
        ):
            idx = ball_query(radius, count, xyz, centres)  # (B, S, k)
            grouped = gather(xyz, idx) - centres.unsqueeze(2)  # (B, S, k, 3)
            if feats is not None:
                grouped = torch.cat([grouped, gather(feats, idx)], dim=-1)
            x = branch(grouped.permute(0, 3, 2, 1))  # (B, C, k, S)
            outs.append(x.max(dim=2).values)  # (B, C, S)
        return centres, torch.cat(outs, dim=1)


class FeaturePropagation(nn.Module):
    """Coarse features interpolated onto finer points (3 nearest, inverse distance), joined
    with the finer points' own features, then a shared MLP."""

    def __init__(self, in_dim: int, widths: tuple[int, ...]) -> None:
        super().__init__()
        self.mlp = mlp1d(widths, in_dim)

    def forward(
        self,
        fine_xyz: torch.Tensor,
        coarse_xyz: torch.Tensor,
        fine_feats: torch.Tensor | None,
        coarse_feats: torch.Tensor,
    ) -> torch.Tensor:
        d = torch.cdist(fine_xyz, coarse_xyz)  # (B, N, S)
        k = min(3, coarse_xyz.shape[1])
        dist, idx = d.topk(k, dim=-1, largest=False)
        weight = 1.0 / (dist + 1e-8)
        weight = weight / weight.sum(-1, keepdim=True)
        values = gather(coarse_feats.transpose(1, 2), idx)  # (B, N, k, C)
        interpolated = (values * weight.unsqueeze(-1)).sum(2).transpose(1, 2)  # (B, C, N)
        if fine_feats is not None:
            interpolated = torch.cat([interpolated, fine_feats], dim=1)
        return self.mlp(interpolated)


class PointNet2MSG(nn.Module):
    """Per-point geometry embedding: set-abstraction levels down, feature propagation back up
    to every input point. ``forward(xyz (B, N, 3)) -> (B, out_dim, N)``."""

    def __init__(
        self, levels: tuple[SetAbstraction, ...], propagation: tuple[int, ...], out_dim: int
    ) -> None:
        super().__init__()
        self.levels = nn.ModuleList()
        dims = [0]
        for spec in levels:
            sa = SetAbstractionMSG(spec, dims[-1])
            self.levels.append(sa)
            dims.append(sa.out_dim)
        self.propagations = nn.ModuleList()
        coarse = dims[-1]
        widths = list(propagation[: len(levels) - 1]) + [out_dim]
        for level in range(len(levels) - 1, -1, -1):
            fine = dims[level] if level > 0 else 3  # the input level carries its own xyz
            w = widths[len(levels) - 1 - level]
            self.propagations.append(FeaturePropagation(coarse + fine, (w, w)))
            coarse = w
        self.out_dim = out_dim

    def forward(self, xyz: torch.Tensor) -> torch.Tensor:
        xyzs, feats = [xyz], [None]
        for sa in self.levels:
            c, f = sa(xyzs[-1], feats[-1])
            xyzs.append(c)
            feats.append(f)
        x = feats[-1]
        for step, fp in enumerate(self.propagations):
            level = len(self.levels) - 1 - step
            fine = feats[level] if level > 0 else xyz.transpose(1, 2)
            x = fp(xyzs[level], xyzs[level + 1], fine, x)
        return x


class PointNetGeometry(nn.Module):
    """DenseFusion's geometry embedding: a shared per-point MLP on xyz, no neighbourhoods."""

    def __init__(self, out_dim: int) -> None:
        super().__init__()
        self.mlp = mlp1d((out_dim, out_dim), 3)
        self.out_dim = out_dim

    def forward(self, xyz: torch.Tensor) -> torch.Tensor:
        return self.mlp(xyz.transpose(1, 2))
