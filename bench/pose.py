"""Pose estimation: the paper's network against the DenseFusion ablation, speed of the small
and full configs, and the assembled leg poses a recording gives through ``foonkit build``.

Baseline: the DenseFusion ablation (``densefusion`` config: PointNet geometry, one-way
fusion), trained the same way (data, epochs, seed) and scored in the same run; the bench
prints the ratio of the paper's network to it.

``.venv/bin/python bench/pose.py accuracy --data /work/data-pose/test --model small=FILE[,FILE]
--model densefusion=FILE[,FILE] [--every 2] [--masks hfswin]``: ADD-S AUC, < 1/2/5 cm, ADD AUC
per model, with and without the ICP refinement, and the inference time per frame; several
files per name (models trained with different seeds) also give their mean, and the ratio is
of the means. ``--masks hfswin``: the bundled segmenter's masks instead of the true ones (a
part it misses counts as a failure; :mod:`foonkit.recognizers.pose.evaluate`).

``.venv/bin/python bench/pose.py speed``: inference frames/s (5 parts a frame) and training
step time of the small and full configs on random inputs of their sizes.

``.venv/bin/python bench/pose.py build --seed 777 --weights FILE``: a new side-table
recording (``foonkit synth --seed S --fps 8 --duration-scale 0.6``), ``recognize -r
annotations --pose --masks truth`` (the oracle's actions, the estimated poses), ``build``,
and each leg's assembled pose relative to the table top against the true plan (position cm,
rotation degrees; also modulo the leg's symmetries), with the time of the pose step.

``.venv/bin/python bench/pose.py predicted [REC ...] [--baseline COMMIT]``: poses from predicted
masks, the main job's chain: ``recognize -r hfswin`` (the bundled model), the pose estimator on
its masks, and on the recording's true class masks for comparison; each scored against the
recording's annotations.json (:mod:`foonkit.recognizers.pose.score`: per class median and
p90 translation error, p90 rotation error under the part's symmetries, estimates turned over,
coverage of the visible instances) and through ``build`` (assembled legs within 1 cm of the
true plan's). Baseline: the estimator at ``--baseline`` (default :data:`BASELINE`, main's),
imported from git and run in the same process on the same masks, with the model of
``--weights`` or of ``--baseline-weights`` (to compare two models on the same code, give
``--baseline HEAD``); the bench prints the ratio current / baseline. CPU time of each pose
step is printed.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def _mask_source(name: str):
    """None for the true masks, else a cached ``recording -> detections`` of recognizer
    ``name`` (its bundled model), so that every model is scored on the same masks."""
    if name == "truth":
        return None
    from functools import cache

    from foonkit.plugins import recognizer

    segmenter = recognizer(name)
    segmenter.require()
    return cache(segmenter.recognize)


def accuracy(args) -> None:
    from foonkit.recognizers.pose.evaluate import evaluate

    masks_from = _mask_source(args.masks)
    rows: dict[tuple[str, int], list[dict]] = {}
    for spec in args.model:
        name, paths = spec.split("=", 1)
        for path in paths.split(","):
            for refine in [int(v) for v in args.icp.split(",")]:
                started = time.perf_counter()
                r = evaluate(
                    Path(args.data),
                    split=args.split,
                    weights=Path(path),
                    refine=refine,
                    stride=args.every,
                    masks_from=masks_from,
                    masks_name=args.masks,
                )
                r["wall_s"] = round(time.perf_counter() - started, 1)
                rows.setdefault((name, r["refine"]), []).append(r)
                print(
                    f"{name:<12} ICP {r['refine']:>2}: ADD-S AUC {r['adds_auc']:6.2f}  "
                    f"<1cm {r['adds_lt_1cm']:6.2f}  <2cm {r['adds_lt_2cm']:6.2f}  "
                    f"<5cm {r['adds_lt_5cm']:6.2f}  ADD AUC {r['add_auc']:6.2f}  "
                    f"ADD(sym) AUC {r['add_sym_auc']:6.2f}  n {r['count']} "
                    f"(missed {r['missed']})  {1000 * r['seconds_per_frame']:.0f} ms/frame  "
                    f"[{Path(path).name}, masks {args.masks}]",
                    flush=True,
                )
                if "found" in r:
                    f = r["found"]
                    print(
                        f"    found instances only: ADD-S AUC {f['adds_auc']:6.2f}  <1cm "
                        f"{f['adds_lt_1cm']:6.2f}  <2cm {f['adds_lt_2cm']:6.2f}  n {f['count']}"
                    )
                for c in r["classes"]:
                    print(
                        f"    {c['object']:<22} ADD-S AUC {c['adds_auc']:6.2f}  <1cm "
                        f"{c['adds_lt_1cm']:6.2f}  <2cm {c['adds_lt_2cm']:6.2f}  n {c['count']}"
                    )
    if any(len(v) > 1 for v in rows.values()):
        for (name, refine), runs in sorted(rows.items()):
            for key in ("adds_auc", "adds_lt_1cm"):
                values = [r[key] for r in runs]
                print(
                    f"{name:<12} ICP {refine:>2} {key:<12} mean {np.mean(values):6.2f} over "
                    f"{len(values)} models (min {min(values):.2f}, max {max(values):.2f})"
                )
    names = [s.split("=", 1)[0] for s in args.model]
    if "densefusion" in names and len(names) > 1:
        for other in names:
            if other == "densefusion":
                continue
            for refine in sorted({k[1] for k in rows}):
                a, b = rows.get((other, refine)), rows.get(("densefusion", refine))
                if a and b:
                    ratios = []
                    for key in ("adds_auc", "adds_lt_1cm"):
                        ma = np.mean([r[key] for r in a])
                        mb = np.mean([r[key] for r in b])
                        ratios.append(f"{key} {ma / max(mb, 1e-9):.3f}")
                    print(
                        f"ratio {other} / densefusion (ICP {refine}, masks {args.masks}, "
                        f"means over {len(a)} and {len(b)} models): {', '.join(ratios)}"
                    )
    if args.json:
        Path(args.json).write_text(
            json.dumps({f"{k[0]}@{k[1]}": v for k, v in rows.items()}, indent=2)
        )


def _sample(cfg, rng):
    from foonkit.recognizers.pose.samples import Sample

    S, R = cfg.crop, cfg.feature_grid
    cloud = (rng.normal(size=(2 * cfg.points, 3)) * 0.05 + [0, 0, 1]).astype(np.float32)
    grid = (rng.normal(size=(R * R, 3)) * 0.05 + [0, 0, 1]).astype(np.float32)
    image = rng.integers(0, 255, (4, S, S), dtype=np.uint8)
    cells = rng.integers(0, R * R, len(cloud))
    return Sample(image, cloud, cells, grid, (0, 0, S), len(cloud), 0, np.eye(3), np.zeros(3))


def speed(args) -> None:
    import torch
    from foonkit.recognizers.pose.config import get_config
    from foonkit.recognizers.pose.loss import pose_loss
    from foonkit.recognizers.pose.network import PoseNet
    from foonkit.recognizers.pose.samples import collate

    torch.set_num_threads(1)
    rng = np.random.default_rng(0)
    for name in ("densefusion", "small", "full"):
        cfg = get_config(name)
        model = PoseNet(cfg, 5)
        params = sum(p.numel() for p in model.parameters())
        frame = [_sample(cfg, rng) for _ in range(5)]
        with torch.no_grad():
            model.eval()
            model(collate(frame, cfg, rng))
            started = time.perf_counter()
            for _ in range(args.repeat):
                model(collate(frame, cfg, rng))
            infer = (time.perf_counter() - started) / args.repeat
        model.train()
        opt = torch.optim.Adam(model.parameters(), lr=1e-4)
        batch_samples = [_sample(cfg, rng) for _ in range(cfg.batch)]
        pts = torch.randn(cfg.batch, cfg.model_points, 3) * 0.05
        sym = torch.eye(4).expand(cfg.batch, 4, 4, 4)
        times = []
        for _ in range(max(2, args.repeat // 2)):
            b = collate(batch_samples, cfg, rng)
            started = time.perf_counter()
            loss, _ = pose_loss(model(b), pts, b["R_true"], b["t_true"], sym, cfg.loss, cfg.w)
            opt.zero_grad()
            loss.backward()
            opt.step()
            times.append(time.perf_counter() - started)
        step = float(np.median(times[1:]))
        print(
            f"{name:<12} {params / 1e6:6.2f} M params  network {1 / infer:6.1f} frames/s "
            f"(5 parts, {1000 * infer:.0f} ms)  train step {step:.2f} s (batch {cfg.batch}, "
            f"{cfg.batch / step:.1f} samples/s)",
            flush=True,
        )


def _legs(plan: dict) -> list[tuple[int | None, dict]]:
    objs = {o["id"]: o for o in plan["objects"]}
    out = []
    for a in plan["actions"]:
        target = a.get("params", {}).get("target_pose")
        if target and objs[a["roles"]["part"]]["label"] == "leg":
            out.append((objs[a["roles"]["part"]].get("instance"), target))
    return out


def build(args) -> None:
    from foonkit.recognizers.pose.objects import furniture_models

    from foonkit.geometry import pose_to_matrix, rotation_angle
    from foonkit.schema.common import Pose

    sym = furniture_models("side_table")["side_table/leg"].symmetries
    fk = [sys.executable, "-m", "foonkit"]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = args.keep or tmp
        Path(tmp).mkdir(parents=True, exist_ok=True)
        rec = Path(tmp) / f"seed{args.seed}"
        if not (rec / "camera.json").is_file():
            subprocess.run(
                [
                    *fk,
                    "synth",
                    "-o",
                    rec,
                    "--seed",
                    str(args.seed),
                    "--size",
                    "320x240",
                    "--fps",
                    "8",
                    "--duration-scale",
                    "0.6",
                ],
                check=True,
            )
        det = Path(tmp) / "det.json"
        started = time.perf_counter()
        cpu0 = time.process_time()
        cmd = [*fk, "recognize", rec, "-r", "annotations", "--pose", "--masks", "truth", "-o", det]
        if args.weights:
            cmd += ["--pose-weights", args.weights]
        subprocess.run(cmd, check=True)
        wall = time.perf_counter() - started
        del cpu0
        plan = Path(tmp) / "plan.json"
        subprocess.run([*fk, "build", det, "-o", plan], check=True)
        built, true = json.loads(plan.read_text()), json.loads((rec / "plan.json").read_text())
        t_legs, b_legs = _legs(true), _legs(built)
        print(
            f"recognize --pose: {wall:.1f} s wall for {len(json.load(open(det))['frames'])} "
            f"frames; true plan {len(t_legs)} assembled legs, built plan {len(b_legs)}"
        )
        true_by = {k: pose_to_matrix(Pose.model_validate(p)) for k, p in t_legs}
        for order, (k, p) in enumerate(b_legs):
            T = pose_to_matrix(Pose.model_validate(p))
            for how, ref in (
                ("same number", true_by.get(k)),
                (
                    "same order",
                    pose_to_matrix(Pose.model_validate(t_legs[order][1]))
                    if order < len(t_legs)
                    else None,
                ),
            ):
                if ref is None:
                    print(f"  leg#{k} ({how}): no true leg to compare")
                    continue
                dpos = 100 * float(np.linalg.norm(T[:3, 3] - ref[:3, 3]))
                drot = np.degrees(rotation_angle(T, ref))
                dsym = min(np.degrees(rotation_angle(T @ g, ref)) for g in sym)
                ok = dpos <= 1.0 and dsym <= 5.0
                print(
                    f"  leg#{k} ({how}): position {dpos:5.2f} cm, rotation {drot:6.2f} deg "
                    f"({dsym:5.2f} modulo the leg's symmetry) {'ok' if ok else 'OFF'}"
                )


#: The baseline of ``predicted``: the pose estimator as it is on main when this bench was
#: written (commit of the branch point), imported from git as its own package.
BASELINE = "db1a9e2"


def _baseline_package(commit: str, tmp: Path):
    """``recognizers/pose`` at ``commit`` as an importable package ``pose_baseline`` (its
    imports are relative, so it runs beside the current one)."""
    import importlib
    import io
    import tarfile

    data = subprocess.run(
        ["git", "archive", commit, "recognizers/pose"], check=True, capture_output=True
    ).stdout
    with tarfile.open(fileobj=io.BytesIO(data)) as tar:
        tar.extractall(tmp / "baseline", filter="data")
    (tmp / "baseline" / "recognizers" / "pose").rename(tmp / "baseline" / "pose_baseline")
    sys.path.insert(0, str(tmp / "baseline"))
    return importlib.import_module("pose_baseline.pipeline"), importlib.import_module(
        "pose_baseline.estimate"
    )


def _holes(plan: dict, built: dict) -> tuple[int, int, list[float]]:
    """Each assembled leg of ``built`` matched to the true plan's assembled legs (least total
    distance; the legs are alike, so their numbers are not compared): (legs within 1 cm,
    true assembled legs, the distances in cm)."""
    from scipy.optimize import linear_sum_assignment

    from foonkit.geometry import pose_to_matrix
    from foonkit.schema.common import Pose

    true = [pose_to_matrix(Pose.model_validate(p))[:3, 3] for _, p in _legs(plan)]
    got = [pose_to_matrix(Pose.model_validate(p))[:3, 3] for _, p in _legs(built)]
    if not true or not got:
        return 0, len(true), []
    cost = np.array([[np.linalg.norm(t - g) for t in true] for g in got])
    rows, cols = linear_sum_assignment(cost)
    d = sorted(round(100 * float(cost[r, c]), 2) for r, c in zip(rows, cols, strict=True))
    return sum(x <= 1.0 for x in d), len(true), d


def predicted(args) -> None:
    import torch
    from foonkit.recognizers.pose.estimate import Estimator
    from foonkit.recognizers.pose.objects import furniture_of_domain
    from foonkit.recognizers.pose.pipeline import estimate_recording
    from foonkit.recognizers.pose.recognizer import bundled_weights
    from foonkit.recognizers.pose.score import compare, recording_models, visible_instances

    from foonkit.io.detections import write_detections
    from foonkit.plugins import recognizer

    torch.set_num_threads(1)
    recs = [Path(r) for r in args.recording]
    if not recs:
        from foonkit.resources import example

        recs = [Path(example("ikea/demo"))]
    weights = Path(args.weights) if args.weights else bundled_weights()
    report: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        keep = Path(args.keep) if args.keep else tmp
        keep.mkdir(parents=True, exist_ok=True)
        base_pipeline, base_estimate = _baseline_package(args.baseline, tmp)
        base_weights = Path(args.baseline_weights) if args.baseline_weights else weights
        base_name = args.baseline + (f", {base_weights.name}" if args.baseline_weights else "")
        runs = {
            f"baseline ({base_name})": (
                base_pipeline.estimate_recording,
                base_estimate.Estimator(base_weights),
            ),
            "current": (estimate_recording, Estimator(weights)),
        }
        for rec in recs:
            truth = json.loads((rec / "annotations.json").read_text(encoding="utf-8"))
            models = recording_models(furniture_of_domain(truth.get("domain")))
            visible = visible_instances(rec)
            cpu = time.process_time()
            masks = recognizer("hfswin").recognize(rec)
            print(f"{rec.name}: hfswin {time.process_time() - cpu:.1f} s CPU", flush=True)
            for source in ("hfswin", "truth"):
                rows = {}
                for name, (run, est) in runs.items():
                    cpu = time.process_time()
                    out = run(
                        rec,
                        est,
                        detections=masks,
                        masks="detections" if source == "hfswin" else "truth",
                    )
                    cpu = time.process_time() - cpu
                    doc = out.model_dump(mode="json")
                    tag = "current" if name == "current" else "baseline"
                    det = keep / f"{rec.name}_{source}_{tag}.json"
                    write_detections(out, det)
                    scores = {k: v.row() for k, v in compare(doc, truth, models, visible).items()}
                    plan = det.with_suffix(".plan.json")
                    built = subprocess.run(
                        [sys.executable, "-m", "foonkit", "build", det, "-o", plan, "--overwrite"],
                        capture_output=True,
                        text=True,
                    )
                    if built.returncode == 0:
                        true_plan = json.loads((rec / "plan.json").read_text(encoding="utf-8"))
                        holes = _holes(true_plan, json.loads(plan.read_text(encoding="utf-8")))
                    else:
                        holes = (0, 0, [f"build failed: {built.stderr.strip()}"])
                    rows[name] = {"cpu_s": round(cpu, 1), "classes": scores, "holes": holes}
                    print(f"  {source} masks, {name}: pose {cpu:.1f} s CPU", flush=True)
                    for label, r in scores.items():
                        print(
                            f"    {label:<10} n {r['estimates']:>4}  median {r['median_cm']} cm"
                            f"  p90 {r['p90_cm']} cm  rot p90 {r['rot_p90_deg']} deg  "
                            f"turned over {r['turned_over']}  coverage {r['coverage_pct']} %"
                        )
                    print(
                        f"    build: {holes[0]} of {holes[1]} assembled legs within 1 cm of the "
                        f"true plan's ({holes[2]} cm)"
                    )
                base, cur = rows[next(iter(runs))], rows["current"]
                for label in cur["classes"]:
                    b, c = base["classes"][label], cur["classes"][label]
                    ratio = {
                        k: round(c[k] / b[k], 3) if b[k] else None
                        for k in ("median_cm", "p90_cm", "rot_p90_deg")
                        if b[k] is not None and c[k] is not None
                    }
                    print(f"    ratio current / baseline, {label}: {ratio}")
                report.setdefault(rec.name, {})[source] = rows
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2), encoding="utf-8")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="what", required=True)
    a = sub.add_parser("accuracy")
    a.add_argument("--data", required=True)
    a.add_argument("--split", default="all")
    a.add_argument("--model", action="append", required=True, help="NAME=FILE")
    a.add_argument("--every", type=int, default=1)
    a.add_argument("--json")
    a.add_argument("--icp", default="10,0", help="ICP iterations to score, comma-separated")
    a.add_argument("--masks", default="truth", help="truth, or a recognizer (hfswin)")
    s = sub.add_parser("speed")
    s.add_argument("--repeat", type=int, default=6)
    b = sub.add_parser("build")
    b.add_argument("--seed", type=int, default=777)
    b.add_argument("--weights")
    b.add_argument("--keep", help="folder to keep the recording, detections and plan in")
    p = sub.add_parser("predicted")
    p.add_argument("recording", nargs="*", help="recordings (default: the bundled demo)")
    p.add_argument("--baseline", default=BASELINE, help="commit of the baseline estimator")
    p.add_argument("--weights", help="pose model (default: the bundled one)")
    p.add_argument(
        "--baseline-weights", help="the baseline's pose model (default: the one of --weights)"
    )
    p.add_argument("--keep", help="folder to keep the detections in")
    p.add_argument("--json", help="write the scores here")
    args = parser.parse_args()
    what = {"accuracy": accuracy, "speed": speed, "build": build, "predicted": predicted}
    what[args.what](args)


if __name__ == "__main__":
    main()
