"""Pose estimation: the paper's network against the DenseFusion ablation, speed of the small
and full configs, and the assembled leg poses a recording gives through ``foonkit build``.

Baseline: the DenseFusion ablation (``densefusion`` config: PointNet geometry, one-way
fusion), trained the same way (data, epochs, seed) and scored in the same run; the bench
prints the ratio of the paper's network to it.

``.venv/bin/python bench/pose.py accuracy --data /work/data-pose/test --model small=FILE
--model densefusion=FILE [--every 2]``: ADD-S AUC, < 1/2/5 cm, ADD AUC per model, with and
without the ICP refinement, and the inference time per frame.

``.venv/bin/python bench/pose.py speed``: inference frames/s (5 parts a frame) and training
step time of the small and full configs on random inputs of their sizes.

``.venv/bin/python bench/pose.py build --seed 777 --weights FILE``: a new side-table
recording (``foonkit synth --seed S --fps 8 --duration-scale 0.6``), ``recognize -r
annotations --pose --masks truth`` (the oracle's actions, the estimated poses), ``build``,
and each leg's assembled pose relative to the table top against the true plan (position cm,
rotation degrees; also modulo the leg's symmetries), with the time of the pose step.

``.venv/bin/python bench/pose.py predicted [REC ...] [--hfswin FILE ...] [--detections FILE]``:
the main job's chain on a recording (default the bundled demo): ``recognize -r hfswin`` (or
its saved output, ``--hfswin``), the pose estimator on its predicted masks, then ``build``.
Scored against the recording's annotations.json (:mod:`foonkit.recognizers.pose.score`): per
class the share of estimates within 1/2/5 cm (and 5 degrees under symmetry) of the same
instance and of any instance, identity swaps per track, missing and far estimates, the top's
representative; then each assembled leg's pose relative to the top against the true plan's
holes. ``--detections`` scores a saved output instead of running anything. The pose step's
CPU time is printed.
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


def accuracy(args) -> None:
    from foonkit.recognizers.pose.evaluate import evaluate

    rows = {}
    for spec in args.model:
        name, path = spec.split("=", 1)
        for refine in [int(v) for v in args.icp.split(",")]:
            started = time.perf_counter()
            r = evaluate(
                Path(args.data),
                split=args.split,
                weights=Path(path),
                refine=refine,
                stride=args.every,
            )
            r["wall_s"] = round(time.perf_counter() - started, 1)
            rows[(name, r["refine"])] = r
            print(
                f"{name:<12} ICP {r['refine']:>2}: ADD-S AUC {r['adds_auc']:6.2f}  "
                f"<1cm {r['adds_lt_1cm']:6.2f}  <2cm {r['adds_lt_2cm']:6.2f}  "
                f"<5cm {r['adds_lt_5cm']:6.2f}  ADD AUC {r['add_auc']:6.2f}  "
                f"ADD(sym) AUC {r['add_sym_auc']:6.2f}  n {r['count']}  "
                f"{1000 * r['seconds_per_frame']:.0f} ms/frame",
                flush=True,
            )
            for c in r["classes"]:
                print(
                    f"    {c['object']:<22} ADD-S AUC {c['adds_auc']:6.2f}  <1cm "
                    f"{c['adds_lt_1cm']:6.2f}  <2cm {c['adds_lt_2cm']:6.2f}  n {c['count']}"
                )
    names = [s.split("=", 1)[0] for s in args.model]
    if "densefusion" in names and len(names) > 1:
        for other in names:
            if other == "densefusion":
                continue
            for refine in sorted({k[1] for k in rows}):
                a, b = rows.get((other, refine)), rows.get(("densefusion", refine))
                if a and b:
                    print(
                        f"ratio {other} / densefusion (ICP {refine}): ADD-S AUC "
                        f"{a['adds_auc'] / b['adds_auc']:.3f}, <1cm "
                        f"{a['adds_lt_1cm'] / max(b['adds_lt_1cm'], 1e-9):.3f}"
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


def _score_models(furniture: str) -> dict:
    """Class label -> (bounding-box centre, symmetries) of a bundled furniture's parts."""
    from foonkit.recognizers.pose.objects import furniture_models

    out = {}
    for m in furniture_models(furniture).values():
        out.setdefault(m.label, ((m.points.min(0) + m.points.max(0)) / 2, m.symmetries))
    return out


def _visible(rec_path: Path, min_pixels: int = 24) -> dict[int, set[str]] | None:
    """Frame -> part ids with at least ``min_pixels`` depth pixels in the true instance masks."""
    from foonkit.io.recording import Recording

    rec = Recording(rec_path)
    if not rec.has_instances:
        return None
    parts = rec.instance_parts()
    out = {}
    for i in range(len(rec)):
        ids = rec.instance_mask(i)[rec.depth_raw(i) > 0]
        counts = np.bincount(ids.ravel(), minlength=256)
        out[i] = {parts[k] for k in parts if counts[k] >= min_pixels}
    return out


