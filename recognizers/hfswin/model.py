"""Hierarchical Fusion Swin-T (paper §3.1): backbone, fusion, segmentation and action heads.

* :class:`HierarchicalFusion` after stage i > 1: each earlier stage j goes through a
  Conv k x k, stride k (k = 2^(i-j)) to stage i's size and width, and is combined with stage
  i by a sum, or by concatenation and a linear layer (``fusion`` in the config). Whether the
  fused map or the plain one goes on to the next stage is ``fusion_feeds_next``.
* :class:`SegmentationHead`: per-stage MLP to a common width, Patch Expanding (Swin-Unet's
  ``PatchExpand``: Linear -> rearrange -> LayerNorm) to 1/4, concat, a 1 x 1 projection,
  a final x4 Patch Expanding to the input size and a 1 x 1 conv to the part classes.
* :class:`SegmentationRefiner` (optional, ``refine_dim`` > 0; not in the paper): the head's
  logits, upsampled to ``refine_scale`` x the input size, with the frame at that size, through
  three small residual 3 x 3 convolutions that correct them near the parts' edges. The head's
  last Patch Expanding turns each 1/4-resolution token into a 4 x 4 block, so without it a
  part's outline is found to about 4 input pixels: a leg 4 pixels wide at 128 x 96 loses a
  third of its IoU to its edges.
* Actions: a per-frame feature (the last fused map pooled to a small grid, then a linear
  layer) feeds a single-frame classifier and, over the sequence of frame features, a
  temporal head (dilated 1-D convolutions, a window of ``temporal_window`` frames at the
  model's fps). Frame features are computed once per frame and reused by every window.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from foonkit.io.ikea_asm import ACTION_CLASSES

from .config import HFSwinConfig
from .swin import SwinTransformer, _init_weights


class HierarchicalFusion(nn.Module):
    """Fuse the outputs of stages 1..i-1 into stage i."""

    def __init__(self, dims: list[int], stage: int, mode: str) -> None:
        super().__init__()
        self.stage, self.mode = stage, mode
        out = dims[stage]
        self.convs = nn.ModuleList(
            nn.Conv2d(dims[j], out, kernel_size=2 ** (stage - j), stride=2 ** (stage - j))
            for j in range(stage)
        )
        if mode == "concat":
            self.linear = nn.Linear(out * (stage + 1), out)
        self.norm = nn.LayerNorm(out)

    def forward(self, maps: list[torch.Tensor]) -> torch.Tensor:
        """``maps``: (B, C_j, H_j, W_j) of stages 0..stage; returns (B, C_i, H_i, W_i)."""
        x = maps[self.stage]
        H, W = x.shape[-2:]
        parts = [x]
        for j, conv in enumerate(self.convs):
            k = conv.kernel_size[0]
            m = maps[j]
            pad_b, pad_r = H * k - m.shape[-2], W * k - m.shape[-1]
            if pad_b > 0 or pad_r > 0:
                m = F.pad(m, (0, max(pad_r, 0), 0, max(pad_b, 0)))
            parts.append(conv(m[..., : H * k, : W * k]))
        if self.mode == "sum":
            fused = torch.stack(parts).sum(0)
        else:
            fused = self.linear(torch.cat(parts, 1).permute(0, 2, 3, 1)).permute(0, 3, 1, 2)
        return self.norm(fused.permute(0, 2, 3, 1)).permute(0, 3, 1, 2)


class PatchExpand(nn.Module):
    """(B, C, H, W) -> (B, C_out, s*H, s*W): Linear(C -> s² C_out), rearrange, LayerNorm."""

    def __init__(self, dim: int, out: int, scale: int) -> None:
        super().__init__()
        self.scale, self.out = scale, out
        self.expand = nn.Linear(dim, scale * scale * out, bias=False)
        self.norm = nn.LayerNorm(out)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        B, _, H, W = x.shape
        s, c = self.scale, self.out
        x = self.expand(x.permute(0, 2, 3, 1))  # B, H, W, s*s*c
        x = x.view(B, H, W, s, s, c).permute(0, 1, 3, 2, 4, 5).reshape(B, H * s, W * s, c)
        return self.norm(x).permute(0, 3, 1, 2)


class SegmentationHead(nn.Module):
    def __init__(self, dims: list[int], width: int, final: int, n_classes: int) -> None:
        super().__init__()
        self.mlps = nn.ModuleList(
            nn.Sequential(nn.Linear(d, width), nn.GELU(), nn.Linear(width, width)) for d in dims
        )
        self.expands = nn.ModuleList(
            PatchExpand(width, width, 2**i) if i > 0 else nn.Identity() for i in range(len(dims))
        )
        self.fuse = nn.Conv2d(width * len(dims), width, kernel_size=1)
        self.final = PatchExpand(width, final, 4)
        self.classify = nn.Conv2d(final, n_classes, kernel_size=1)

    def forward(self, maps: list[torch.Tensor], size: tuple[int, int]) -> torch.Tensor:
        H4, W4 = maps[0].shape[-2:]
        ups = []
        for m, mlp, expand in zip(maps, self.mlps, self.expands, strict=True):
            x = mlp(m.permute(0, 2, 3, 1)).permute(0, 3, 1, 2)
            ups.append(expand(x)[..., :H4, :W4])
        x = F.gelu(self.fuse(torch.cat(ups, 1)))
        return self.classify(self.final(x))[..., : size[0], : size[1]]


class SegmentationRefiner(nn.Module):
    """Coarse logits (B, K, h, w) upsampled + the frame (B, 3, h, w) -> refined logits.

    The correction is added to the upsampled logits (zero at start: the last layer starts at
    zero), so an untrained refiner gives the head's own masks.
    """

    def __init__(self, n_classes: int, width: int) -> None:
        super().__init__()
        self.inp = nn.Conv2d(n_classes + 3, width, kernel_size=3, padding=1)
        self.convs = nn.ModuleList(
            nn.Conv2d(width, width, kernel_size=3, padding=d, dilation=d) for d in (2, 4)
        )
        self.out = nn.Conv2d(width, n_classes, kernel_size=1)
        nn.init.zeros_(self.out.weight)
        nn.init.zeros_(self.out.bias)

    def forward(self, logits: torch.Tensor, image: torch.Tensor) -> torch.Tensor:
        x = F.gelu(self.inp(torch.cat([logits, image], 1)))
        for conv in self.convs:
            x = x + F.gelu(conv(x))
        return logits + self.out(x)


class TemporalHead(nn.Module):
    """Dilated 3-tap 1-D convolutions with residuals over a sequence of frame features."""

    def __init__(self, feature: int, width: int, dilations, n_classes: int) -> None:
        super().__init__()
        self.inp = nn.Conv1d(feature, width, kernel_size=1)
        self.convs = nn.ModuleList(
            nn.Conv1d(width, width, kernel_size=3, dilation=d, padding=d) for d in dilations
        )
        self.norms = nn.ModuleList(nn.GroupNorm(1, width) for _ in dilations)
        self.out = nn.Conv1d(width, n_classes, kernel_size=1)
        self.drop = nn.Dropout(0.2)

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        """(B, T, F) -> (B, T, classes)."""
        x = self.inp(self.drop(features.transpose(1, 2)))
        for conv, norm in zip(self.convs, self.norms, strict=True):
            x = x + F.gelu(norm(conv(x)))
        return self.out(self.drop(x)).transpose(1, 2)


class HFSwin(nn.Module):
    """The whole recognizer network for one configuration."""

    def __init__(self, config: HFSwinConfig) -> None:
        super().__init__()
        self.config = c = config
        self.backbone = SwinTransformer(
            embed_dim=c.embed_dim,
            depths=c.depths,
            num_heads=c.num_heads,
            window_size=c.window_size,
            patch_size=c.patch_size,
            mlp_ratio=c.mlp_ratio,
            drop_path_rate=c.drop_path_rate,
            num_classes=c.imagenet_classes,
        )
        dims = c.stage_dims()
        self.stage_norms = nn.ModuleList(nn.LayerNorm(d) for d in dims)
        self.fusions = nn.ModuleList(
            HierarchicalFusion(dims, i, c.fusion) if c.fusion != "none" and i > 0 else nn.Identity()
            for i in range(len(dims))
        )
        self.seg_head = SegmentationHead(dims, c.seg_dim, c.seg_final_dim, len(c.seg_classes))
        self.seg_refine = (
            SegmentationRefiner(len(c.seg_classes), c.refine_dim) if c.refine_dim > 0 else None
        )
        rows, cols = c.pool_grid
        self.frame_feature = nn.Sequential(
            nn.LayerNorm(dims[-1] * rows * cols), nn.Linear(dims[-1] * rows * cols, c.feature_dim)
        )
        self.frame_head = nn.Linear(c.feature_dim, len(ACTION_CLASSES))
        self.temporal_head = (
            TemporalHead(c.feature_dim, c.temporal_dim, c.temporal_dilations, len(ACTION_CLASSES))
            if c.temporal
            else None
        )
        for module in (self.stage_norms, self.fusions, self.seg_head, self.frame_feature):
            module.apply(_init_weights)
        self.frame_head.apply(_init_weights)
        if self.temporal_head is not None:
            self.temporal_head.apply(_init_weights)

    def stage_maps(self, images: torch.Tensor) -> list[torch.Tensor]:
        """Per stage (B, C_i, H_i, W_i): normalised stage outputs, fused by HFF after stage 1."""
        bb = self.backbone
        x, H, W = bb.embed(images)
        plain, fused = [], []
        for i, layer in enumerate(bb.layers):
            x = layer.run_blocks(x, H, W)
            m = self.stage_norms[i](x).view(x.shape[0], H, W, -1).permute(0, 3, 1, 2)
            plain.append(m)
            f = self.fusions[i](plain) if isinstance(self.fusions[i], HierarchicalFusion) else m
            fused.append(f)
            if layer.downsample is not None:
                if self.config.fusion_feeds_next and f is not m:
                    x = f.permute(0, 2, 3, 1).reshape(x.shape[0], H * W, -1)
                x, H, W = layer.downsample(x, H, W)
        return fused

    def forward(self, images: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """images (B, 3, H, W) in [0, 1] -> (seg logits (B, K, H, W), frame features (B, F),
        single-frame action logits (B, A))."""
        maps = self.stage_maps(normalise(images))
        seg = self.seg_head(maps, images.shape[-2:])
        feat = self.features_from(maps[-1])
        return seg, feat, self.frame_head(feat)

    def segment(self, maps: list[torch.Tensor], size, fine: torch.Tensor | None = None):
        """Part-class logits: the head's at the input ``size`` (h, w); with a refiner and
        ``fine`` (B, 3, h', w') in [0, 1], the frame at :attr:`HFSwinConfig.refine_size`,
        refined at that size."""
        seg = self.seg_head(maps, size)
        if self.seg_refine is None or fine is None:
            return seg
        up = F.interpolate(seg, size=fine.shape[-2:], mode="bilinear", align_corners=False)
        return self.seg_refine(up, normalise(fine))

    def features_from(self, last: torch.Tensor) -> torch.Tensor:
        pooled = F.adaptive_avg_pool2d(last, self.config.pool_grid).flatten(1)
        return F.gelu(self.frame_feature(pooled))

    def temporal_logits(self, features: torch.Tensor) -> torch.Tensor:
        """(B, T, F) frame features at the model's fps -> (B, T, A) action logits."""
        if self.temporal_head is None:
            return self.frame_head(features)
        return self.temporal_head(features)


MEAN = (0.485, 0.456, 0.406)
STD = (0.229, 0.224, 0.225)


def normalise(images: torch.Tensor) -> torch.Tensor:
    """ImageNet mean/std normalisation (what a pretrained Swin-T expects)."""
    mean = images.new_tensor(MEAN).view(1, 3, 1, 1)
    std = images.new_tensor(STD).view(1, 3, 1, 1)
    return (images - mean) / std
