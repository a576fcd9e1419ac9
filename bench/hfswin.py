"""The hfswin recognizer on a held-out synthetic test split, against the plain Swin-T.

For each model (default: the small HFF model against the same network with fusion off,
``small-plain``, trained the same way), every test recording is recognized once; the frame
features are shared by the temporal head and the single-frame head, so both are scored from
one pass. Reported per model and head: frame top-1 / top-3 / macro recall / mAP, segmentation
mean accuracy and mIoU (pooled confusion matrix, 320 x 240, background included), the plan
after ``build`` (unit F1, edit score) and whether the domain was named right; then recognition
frames/s. Ratios: HFF / plain for every figure, measured in the same run. ``--speed`` adds the
frames/s of the ``t`` config (the paper's Swin-T with fusion, random weights: speed does not
depend on them) on the first test recording's first frames, against small in the same run.

Run: ``.venv/bin/python bench/hfswin.py --data DIR --model small=FILE --model plain=FILE
[--speed 16] [--json out.json]``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

KEYS = ("top1", "top3", "macro_recall", "mAP", "mean_accuracy", "mIoU", "unit_f1", "edit_score")


def evaluate(weights: Path, recordings: list[Path]) -> dict:
    from foonkit.recognizers.hfswin.infer import FrameSource, domains_of, to_detections

    from foonkit.metrics.recognizer import score_recording, summarise
    from foonkit.plugins import recognizer

    backend = recognizer("hfswin", weights=weights)
    rows = {"temporal": [], "frame": []}
    seconds = frames = 0
    for rec in recordings:
        started = time.perf_counter()
        det = backend.recognize(rec)
        seconds += time.perf_counter() - started
        frames += len(det.frames)
        rows["temporal"].append(score_recording(rec, det))
        single = to_detections(
            backend.last_run,
            FrameSource(rec),
            parts=list(backend.model().config.parts),
            domains=domains_of(backend._metadata),
            head="frame",
            source_name="hfswin (frame head)",
        )
        rows["frame"].append(score_recording(rec, single))
    out = {head: summarise(r) for head, r in rows.items()}
    out["frames_per_s"] = frames / seconds
    out["training"] = json.loads(backend._metadata.get("training", "{}"))
    return out


def speed(config: str, recording: Path, n: int) -> float:
    """frames/s of recognition with a randomly initialised network of ``config``."""
    import tempfile

    from foonkit.recognizers.hfswin.config import get_config
    from foonkit.recognizers.hfswin.model import HFSwin
    from foonkit.recognizers.hfswin.weights import save_weights

    from foonkit.plugins import recognizer

    cfg = get_config(config)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"{config}.safetensors"
        save_weights(path, HFSwin(cfg).state_dict(), cfg)
        backend = recognizer("hfswin", weights=path, fps=None)
        from foonkit.recognizers.hfswin.infer import FrameSource, run

        source = FrameSource(recording)
        source.count = min(n, source.count)
        model = backend.model()
        count = source.count
        source.count = 2
        run(model, source, device="cpu", fps=None, batch=4)  # warm-up (masks, allocator)
        source.count = count
        started = time.perf_counter()
        result = run(model, source, device="cpu", fps=None, batch=4)
        return len(result.indices) / (time.perf_counter() - started)


def train_step_seconds(config: str, batch: int = 2, steps: int = 2) -> float:
    """Seconds per training step (forward, losses, backward, AdamW) at the config's input
    size, after one warm-up step."""
    import torch
    import torch.nn.functional as F
    from foonkit.recognizers.hfswin.config import get_config
    from foonkit.recognizers.hfswin.model import HFSwin

    cfg = get_config(config)
    model = HFSwin(cfg).train()
    opt = torch.optim.AdamW([p for p in model.parameters() if p.requires_grad], lr=1e-4)
    W, H = cfg.input_size
    x = torch.rand(batch, 3, H, W)
    masks = torch.randint(0, len(cfg.seg_classes), (batch, H, W))
    labels = torch.randint(0, 33, (batch,))
    times = []
    for _ in range(steps + 1):
        started = time.perf_counter()
        seg, _, act = model(x)
        loss = F.cross_entropy(seg, masks) + F.cross_entropy(act, labels)
        opt.zero_grad()
        loss.backward()
        opt.step()
        times.append(time.perf_counter() - started)
    return min(times[1:])


def main() -> None:
    from foonkit.io.dataset import dataset_recordings

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--split", default="all")
    parser.add_argument("--model", action="append", default=[], help="NAME=weights.safetensors")
    parser.add_argument("--speed", type=int, default=0, help="frames for the t-config speed run")
    parser.add_argument("--json", type=Path)
    parser.add_argument("--jobs", type=int, default=1, help="models evaluated in parallel")
    args = parser.parse_args()
    recordings = dataset_recordings(args.data, args.split)
    named = [item.partition("=")[::2] for item in args.model]
    if args.jobs > 1:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(args.jobs) as pool:
            futures = {name: pool.submit(evaluate, Path(p), recordings) for name, p in named}
            results = {name: f.result() for name, f in futures.items()}
    else:
        results = {name: evaluate(Path(p), recordings) for name, p in named}
    for name, r in results.items():
        print(f"{name}: {r['temporal']['recordings']} recordings, {r['frames_per_s']:.1f} frames/s")
    header = "| model | head | " + " | ".join(KEYS) + " | domain |"
    print(header)
    print("|" + "---|" * (len(KEYS) + 3))
    for name, r in results.items():
        for head in ("temporal", "frame"):
            s = r[head]
            cells = " | ".join(
                f"{s[k]:.2f}" if k in ("top1", "top3", "macro_recall", "mAP") else f"{s[k]:.3f}"
                for k in KEYS
            )
            print(f"| {name} | {head} | {cells} | {100 * s['domain_accuracy']:.0f} % |")
    names = list(results)
    if len(names) >= 2:
        a, b = names[0], names[1]
        for head in ("temporal", "frame"):
            ratio = ", ".join(
                f"{k} {results[a][head][k] / max(results[b][head][k], 1e-9):.3f}x" for k in KEYS
            )
            print(f"{a} / {b} ({head} head): {ratio}")
        print(f"{a} / {b} frames/s: {results[a]['frames_per_s'] / results[b]['frames_per_s']:.3f}x")
    if args.speed:
        small = speed("small", recordings[0], args.speed)
        t = speed("t", recordings[0], args.speed)
        step_small = train_step_seconds("small")
        step_t = train_step_seconds("t")
        results["speed"] = {
            "small": small,
            "t": t,
            "frames": args.speed,
            "train_step_s_batch2": {"small": step_small, "t": step_t},
        }
        print(
            f"recognition on {args.speed} frames: small {small:.2f} frames/s, t {t:.3f} frames/s "
            f"(t / small {t / small:.3f}x); training step, batch 2: small {step_small:.2f} s, "
            f"t {step_t:.2f} s (t / small {step_t / step_small:.1f}x)"
        )
    if args.json:
        text = json.dumps(results, indent=1, sort_keys=True, default=str)
        args.json.write_text(text + "\n")


if __name__ == "__main__":
    main()
