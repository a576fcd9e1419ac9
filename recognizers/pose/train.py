"""Training the pose network on synthetic recordings (``foonkit train pose``).

Deterministic per seed: the sample order, the points drawn and the initial weights come from
the seed and the epoch, so a run resumed from its checkpoint gives the same model as one run
straight through. Under ``torchrun`` (``WORLD_SIZE`` > 1) each process takes its share of
every batch and gradients are averaged (DistributedDataParallel, gloo on CPU, nccl on CUDA);
only rank 0 writes files.
"""

from __future__ import annotations

import json
import math
import os
import time
from pathlib import Path

import numpy as np
import torch

from foonkit.errors import InputError
from foonkit.plugins import TrainProgress

from .config import PoseConfig
from .data import load_items, recordings_of
from .loss import pose_loss
from .network import PoseNet
from .objects import ObjectModel, all_models
from .samples import collate
from .weights import save_model


def object_tensors(
    objects: list[str], models: dict[str, ObjectModel], config: PoseConfig
) -> tuple[torch.Tensor, torch.Tensor]:
    """Model points (O, M, 3) and symmetries (O, G, 4, 4), padded with identities."""
    points = np.stack([models[k].sample(config.model_points) for k in objects])
    G = max(len(models[k].symmetries) for k in objects)
    sym = np.tile(np.eye(4), (len(objects), G, 1, 1))
    for i, k in enumerate(objects):
        s = models[k].symmetries
        sym[i, : len(s)] = s
    return torch.from_numpy(points).float(), torch.from_numpy(sym).float()


def _checkpoint_path(out: Path) -> Path:
    return out.with_name(out.stem + ".checkpoint.safetensors")


def _save_checkpoint(path: Path, model, optimizer, epoch: int, meta: dict) -> None:
    from safetensors.torch import save_file

    tensors = {f"model.{k}": v.detach().cpu().contiguous() for k, v in model.state_dict().items()}
    state = optimizer.state_dict()
    for pid, st in state["state"].items():
        for name, value in st.items():
            t = value if torch.is_tensor(value) else torch.tensor(value)
            tensors[f"optim.{pid}.{name}"] = t.detach().cpu().contiguous()
    tmp = path.with_name(f".{path.name}.partial")
    save_file(tensors, str(tmp), metadata={"epoch": str(epoch), "meta": json.dumps(meta)})
    tmp.replace(path)


def _load_checkpoint(path: Path, model, optimizer, meta: dict) -> int:
    from safetensors import SafetensorError, safe_open
    from safetensors.torch import load_file

    try:
        with safe_open(str(path), "pt") as f:
            info = f.metadata() or {}
        saved = json.loads(info["meta"])
        epoch = int(info["epoch"])
        tensors = load_file(str(path))
    except (OSError, ValueError, KeyError, TypeError, SafetensorError) as exc:
        reason = f"no {exc.args[0]!r} in its metadata" if isinstance(exc, KeyError) else exc
        raise InputError(
            f"cannot resume from the checkpoint ({reason}); remove it or train without --resume",
            where=str(path),
        ) from None
    if saved != meta:
        raise InputError(
            "the checkpoint was made with other settings (config, data, seed or objects); "
            "remove it or train without --resume",
            where=str(path),
        )
    try:
        model.load_state_dict({k[6:]: v for k, v in tensors.items() if k.startswith("model.")})
    except RuntimeError as exc:
        first = str(exc).strip().splitlines()[0]
        raise InputError(
            f"the checkpoint does not fit the network ({first}); remove it or train without "
            "--resume",
            where=str(path),
        ) from None
    state = optimizer.state_dict()
    for pid in list(state["state"]) or range(len(state["param_groups"][0]["params"])):
        st = {}
        for name in ("step", "exp_avg", "exp_avg_sq"):
            key = f"optim.{pid}.{name}"
            if key in tensors:
                st[name] = tensors[key]
        if st:
            state["state"][pid] = st
    optimizer.load_state_dict(state)
    return epoch