def _holes(plan: dict, built: dict) -> list[str]:
    """Each assembled leg of ``built`` against the true plan's assembled legs (any matching,
    one leg a hole): lines to print, the last one the verdict."""
    from scipy.optimize import linear_sum_assignment

    from foonkit.geometry import pose_to_matrix
    from foonkit.schema.common import Pose

    true = [pose_to_matrix(Pose.model_validate(p))[:3, 3] for _, p in _legs(plan)]
    got = [(k, pose_to_matrix(Pose.model_validate(p))[:3, 3]) for k, p in _legs(built)]
    if not true or not got:
        return [f"true plan {len(true)} assembled legs, built plan {len(got)}: nothing to compare"]
    cost = np.array([[np.linalg.norm(t - g) for t in true] for _, g in got])
    rows, cols = linear_sum_assignment(cost)
    lines, ok = [], 0
    for r, c in zip(rows, cols, strict=True):
        d = 100 * cost[r, c]
        ok += d <= 1.0
        lines.append(f"  leg#{got[r][0]} -> true hole {c + 1}: {d:6.2f} cm")
    for r in sorted(set(range(len(got))) - set(rows)):
        lines.append(f"  leg#{got[r][0]}: no hole left (nearest {100 * cost[r].min():.2f} cm)")
    lines.append(
        f"holes: {ok} of {len(true)} true holes have a leg within 1 cm "
        f"({len(got)} legs assembled in the built plan)"
    )
    return lines


def _print_scores(scores: dict) -> None:
    for label, r in scores["classes"].items():
        print(
            f"  {label:<10} n {r['estimates']:>4}  tracks {r['tracks']}/{r['true_parts']}  "
            f"same <1/2/5 cm {r['same_1cm']:6.2f} {r['same_2cm']:6.2f} {r['same_5cm']:6.2f}  "
            f"any {r['any_1cm']:6.2f} {r['any_2cm']:6.2f} {r['any_5cm']:6.2f}  "
            f"same 2cm+5deg(sym) {r['same_2cm_5deg']:6.2f}"
        )
        print(
            f"  {'':<10} median {r['any_median_cm']} cm, p90 {r['any_p90_cm']} cm  "
            f"far (>10 cm from all) {r['far']} ({r['far_pct']} %)  missing {r['missing']}"
            f"/{r['visible']} visible ({r['missing_pct']} %)  swaps {r['swaps_total']} "
            + " ".join(f"{k}:{v['swaps']}->{v['matched']}" for k, v in r["swaps"].items())
        )
        if "same_representative" in r:
            print(
                f"  {'':<10} same representative {r['same_representative']:6.2f} %, "
                f"2 cm + 5 deg exact {r['same_2cm_5deg_exact']:6.2f} %"
            )


def predicted(args) -> None:
    from foonkit.recognizers.pose.objects import furniture_of_domain
    from foonkit.recognizers.pose.recognizer import PoseRecognizer
    from foonkit.recognizers.pose.score import score_detections

    from foonkit.check.load import load_document
    from foonkit.io.detections import write_detections
    from foonkit.resources import example

    fk = [sys.executable, "-m", "foonkit"]
    recs = [Path(r) for r in args.recording] or [Path(example("ikea/demo"))]
    saved = list(args.hfswin or [])
    report = {}
    with tempfile.TemporaryDirectory() as tmp:
        out_dir = Path(args.keep or tmp)
        out_dir.mkdir(parents=True, exist_ok=True)
        for n, rec in enumerate(recs):
            name = rec.name
            det = out_dir / f"{name}_pose.json"
            if args.detections:
                det = Path(args.detections)
            else:
                hf = Path(saved[n]) if n < len(saved) else out_dir / f"{name}_hfswin.json"
                if not hf.is_file():
                    cpu = time.process_time()
                    subprocess.run([*fk, "recognize", rec, "-r", "hfswin", "-o", hf], check=True)
                    print(f"{name}: hfswin {time.process_time() - cpu:.1f} s CPU")
                dets = load_document(hf, "detections")
                wall, cpu = time.perf_counter(), time.process_time()
                out = PoseRecognizer(weights=args.weights).recognize(rec, detections=dets)
                cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
                write_detections(out, det)
                print(f"{name}: pose {cpu:.1f} s CPU ({wall:.1f} s wall), {len(out.frames)} frames")
            doc = json.loads(det.read_text())
            truth = json.loads((rec / "annotations.json").read_text())
            furniture = furniture_of_domain(truth.get("domain"))
            scores = score_detections(doc, truth, _score_models(furniture), _visible(rec))
            print(f"{name}: {det}")
            _print_scores(scores)
            plan = out_dir / f"{name}_plan.json"
            subprocess.run(
                [*fk, "build", det, "-o", plan, "--overwrite"],
                check=True,
                stdout=subprocess.DEVNULL,
            )
            lines = _holes(
                json.loads((rec / "plan.json").read_text()), json.loads(plan.read_text())
            )
            print("\n".join(lines))
            scores["holes"] = lines
            report[name] = scores
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2))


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
    s = sub.add_parser("speed")
    s.add_argument("--repeat", type=int, default=6)
    b = sub.add_parser("build")
    b.add_argument("--seed", type=int, default=777)
    b.add_argument("--weights")
    b.add_argument("--keep", help="folder to keep the recording, detections and plan in")
    p = sub.add_parser("predicted")
    p.add_argument("recording", nargs="*", help="recordings (default: the bundled demo)")
    p.add_argument("--hfswin", action="append", help="saved hfswin detections, one a recording")
    p.add_argument("--detections", help="score these pose detections instead of running")
    p.add_argument("--weights", help="pose model (default: the bundled one)")
    p.add_argument("--keep", help="folder to keep detections and plans in")
    p.add_argument("--json", help="write the scores here")
    args = parser.parse_args()
    what = {"accuracy": accuracy, "speed": speed, "build": build, "predicted": predicted}
    what[args.what](args)


if __name__ == "__main__":
    main()
