"""The point-matching loss of DenseFusion with confidence weighting.

For each point i the predicted pose moves the object's model points; ``dis_i`` is how far
they land from the model points under the true pose:

- ``add``: the mean distance between corresponding points (ADD);
- ``adds``: the mean distance to the nearest true point (ADD-S, DenseFusion's choice for
  symmetric objects);
- ``symmetry``: ADD under the best of the part's symmetries (the rotations that map its mesh
  onto itself, :mod:`foonkit.recognizers.pose.objects`); ADD when it has none. A square leg
  is symmetric about its axis but not end for end (the screw): ADD-S barely sees a leg turned
  end for end (only the screw's points move), this loss does.

``loss = mean_i(dis_i * c_i - w * log c_i)``: confident points pay for their error, and the
log term keeps the network from setting every confidence to zero.
"""

from __future__ import annotations

import torch

from .network import quaternion_to_matrix


def M_count(model_points: torch.Tensor) -> int:
    return model_points.shape[1]


def point_distances(
    out: dict[str, torch.Tensor],
    model_points: torch.Tensor,
    R_true: torch.Tensor,
    t_true: torch.Tensor,
    symmetries: torch.Tensor,
    mode: str,
) -> torch.Tensor:
    """(B, N) distance per predicted pose. ``model_points`` (B, M, 3) in the object frame,
    ``R_true`` (B, 3, 3), ``t_true`` (B, 3), ``symmetries`` (B, G, 4, 4) (identity first,
    padded with identities)."""
    R = quaternion_to_matrix(out["quaternion"])  # (B, N, 3, 3)
    pred = torch.einsum("bnij,bmj->bnmi", R, model_points) + out["translation"].unsqueeze(2)
    true = torch.einsum("bij,bmj->bmi", R_true, model_points) + t_true.unsqueeze(1)  # (B, M, 3)
    if mode == "add":
        return (pred - true.unsqueeze(1)).norm(dim=-1).mean(-1)
    if mode == "adds":
        B, N, M, _ = pred.shape
        d = torch.cdist(
            pred.reshape(B, N * M, 3), true, compute_mode="donot_use_mm_for_euclid_dist"
        )  # (B, N*M, M)
        return d.min(dim=-1).values.reshape(B, N, M).mean(-1)
    if mode == "symmetry":
        # pick the symmetry g per point by the mean squared distance, in closed form from the
        # model points' first and second moments (no (B, N, G, M) tensor), then take the mean
        # distance under that g
        with torch.no_grad():
            mu = model_points.mean(1)  # (B, 3)
            second = torch.einsum("bmi,bmj->bij", model_points, model_points) / M_count(
                model_points
            )
            R_tg = torch.einsum("bij,bgjk->bgik", R_true, symmetries[:, :, :3, :3])  # (B,G,3,3)
            t_tg = torch.einsum("bij,bgj->bgi", R_true, symmetries[:, :, :3, 3]) + t_true[:, None]
            A = R.detach().unsqueeze(2) - R_tg.unsqueeze(1)  # (B, N, G, 3, 3)
            b = out["translation"].detach().unsqueeze(2) - t_tg.unsqueeze(1)  # (B, N, G, 3)
            msq = (
                torch.einsum("bngij,bjk,bngik->bng", A, second, A)
                + 2 * torch.einsum("bngi,bngij,bj->bng", b, A, mu)
                + (b * b).sum(-1)
            )
            g = msq.argmin(dim=-1)  # (B, N)
        rows = torch.arange(g.shape[0], device=g.device)[:, None]
        R_sel = R_tg[rows, g]  # (B, N, 3, 3)
        t_sel = t_tg[rows, g]  # (B, N, 3)
        true_g = torch.einsum("bnij,bmj->bnmi", R_sel, model_points) + t_sel.unsqueeze(2)
        return (pred - true_g).norm(dim=-1).mean(-1)
    raise ValueError(f"unknown loss {mode!r}; expected add, adds or symmetry")


def pose_loss(
    out: dict[str, torch.Tensor],
    model_points: torch.Tensor,
    R_true: torch.Tensor,
    t_true: torch.Tensor,
    symmetries: torch.Tensor,
    mode: str = "symmetry",
    w: float = 0.015,
) -> tuple[torch.Tensor, torch.Tensor]:
    """The confidence-weighted loss (scalar) and the distance of the most confident pose per
    sample (B,), for monitoring."""
    dis = point_distances(out, model_points, R_true, t_true, symmetries, mode)
    conf = out["confidence"].clamp(1e-6, 1.0)
    loss = (dis * conf - w * torch.log(conf)).mean()
    best = conf.argmax(dim=1)
    rows = torch.arange(dis.shape[0], device=dis.device)
    return loss, dis[rows, best].detach()
