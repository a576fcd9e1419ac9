"""The Swin backbone: stage shapes for any input size, the shifted-window mask, Microsoft's
parameter names, and the fusion module."""

from __future__ import annotations

import itertools
import math

import pytest
import torch
from foonkit.recognizers.hfswin.config import get_config
from foonkit.recognizers.hfswin.model import HFSwin, HierarchicalFusion
from foonkit.recognizers.hfswin.swin import (
    MASK_VALUE,
    SwinTransformer,
    attention_mask,
    load_microsoft_state_dict,
    window_partition,
)


@pytest.mark.parametrize("size", [(75, 100), (61, 83), (48, 64), (33, 47)])
def test_stage_shapes_for_sizes_that_are_not_window_multiples(size):
    H, W = size
    net = SwinTransformer(
        embed_dim=16, depths=(2, 2, 2, 2), num_heads=(1, 2, 2, 4), window_size=7, num_classes=0
    ).eval()
    with torch.no_grad():
        stages = net.stages(torch.rand(2, 3, H, W))
    h, w = math.ceil(H / 4), math.ceil(W / 4)
    for i, (x, hi, wi) in enumerate(stages):
        assert (hi, wi) == (h, w), f"stage {i + 1}"
        assert x.shape == (2, h * w, 16 * 2**i)
        assert torch.isfinite(x).all()
        h, w = math.ceil(h / 2), math.ceil(w / 2)


