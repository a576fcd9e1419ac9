"""The paper's configuration (Swin-T with fusion): shapes and a few training steps.

It is not trained here (no GPU); these check it builds, runs at an input size that is not a
window multiple and learns (parameters move, the loss stays finite and falls on one batch).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from foonkit.recognizers.hfswin.config import get_config
from foonkit.recognizers.hfswin.model import HFSwin


def test_t_config_shapes_and_a_few_training_steps():
    torch.manual_seed(0)
    cfg = get_config("t")
    assert (cfg.embed_dim, cfg.depths, cfg.num_heads, cfg.window_size) == (
        96,
        (2, 2, 6, 2),
        (3, 6, 12, 24),
        7,
    )
    model = HFSwin(cfg)
    H, W = 36, 60  # not a multiple of 4 * 7
    x = torch.rand(1, 3, H, W)
    maps = model.stage_maps(x)
    assert [tuple(m.shape[1:]) for m in maps] == [
        (96, 9, 15),
        (192, 5, 8),
        (384, 3, 4),
        (768, 2, 2),
    ]
    masks = torch.randint(0, 4, (1, H, W))
    labels = torch.tensor([3])
    params = [p for p in model.parameters() if p.requires_grad]
    opt = torch.optim.AdamW(params, lr=1e-4)
    before = model.seg_head.classify.weight.detach().clone()
    losses = []
    for _ in range(3):
        seg, feat, act = model(x)
        assert seg.shape == (1, 4, H, W) and act.shape == (1, 33)
        loss = F.cross_entropy(seg, masks) + F.cross_entropy(act, labels)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(float(loss.detach()))
    assert all(torch.isfinite(torch.tensor(losses)))
    assert losses[-1] < losses[0]
    assert not torch.equal(before, model.seg_head.classify.weight)
