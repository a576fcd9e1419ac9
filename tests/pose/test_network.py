"""The network, the loss and the model file: shapes, the loss at the true pose, learning a
few samples, and save/load."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from foonkit.recognizers.pose.config import CONFIGS, get_config
from foonkit.recognizers.pose.loss import point_distances, pose_loss
from foonkit.recognizers.pose.network import PoseNet, quaternion_to_matrix
from foonkit.recognizers.pose.samples import Sample, collate


def fake_sample(rng, cfg, obj=0) -> Sample:
    S, R = cfg.crop, cfg.feature_grid
    cloud = (rng.normal(size=(3 * cfg.points, 3)) * 0.03 + [0.0, 0.0, 1.0]).astype(np.float32)
    grid = (rng.normal(size=(R * R, 3)) * 0.05 + [0.0, 0.0, 1.0]).astype(np.float32)
    return Sample(
        image=rng.integers(0, 255, size=(4, S, S), dtype=np.uint8),
        cloud=cloud,
        cells=rng.integers(0, R * R, size=len(cloud)),
        grid=grid,
        box=(0, 0, S),
        pixels=len(cloud),
        obj=obj,
        R_true=np.eye(3),
        t_true=np.array([0.0, 0.0, 1.0]),
    )


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_every_config_gives_poses_of_the_right_shape(name):
    cfg = get_config(name)
    if name == "full":
        cfg = type(cfg)(**{**cfg.__dict__, "points": 600})  # the shapes, at a CPU-sized cloud
    rng = np.random.default_rng(0)
    batch = collate([fake_sample(rng, cfg, k) for k in range(2)], cfg, rng)
    out = PoseNet(cfg, 3)(batch)
    assert out["quaternion"].shape == (2, cfg.points, 4)
    assert out["translation"].shape == (2, cfg.points, 3)
    assert torch.allclose(out["quaternion"].norm(dim=-1), torch.ones(2, cfg.points), atol=1e-5)
    assert ((out["confidence"] > 0) & (out["confidence"] < 1)).all()


def _true_pose_output(R, t, n):
    from scipy.spatial.transform import Rotation

    q = torch.tensor(Rotation.from_matrix(R.numpy()).as_quat(), dtype=torch.float32)
    return {
        "quaternion": q.expand(1, n, 4),
        "translation": t.expand(1, n, 3),
        "confidence": torch.ones(1, n),
    }


@pytest.mark.parametrize("mode", ["add", "adds", "symmetry"])
def test_loss_is_zero_at_the_true_pose(mode):
    from scipy.spatial.transform import Rotation

    R = torch.tensor(Rotation.from_rotvec([0.3, -1.0, 0.4]).as_matrix(), dtype=torch.float32)
    t = torch.tensor([0.1, -0.05, 1.3])
    pts = torch.randn(1, 40, 3) * 0.1
    sym = torch.eye(4).expand(1, 2, 4, 4)
    out = _true_pose_output(R, t, 5)
    loss, dis = pose_loss(out, pts, R[None], t[None], sym, mode)
    assert float(loss) == pytest.approx(0.0, abs=1e-5)
    assert float(dis.max()) == pytest.approx(0.0, abs=1e-5)


def test_symmetry_loss_forgives_a_symmetry_and_add_does_not():
    from foonkit.recognizers.pose.objects import furniture_models

    leg = furniture_models("side_table")["side_table/leg"]
    g = torch.tensor(leg.symmetries[1], dtype=torch.float32)
    sym = torch.tensor(leg.symmetries, dtype=torch.float32)[None]
    pts = torch.tensor(leg.sample(64), dtype=torch.float32)[None]
    R, t = torch.eye(3), torch.tensor([0.0, 0.0, 1.0])
    out = _true_pose_output(R @ g[:3, :3], t + g[:3, 3], 3)
    assert float(point_distances(out, pts, R[None], t[None], sym, "symmetry").max()) < 1e-5
    assert float(point_distances(out, pts, R[None], t[None], sym, "add").min()) > 0.01


def test_quaternion_to_matrix_matches_scipy():
    from scipy.spatial.transform import Rotation

    q = Rotation.random(5, random_state=1).as_quat()
    got = quaternion_to_matrix(torch.tensor(q)).numpy()
    assert np.allclose(got, Rotation.from_quat(q).as_matrix(), atol=1e-9)


def test_a_small_model_overfits_a_few_samples():
    torch.manual_seed(0)
    cfg = get_config("small")
    rng = np.random.default_rng(0)
    samples = [fake_sample(rng, cfg) for _ in range(2)]
    from scipy.spatial.transform import Rotation

    for k, s in enumerate(samples):
        s.R_true = Rotation.from_rotvec([0.4 * k, 0.2, -0.3]).as_matrix()
        s.t_true = s.cloud.mean(0) + [0.01 * k, 0.0, 0.0]
    model = PoseNet(cfg, 1)
    opt = torch.optim.Adam(model.parameters(), lr=3e-3)
    pts = torch.randn(2, cfg.model_points, 3) * 0.05
    sym = torch.eye(4).expand(2, 1, 4, 4)
    first = None
    for step in range(150):
        batch = collate(samples, cfg, np.random.default_rng(step))
        loss, dis = pose_loss(
            model(batch), pts, batch["R_true"], batch["t_true"], sym, "add", cfg.w
        )
        opt.zero_grad()
        loss.backward()
        opt.step()
        first = float(dis.mean()) if first is None else first
    assert float(dis.mean()) < 0.4 * first


def test_save_and_load_give_identical_outputs(tmp_path):
    from foonkit.recognizers.pose.weights import load_model, save_model

    torch.manual_seed(3)
    cfg = get_config("small")
    model = PoseNet(cfg, 2).eval()
    path = tmp_path / "m.safetensors"
    save_model(model, path, ["a/x", "a/y"], {"epochs": 0})
    loaded, objects, summary = load_model(path)
    assert objects == ["a/x", "a/y"] and summary == {"epochs": 0}
    rng = np.random.default_rng(0)
    batch = collate([fake_sample(rng, cfg, 1)], cfg, rng)
    with torch.no_grad():
        a, b = model(batch), loaded(batch)
    for key in a:
        assert torch.equal(a[key], b[key])


def test_loading_a_foreign_file_says_what_it_is(tmp_path):
    from foonkit.recognizers.pose.weights import load_model
    from safetensors.torch import save_file

    from foonkit.errors import InputError

    path = tmp_path / "other.safetensors"
    save_file({"w": torch.zeros(2)}, str(path), metadata={"format": "something-else"})
    with pytest.raises(InputError, match="expected a foonkit pose model"):
        load_model(path)
    (tmp_path / "junk.safetensors").write_bytes(b"not a model")
    with pytest.raises(InputError, match="not a safetensors file"):
        load_model(tmp_path / "junk.safetensors")