def brute_force_mask(H: int, W: int, window: int, shift: int) -> torch.Tensor:
    """Pairs in the same window of the shifted, padded map may attend iff the key is a real
    token and the cyclic shift did not wrap one of them around relative to the other."""
    Hp, Wp = -(-H // window) * window, -(-W // window) * window
    windows = []
    for wr, wc in itertools.product(range(0, Hp, window), range(0, Wp, window)):
        cells = [(wr + i, wc + j) for i in range(window) for j in range(window)]
        m = torch.zeros(len(cells), len(cells))
        for a, (r1, c1) in enumerate(cells):
            for b, (r2, c2) in enumerate(cells):
                o1 = ((r1 + shift) % Hp, (c1 + shift) % Wp)  # original positions
                o2 = ((r2 + shift) % Hp, (c2 + shift) % Wp)
                same = (o1[0] - o2[0] == r1 - r2) and (o1[1] - o2[1] == c1 - c2)
                real_key = o2[0] < H and o2[1] < W
                if not (same and real_key):
                    m[a, b] = MASK_VALUE
        windows.append(m)
    return torch.stack(windows)


@pytest.mark.parametrize(
    "H,W,window,shift", [(8, 8, 4, 2), (14, 14, 7, 3), (10, 13, 4, 2), (9, 7, 4, 0), (12, 9, 6, 3)]
)
def test_shifted_window_mask_matches_brute_force(H, W, window, shift):
    mask = attention_mask(H, W, window, shift)
    expected = brute_force_mask(H, W, window, shift)
    if mask is None:
        assert not expected.any()
    else:
        assert torch.equal(mask, expected)


def test_shifted_attention_only_mixes_neighbours():
    """A shifted block's output at a token does not depend on tokens the shift wrapped in."""
    torch.manual_seed(0)
    net = SwinTransformer(
        embed_dim=8, depths=(2,), num_heads=(1,), window_size=4, num_classes=0, drop_path_rate=0
    ).eval()
    block = net.layers[0].blocks[1]
    H = W = 8
    x = torch.rand(1, H * W, 8)
    y = block(x, H, W)
    x2 = x.clone().view(1, H, W, 8)
    x2[:, 0, 0] += 10.0  # top-left corner: wrapped next to the bottom-right one by the shift
    y2 = block(x2.view(1, H * W, 8), H, W).view(1, H, W, 8)
    assert torch.allclose(y.view(1, H, W, 8)[:, 7, 7], y2[:, 7, 7], atol=1e-6)


def test_window_partition_round_trip():
    from foonkit.recognizers.hfswin.swin import window_reverse

    x = torch.rand(2, 8, 12, 3)
    w = window_partition(x, 4)
    assert w.shape == (12, 4, 4, 3)
    assert torch.equal(window_reverse(w, 4, 8, 12), x)


def microsoft_swin_t_shapes() -> dict[str, tuple[int, ...]]:
    """Names and shapes of microsoft/Swin-Transformer's swin_tiny_patch4_window7_224 state
    dict (written out from the architecture, not taken from foonkit's model)."""
    C, depths, heads, W = 96, (2, 2, 6, 2), (3, 6, 12, 24), 7
    res = 56  # token map of a 224 input at stage 1
    shapes = {
        "patch_embed.proj.weight": (C, 3, 4, 4),
        "patch_embed.proj.bias": (C,),
        "patch_embed.norm.weight": (C,),
        "patch_embed.norm.bias": (C,),
    }
    for i, (d, h) in enumerate(zip(depths, heads, strict=True)):
        dim = C * 2**i
        r = res // 2**i
        for j in range(d):
            p = f"layers.{i}.blocks.{j}."
            shapes.update(
                {
                    p + "norm1.weight": (dim,),
                    p + "norm1.bias": (dim,),
                    p + "attn.relative_position_bias_table": ((2 * W - 1) ** 2, h),
                    p + "attn.relative_position_index": (W * W, W * W),
                    p + "attn.qkv.weight": (3 * dim, dim),
                    p + "attn.qkv.bias": (3 * dim,),
                    p + "attn.proj.weight": (dim, dim),
                    p + "attn.proj.bias": (dim,),
                    p + "norm2.weight": (dim,),
                    p + "norm2.bias": (dim,),
                    p + "mlp.fc1.weight": (4 * dim, dim),
                    p + "mlp.fc1.bias": (4 * dim,),
                    p + "mlp.fc2.weight": (dim, 4 * dim),
                    p + "mlp.fc2.bias": (dim,),
                }
            )
            if j % 2 == 1 and r > W:
                shapes[p + "attn_mask"] = ((r // W) ** 2, W * W, W * W)
        if i < 3:
            shapes[f"layers.{i}.downsample.reduction.weight"] = (2 * dim, 4 * dim)
            shapes[f"layers.{i}.downsample.norm.weight"] = (4 * dim,)
            shapes[f"layers.{i}.downsample.norm.bias"] = (4 * dim,)
    shapes.update(
        {
            "norm.weight": (768,),
            "norm.bias": (768,),
            "head.weight": (1000, 768),
            "head.bias": (1000,),
        }
    )
    return shapes


def test_microsoft_swin_t_state_dict_loads_strictly():
    from foonkit.recognizers.hfswin.swin import relative_position_index

    torch.manual_seed(1)
    state = {}
    for name, shape in microsoft_swin_t_shapes().items():
        if name.endswith("relative_position_index"):
            state[name] = relative_position_index(7)
        else:
            state[name] = torch.randn(shape)
    model = HFSwin(get_config("t"))
    load_microsoft_state_dict(model.backbone, {"model": state})
    own = model.backbone.state_dict()
    for name, value in state.items():
        if not name.endswith(("attn_mask", "relative_position_index")):
            assert torch.equal(own[name], value), name
    # the backbone holds nothing beyond Microsoft's names
    assert set(own) == {k for k in state if not k.endswith("attn_mask")}


def test_foreign_state_dict_is_refused():
    from foonkit.errors import InputError

    model = SwinTransformer(embed_dim=16, depths=(1, 1), num_heads=(1, 1), num_classes=0)
    state = dict(model.state_dict())
    state["layers.0.blocks.0.attn.qkv.weight"] = torch.zeros(3, 3)
    with pytest.raises(InputError, match="shape"):
        load_microsoft_state_dict(model, state)
    state = dict(model.state_dict())
    state.pop("norm.weight")
    with pytest.raises(InputError, match="missing"):
        load_microsoft_state_dict(model, state)


@pytest.mark.parametrize("mode", ["sum", "concat"])
def test_hierarchical_fusion_shapes(mode):
    dims = [16, 32, 64, 128]
    sizes = [(24, 32), (12, 16), (6, 8), (3, 4)]
    maps = [torch.rand(2, d, h, w) for d, (h, w) in zip(dims, sizes, strict=True)]
    for stage in (1, 2, 3):
        hff = HierarchicalFusion(dims, stage, mode)
        kernels = [c.kernel_size[0] for c in hff.convs]
        assert kernels == [2 ** (stage - j) for j in range(stage)]
        out = hff(maps[: stage + 1])
        assert out.shape == maps[stage].shape


def test_fusion_on_odd_sizes_and_both_modes_run_whole_model():
    for fusion, feeds in [("sum", False), ("concat", True), ("none", False)]:
        cfg = get_config("tiny").replace(fusion=fusion, fusion_feeds_next=feeds)
        model = HFSwin(cfg).eval()
        with torch.no_grad():
            seg, feat, act = model(torch.rand(2, 3, 45, 61))
        assert seg.shape == (2, 4, 45, 61)
        assert feat.shape == (2, cfg.feature_dim)
        assert act.shape == (2, 33)
    plain = sum(p.numel() for p in HFSwin(get_config("small-plain")).parameters())
    fused = sum(p.numel() for p in HFSwin(get_config("small")).parameters())
    assert fused > plain