def train(
    data: Path,
    out: Path,
    config: PoseConfig,
    *,
    epochs: int | None = None,
    seed: int = 0,
    resume: bool = False,
    device: str = "cpu",
    progress: TrainProgress | None = None,
) -> dict:
    """Train on the ``train`` split of ``data``, write ``out``; returns a summary."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    rank = int(os.environ.get("RANK", "0"))
    if world > 1 and not torch.distributed.is_initialized():
        backend = "nccl" if device.startswith("cuda") else "gloo"
        torch.distributed.init_process_group(backend)
        if device.startswith("cuda"):
            device = f"cuda:{int(os.environ.get('LOCAL_RANK', '0'))}"
    if device.startswith("cuda") and not torch.cuda.is_available():
        raise InputError("--device cuda, but torch sees no CUDA device here")
    if device == "cpu" and "OMP_NUM_THREADS" not in os.environ:
        # one thread: on a shared 2-core machine two threads of these small kernels spin
        # against each other (measured 10-40x slower per step under load)
        torch.set_num_threads(1)
    epochs = epochs or config.epochs
    stride = config.stride
    started = time.perf_counter()
    models = all_models()
    objects = list(models)
    train_recs = recordings_of(data, "train")

    def loading(done: int, total: int) -> None:
        if progress is not None and rank == 0:
            progress(done, total, {"reading": "recordings"})

    items = load_items(
        train_recs, config, objects, models, stride=stride, seed=seed, progress=loading
    )
    if not items:
        raise InputError("no visible parts with true poses in the training split", where=str(data))
    points, symmetries = object_tensors(objects, models, config)
    points, symmetries = points.to(device), symmetries.to(device)
    torch.manual_seed(seed)
    model = PoseNet(config, len(objects)).to(device)
    net = model
    if world > 1:
        net = torch.nn.parallel.DistributedDataParallel(model)
    optimizer = torch.optim.Adam(model.parameters(), lr=config.lr)
    steps_per_epoch = math.ceil(len(items) / config.batch)
    total = steps_per_epoch * epochs
    schedule = torch.optim.lr_scheduler.LambdaLR(
        optimizer, lambda s: 0.5 * (1 + math.cos(math.pi * min(s, total) / total)) * 0.95 + 0.05
    )
    meta = {
        "config": config.name,
        "seed": seed,
        "epochs": epochs,
        "items": len(items),
        "objects": objects,
        "stride": stride,
    }
    ckpt = _checkpoint_path(Path(out))
    first_epoch = 0
    if resume and ckpt.is_file():
        first_epoch = _load_checkpoint(ckpt, model, optimizer, meta)
        for _ in range(first_epoch * steps_per_epoch):
            schedule.step()
    step = first_epoch * steps_per_epoch
    losses, dists = [], []
    net.train()
    for epoch in range(first_epoch, epochs):
        rng = np.random.default_rng([seed, epoch])
        order = rng.permutation(len(items))
        losses, dists = [], []
        for b in range(steps_per_epoch):
            chosen = order[b * config.batch : (b + 1) * config.batch]
            if world > 1:
                chosen = chosen[rank::world]
            batch = collate([items[i].sample for i in chosen], config, rng, device)
            out_net = net(batch)
            obj = batch["object"]
            loss, dis = pose_loss(
                out_net,
                points[obj],
                batch["R_true"],
                batch["t_true"],
                symmetries[obj],
                config.loss,
                config.w,
            )
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            schedule.step()
            step += 1
            losses.append(float(loss.detach()))
            dists.append(float(dis.mean()))
            if progress is not None and rank == 0:
                progress(
                    step,
                    total,
                    {
                        "epoch": epoch + 1,
                        "loss": float(np.mean(losses[-50:])),
                        "dis_cm": 100 * float(np.mean(dists[-50:])),
                    },
                )
        if rank == 0:
            _save_checkpoint(ckpt, model, optimizer, epoch + 1, meta)
    seconds = time.perf_counter() - started
    summary = {
        "config": config.name,
        "epochs": epochs,
        "samples": len(items),
        "recordings": len(train_recs),
        "seed": seed,
        "seconds": round(seconds, 1),
        "final_loss": round(float(np.mean(losses)), 5) if losses else None,
        "final_dis_cm": round(100 * float(np.mean(dists)), 3) if dists else None,
        "device": device,
        "processes": world,
    }
    if rank == 0:
        save_model(model, Path(out), objects, summary, {"data": str(data), "stride": stride})
        ckpt.unlink(missing_ok=True)
    return summary
