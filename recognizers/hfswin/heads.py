"""Train the heads that come after phase 1 again, from a trained model's weights.

``python -m foonkit.recognizers.hfswin.heads WEIGHTS --data DIR --config NAME -o OUT``

Phase 1 of ``foonkit train hfswin`` (backbone, fusion, segmentation head, single-frame head)
takes most of the time; the temporal head (phase 2) and the segmentation refiner (phase 3)
are trained after it on the frozen network. When a config differs from the one a model was
trained with only in those heads (the temporal head's dilations, a refiner), this runs
phases 2 and 3 of the new config on the model's phase-1 tensors, which are kept exactly.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

from foonkit.errors import FoonkitError, InputError

from .config import HFSwinConfig, get_config

#: config fields only phases 2 and 3 depend on
HEAD_FIELDS = {
    "name",
    "temporal",
    "temporal_dim",
    "temporal_dilations",
    "temporal_epochs",
    "temporal_lr",
    "refine_dim",
    "refine_scale",
    "refine_epochs",
}
HEAD_MODULES = ("temporal_head.", "seg_refine.")


def phase1_differences(old: HFSwinConfig, new: HFSwinConfig) -> list[str]:
    """Config fields that differ and that phase 1 depends on."""
    return [
        f.name
        for f in dataclasses.fields(HFSwinConfig)
        if f.name not in HEAD_FIELDS and getattr(old, f.name) != getattr(new, f.name)
    ]


def retrain_heads(
    weights: Path,
    data: Path,
    out: Path,
    *,
    config: str,
    seed: int = 0,
    device: str = "cpu",
    progress=None,
) -> dict:
    """Write ``out``: ``weights``' phase-1 tensors with the heads of ``config`` trained on the
    train split of ``data``. Returns the training summary stored in its metadata.
    ``progress(step, total, figures)`` is called while the refiner trains."""
    import torch

    from .data import FrameStore, dataset_recordings
    from .infer import domains_of
    from .model import HFSwin
    from .refine import RefineSet, train_refiner
    from .temporal import train_temporal
    from .weights import read_weights, save_weights, training_summary

    out = Path(out)
    if not out.parent.is_dir():
        raise InputError("the output folder does not exist", where=str(out))
    old, tensors, metadata = read_weights(Path(weights))
    base = training_summary(metadata, Path(weights))  # read before the run: fails now
    new = get_config(config)
    differ = phase1_differences(old, new)
    if differ:
        raise InputError(
            f"config {new.name!r} differs from the model's ({old.name!r}) in more than its "
            f"heads: {', '.join(differ)}; train it with 'foonkit train hfswin'",
            where=str(weights),
        )
    train_paths = dataset_recordings(data, "train")
    if not train_paths:
        raise InputError("the dataset's train split is empty", where=str(data))
    started = time.perf_counter()
    torch.manual_seed(seed)
    model = HFSwin(new)
    kept = {k: v.float() if v.is_floating_point() else v for k, v in tensors.items()}
    kept = {k: v for k, v in kept.items() if not k.startswith(HEAD_MODULES)}
    missing, unexpected = model.load_state_dict(kept, strict=False)
    stray = [k for k in missing if not k.startswith(HEAD_MODULES)] + list(unexpected)
    if stray:
        raise InputError(
            f"the weights do not fit config {new.name!r}: {stray[0]}", where=str(weights)
        )
    model.to(device)
    model.requires_grad_(False)
    store = FrameStore(train_paths, new)
    summary = train_temporal(
        model, store, FrameStore(dataset_recordings(data, "val"), new), new, seed, device
    )
    if model.seg_refine is not None:
        refine_set = RefineSet(train_paths, new, new.frame_stride)
        summary.update(train_refiner(model, refine_set, new, seed, device, progress=progress))
    summary = {
        "config": new.name,
        "heads_from": Path(weights).name,
        "base_training": base,
        "recordings": len(train_paths),
        "frames": int(sum(store.lengths)),
        "seed": seed,
        "seconds": round(time.perf_counter() - started, 1),
        **summary,
    }
    save_weights(out, model.state_dict(), new, domains=domains_of(metadata), training=summary)
    return summary


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m foonkit.recognizers.hfswin.heads",
        description="Train the temporal head and the segmentation refiner of a trained model "
        "again, for a config that differs from its own only in them.",
    )
    parser.add_argument("weights", type=Path, help="trained model (.safetensors)")
    parser.add_argument("--data", type=Path, required=True, help="dataset folder (splits.json)")
    parser.add_argument("--config", required=True, help="config whose heads to train")
    parser.add_argument("-o", "--out", type=Path, required=True, help="weights file to write")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--device", default="cpu")
    args = parser.parse_args(argv)
    from rich.progress import Progress

    try:
        with Progress(transient=True) as bar:
            task = bar.add_task("temporal head, then the refiner", total=None)

            def report(step: int, total: int, figures: dict) -> None:
                shown = "  ".join(f"{k} {v:.4g}" for k, v in figures.items())
                bar.update(task, completed=step, total=total, description=f"refiner  {shown}")

            summary = retrain_heads(
                args.weights,
                args.data,
                args.out,
                config=args.config,
                seed=args.seed,
                device=args.device,
                progress=report,
            )
    except FoonkitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    shown = ", ".join(f"{k} {v}" for k, v in summary.items() if k != "base_training")
    print(f"wrote {args.out}: {shown}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
