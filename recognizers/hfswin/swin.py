"""Swin Transformer (Liu et al. 2021) in plain PyTorch, with Microsoft's parameter names.

The modules and attribute names follow ``microsoft/Swin-Transformer``
(``models/swin_transformer.py``): ``patch_embed.proj``, ``layers.{i}.blocks.{j}.attn.qkv``,
``attn.relative_position_bias_table``, ``layers.{i}.downsample.reduction``, ``norm``,
``head``; so a pretrained ``swin_tiny_patch4_window7_224.pth`` state dict loads into
:class:`SwinTransformer` with ``strict=True`` through :func:`load_microsoft_state_dict`
(which drops only the ``attn_mask`` buffers: they depend on the input size and are rebuilt
for every size here).

Unlike the classification code, any input size works: the image is padded to a multiple of
the patch size, every block pads its token map to a multiple of the window (the padded keys
are masked out of attention) and patch merging pads odd maps to even, as Swin's detection and
segmentation backbones do. Shifted windows (by ``window // 2`` on odd blocks) use the
attention mask of the original code (-100 between tokens that the cyclic shift brought
together), built once per map size and cached.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

MASK_VALUE = -100.0


class DropPath(nn.Module):
    """Stochastic depth: drop the residual branch per sample with probability ``p``."""

    def __init__(self, p: float = 0.0) -> None:
        super().__init__()
        self.p = p

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if self.p == 0.0 or not self.training:
            return x
        keep = 1.0 - self.p
        shape = (x.shape[0],) + (1,) * (x.ndim - 1)
        return x * x.new_empty(shape).bernoulli_(keep) / keep


class Mlp(nn.Module):
    def __init__(self, dim: int, hidden: int) -> None:
        super().__init__()
        self.fc1 = nn.Linear(dim, hidden)
        self.act = nn.GELU()
        self.fc2 = nn.Linear(hidden, dim)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.fc2(self.act(self.fc1(x)))


def relative_position_index(window: int) -> torch.Tensor:
    """(W², W²) index into the ((2W-1)², heads) bias table, as in the original code."""
    coords = torch.stack(torch.meshgrid(torch.arange(window), torch.arange(window), indexing="ij"))
    flat = coords.flatten(1)  # 2, W²
    rel = (flat[:, :, None] - flat[:, None, :]).permute(1, 2, 0).contiguous()
    rel[:, :, 0] += window - 1
    rel[:, :, 1] += window - 1
    rel[:, :, 0] *= 2 * window - 1
    return rel.sum(-1)


def window_partition(x: torch.Tensor, window: int) -> torch.Tensor:
    """(B, H, W, C) -> (B * nW, window, window, C); H and W are window multiples."""
    B, H, W, C = x.shape
    x = x.reshape(B, H // window, window, W // window, window, C)
    return x.permute(0, 1, 3, 2, 4, 5).reshape(-1, window, window, C)


def window_reverse(windows: torch.Tensor, window: int, H: int, W: int) -> torch.Tensor:
    """Inverse of :func:`window_partition`."""
    B = windows.shape[0] // ((H // window) * (W // window))
    x = windows.reshape(B, H // window, W // window, window, window, -1)
    return x.permute(0, 1, 3, 2, 4, 5).reshape(B, H, W, -1)


def attention_mask(H: int, W: int, window: int, shift: int, device=None) -> torch.Tensor | None:
    """(nW, W², W²) additive mask for an H x W token map padded to window multiples.

    Keys that are padding get -100; with ``shift``, so do key/query pairs from different
    regions of the cyclically shifted map (Microsoft's slicing construction). None when
    nothing is masked.
    """
    Hp = -(-H // window) * window
    Wp = -(-W // window) * window
    if shift == 0 and Hp == H and Wp == W:
        return None
    region = torch.zeros(1, Hp, Wp, 1, device=device)
    if shift > 0:
        count = 0
        slices = (slice(0, -window), slice(-window, -shift), slice(-shift, None))
        for hs in slices:
            for ws in slices:
                region[:, hs, ws, :] = count
                count += 1
    valid = torch.zeros(1, Hp, Wp, 1, device=device)
    valid[:, :H, :W, :] = 1.0
    if shift > 0:
        valid = torch.roll(valid, shifts=(-shift, -shift), dims=(1, 2))
    reg = window_partition(region, window).reshape(-1, window * window)
    val = window_partition(valid, window).reshape(-1, window * window)
    mask = (reg[:, None, :] != reg[:, :, None]) | (val[:, None, :] == 0)
    return mask.float() * MASK_VALUE


class WindowAttention(nn.Module):
    """Multi-head self-attention inside windows, with a relative position bias."""

    def __init__(self, dim: int, window: int, num_heads: int) -> None:
        super().__init__()
        self.dim, self.window_size, self.num_heads = dim, (window, window), num_heads
        self.scale = (dim // num_heads) ** -0.5
        self.relative_position_bias_table = nn.Parameter(
            torch.zeros((2 * window - 1) ** 2, num_heads)
        )
        self.register_buffer("relative_position_index", relative_position_index(window))
        self.qkv = nn.Linear(dim, dim * 3, bias=True)
        self.proj = nn.Linear(dim, dim)
        nn.init.trunc_normal_(self.relative_position_bias_table, std=0.02)

    def forward(self, x: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:
        B_, N, C = x.shape
        h = self.num_heads
        qkv = self.qkv(x).reshape(B_, N, 3, h, C // h).permute(2, 0, 3, 1, 4)
        q, k, v = qkv[0] * self.scale, qkv[1], qkv[2]
        attn = q @ k.transpose(-2, -1)
        bias = self.relative_position_bias_table[self.relative_position_index.view(-1)]
        attn = attn + bias.view(N, N, h).permute(2, 0, 1).unsqueeze(0)
        if mask is not None:
            nW = mask.shape[0]
            attn = attn.view(B_ // nW, nW, h, N, N) + mask[None, :, None]
            attn = attn.view(-1, h, N, N)
        attn = attn.softmax(dim=-1)
        return self.proj((attn @ v).transpose(1, 2).reshape(B_, N, C))


class SwinTransformerBlock(nn.Module):
    """LN -> (shifted) window attention -> residual; LN -> MLP -> residual."""

    def __init__(
        self, dim: int, num_heads: int, window: int, shift: int, mlp_ratio: float, drop_path: float
    ) -> None:
        super().__init__()
        self.dim, self.window_size, self.shift_size = dim, window, shift
        self.norm1 = nn.LayerNorm(dim)
        self.attn = WindowAttention(dim, window, num_heads)
        self.drop_path = DropPath(drop_path)
        self.norm2 = nn.LayerNorm(dim)
        self.mlp = Mlp(dim, int(dim * mlp_ratio))
        self._masks: dict = {}

    def _mask(self, H: int, W: int, shift: int, device) -> torch.Tensor | None:
        key = (H, W, shift, str(device))
        if key not in self._masks:
            self._masks[key] = attention_mask(H, W, self.window_size, shift, device)
        return self._masks[key]

    def forward(self, x: torch.Tensor, H: int, W: int) -> torch.Tensor:
        B, L, C = x.shape
        ws = self.window_size
        # one window covers the whole map: a shift would change nothing but the padding
        shift = self.shift_size if (H > ws or W > ws) else 0
        shortcut = x
        x = self.norm1(x).view(B, H, W, C)
        pad_b, pad_r = (ws - H % ws) % ws, (ws - W % ws) % ws
        if pad_b or pad_r:
            x = F.pad(x, (0, 0, 0, pad_r, 0, pad_b))
        Hp, Wp = H + pad_b, W + pad_r
        if shift:
            x = torch.roll(x, shifts=(-shift, -shift), dims=(1, 2))
        windows = window_partition(x, ws).reshape(-1, ws * ws, C)
        windows = self.attn(windows, mask=self._mask(H, W, shift, x.device))
        x = window_reverse(windows.reshape(-1, ws, ws, C), ws, Hp, Wp)
        if shift:
            x = torch.roll(x, shifts=(shift, shift), dims=(1, 2))
        x = x[:, :H, :W, :].reshape(B, H * W, C)
        x = shortcut + self.drop_path(x)
        return x + self.drop_path(self.mlp(self.norm2(x)))


class PatchMerging(nn.Module):
    """2 x 2 neighbouring tokens -> concat (4C) -> LayerNorm -> Linear(4C -> 2C, no bias)."""

    def __init__(self, dim: int) -> None:
        super().__init__()
        self.dim = dim
        self.reduction = nn.Linear(4 * dim, 2 * dim, bias=False)
        self.norm = nn.LayerNorm(4 * dim)

    def forward(self, x: torch.Tensor, H: int, W: int) -> tuple[torch.Tensor, int, int]:
        B, L, C = x.shape
        x = x.view(B, H, W, C)
        if H % 2 or W % 2:
            x = F.pad(x, (0, 0, 0, W % 2, 0, H % 2))
        x0 = x[:, 0::2, 0::2, :]
        x1 = x[:, 1::2, 0::2, :]
        x2 = x[:, 0::2, 1::2, :]
        x3 = x[:, 1::2, 1::2, :]
        x = torch.cat([x0, x1, x2, x3], -1)
        H2, W2 = x.shape[1], x.shape[2]
        return self.reduction(self.norm(x.view(B, H2 * W2, 4 * C))), H2, W2


class BasicLayer(nn.Module):
    """One stage: ``depth`` blocks (shifted on odd ones), then patch merging (not the last)."""

    def __init__(
        self,
        dim: int,
        depth: int,
        num_heads: int,
        window: int,
        mlp_ratio: float,
        drop_path: list[float],
        downsample: bool,
    ) -> None:
        super().__init__()
        self.dim, self.depth = dim, depth
        self.blocks = nn.ModuleList(
            SwinTransformerBlock(
                dim, num_heads, window, 0 if i % 2 == 0 else window // 2, mlp_ratio, drop_path[i]
            )
            for i in range(depth)
        )
        self.downsample = PatchMerging(dim) if downsample else None

    def run_blocks(self, x: torch.Tensor, H: int, W: int) -> torch.Tensor:
        for block in self.blocks:
            x = block(x, H, W)
        return x


class PatchEmbed(nn.Module):
    """Pad to a patch multiple, Conv(patch x patch, stride patch), LayerNorm."""

    def __init__(self, patch: int, dim: int) -> None:
        super().__init__()
        self.patch_size = (patch, patch)
        self.proj = nn.Conv2d(3, dim, kernel_size=patch, stride=patch)
        self.norm = nn.LayerNorm(dim)

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, int, int]:
        p = self.patch_size[0]
        H, W = x.shape[-2:]
        if H % p or W % p:
            x = F.pad(x, (0, (p - W % p) % p, 0, (p - H % p) % p))
        x = self.proj(x)
        Hs, Ws = x.shape[-2:]
        return self.norm(x.flatten(2).transpose(1, 2)), Hs, Ws


class SwinTransformer(nn.Module):
    """The Swin backbone: ``stages(x)`` gives each stage's output before its patch merging
    (1/4, 1/8, 1/16, 1/32 of the input); ``forward`` is ImageNet classification as in the
    original (final ``norm``, average pool, ``head``)."""

    def __init__(
        self,
        embed_dim: int = 96,
        depths=(2, 2, 6, 2),
        num_heads=(3, 6, 12, 24),
        window_size: int = 7,
        patch_size: int = 4,
        mlp_ratio: float = 4.0,
        drop_path_rate: float = 0.2,
        num_classes: int = 1000,
    ) -> None:
        super().__init__()
        self.num_layers = len(depths)
        self.embed_dim = embed_dim
        self.num_features = embed_dim * 2 ** (self.num_layers - 1)
        self.patch_embed = PatchEmbed(patch_size, embed_dim)
        rates = torch.linspace(0, drop_path_rate, sum(depths)).tolist()
        self.layers = nn.ModuleList()
        for i, depth in enumerate(depths):
            start = sum(depths[:i])
            self.layers.append(
                BasicLayer(
                    embed_dim * 2**i,
                    depth,
                    num_heads[i],
                    window_size,
                    mlp_ratio,
                    rates[start : start + depth],
                    downsample=i < self.num_layers - 1,
                )
            )
        self.norm = nn.LayerNorm(self.num_features)
        self.head = nn.Linear(self.num_features, num_classes) if num_classes > 0 else nn.Identity()
        self.apply(_init_weights)

    def embed(self, images: torch.Tensor) -> tuple[torch.Tensor, int, int]:
        return self.patch_embed(images)

    def stages(self, images: torch.Tensor) -> list[tuple[torch.Tensor, int, int]]:
        """[(tokens (B, H_i * W_i, C_i), H_i, W_i)] per stage, before merging."""
        x, H, W = self.embed(images)
        out = []
        for layer in self.layers:
            x = layer.run_blocks(x, H, W)
            out.append((x, H, W))
            if layer.downsample is not None:
                x, H, W = layer.downsample(x, H, W)
        return out

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        x, _, _ = self.stages(images)[-1]
        return self.head(self.norm(x).mean(dim=1))


def _init_weights(m: nn.Module) -> None:
    if isinstance(m, nn.Linear):
        nn.init.trunc_normal_(m.weight, std=0.02)
        if m.bias is not None:
            nn.init.zeros_(m.bias)
    elif isinstance(m, nn.LayerNorm):
        nn.init.ones_(m.weight)
        nn.init.zeros_(m.bias)


def load_microsoft_state_dict(model: SwinTransformer, state: dict) -> None:
    """Load a state dict with Microsoft's names (``torch.load(pth)["model"]``) strictly.

    ``attn_mask`` buffers are dropped (built per input size here); ``relative_position_index``
    must equal ours. Everything else must match name for name and shape for shape
    (``load_state_dict(strict=True)``).
    """
    from foonkit.errors import InputError

    state = dict(state.get("model", state)) if isinstance(state, dict) else state
    state = {k: v for k, v in state.items() if not k.endswith("attn_mask")}
    own = model.state_dict()
    for key, value in state.items():
        if key in own and tuple(own[key].shape) != tuple(value.shape):
            raise InputError(
                f"Swin state dict: {key} has shape {tuple(value.shape)}, this model "
                f"expects {tuple(own[key].shape)}"
            )
        if key.endswith("relative_position_index") and key in own:
            if not torch.equal(own[key], value.to(own[key].dtype)):
                raise InputError(f"Swin state dict: {key} differs from the standard index")
    result = model.load_state_dict(state, strict=False)
    if result.missing_keys or result.unexpected_keys:
        missing = ", ".join(result.missing_keys[:3])
        unexpected = ", ".join(result.unexpected_keys[:3])
        raise InputError(
            f"Swin state dict does not match: {len(result.missing_keys)} missing ({missing}), "
            f"{len(result.unexpected_keys)} unexpected ({unexpected})"
        )
    model.load_state_dict(state, strict=True)
