"""Benchmark: plans for the 117 IKEA ASM test videos, naive (the paper's method) vs decoded.

Builds the ground-truth plans from ``gt_segments_test_derived.json``, then plans from the
released P3D and C3D predictions with ``--decode none`` (baseline: per-frame argmax,
minimum-duration filter, merged repeats), the decoder without priors (the default),
``--robust`` (goal prior and calibrated background, chosen on C3D) and ``--robust`` with
duration models learned from the ground truth of *other* videos (5-fold cross-validation by
video). Prints unit F1 and segmental edit score against the ground-truth plans, the domain-check
errors, how many plans reach their domain's goal, and build speed in frames per CPU-second on
the segment form (the CSV runs) and on per-frame scores (each run expanded to its frames).
"x naive" is decoded / naive speed measured in the same run. The decoder's compiled kernels
(numba, when installed) are loaded or compiled once before timing, on one video per domain;
that cost is printed apart.

``--stress`` degrades the predictions the way weak recognizers fail (``foonkit.decode.degrade``:
action runs replaced by background, labels confused within a part's actions, runs split by a
background gap) at several strengths and tabulates naive, decoded and robust builds.
``--calibrate`` reruns the sweeps on C3D that chose the robust parameters (one parameter at a
time around the chosen values).

    .venv/bin/python bench/build_ikea.py [--data ../shared/data/ikea_asm] [--json out.json]
        [--stress [--seeds 2]] [--calibrate]
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from foonkit.check.domain import check_plan_against_domain
from foonkit.check.goal import reaches_goal
from foonkit.decode.build import build_plan
from foonkit.decode.degrade import degrade
from foonkit.decode.durations import fit_durations, folds_by_video
from foonkit.decode.params import DecodeParams
from foonkit.domains import domain_for_video, load_domain
from foonkit.io.ikea_asm import ACTION_CLASSES, read_ikea, segments_from_json
from foonkit.metrics.actions import action_metrics
from foonkit.metrics.plans import edit_score, unit_prf, unit_sequence
from foonkit.schema.track import Track

HERE = Path(__file__).resolve().parent
DEFAULT_DATA = HERE.parent.parent / "shared" / "data" / "ikea_asm"
STRESS = [("background", f) for f in (0.1, 0.2, 0.3, 0.4, 0.5)]
STRESS += [("confusion", f) for f in (0.2, 0.4)] + [("split", f) for f in (0.2, 0.4)]


def per_frame(track: Track) -> Track:
    """The same evidence as per-frame scores: every frame carries its run's mean distribution."""
    n = track.ends - track.starts + 1
    probs = np.repeat(track.probs, n, axis=0)
    index = np.concatenate(
        [np.arange(s, e + 1) for s, e in zip(track.starts, track.ends, strict=False)]
    )
    return Track(
        video=track.video,
        labels=track.labels,
        frame_index=index,
        frame_probs=probs,
        fps=track.fps,
        source=track.source,
    )


def build_all(tracks, mode, params, durations=None):
    """Plans of every video and the CPU seconds it took (process time: on a shared machine
    wall-clock time measures the other jobs too). ``durations``: video -> duration model."""
    t0 = time.process_time()
    plans = {}
    for v, t in tracks.items():
        p = params if durations is None else replace(params, durations=durations[v])
        plans[v] = build_plan(t, load_domain(domain_for_video(v)), decode_mode=mode, params=p).plan
    return plans, time.process_time() - t0


def warm_up(tracks, params):
    """Load (or compile, on a first run) the decoder's kernels: one small video per domain."""
    t0 = time.process_time()
    first = {}
    for v, t in tracks.items():
        first.setdefault(domain_for_video(v), (v, t))
    for dom, (_, t) in first.items():
        build_plan(t, load_domain(dom), decode_mode="viterbi", params=params)
    return time.process_time() - t0


def score(ref, plans):
    """Mean unit F1, mean edit score, domain errors, plans that reach their goal."""
    f1 = np.mean([unit_prf(ref[v], p)["unit_f1"] for v, p in plans.items()])
    ed = np.mean([edit_score(unit_sequence(ref[v]), unit_sequence(p)) for v, p in plans.items()])
    errors = goals = 0
    for v, p in plans.items():
        domain = load_domain(domain_for_video(v))
        errors += sum(d.is_error for d in check_plan_against_domain(p, domain))
        goals += bool(reaches_goal(p, domain))
    return float(f1), float(ed), int(errors), int(goals)


def cv_durations(gt_tracks, k=5, seed=0):
    """video -> a duration model fitted on the ground truth of the other folds' videos."""
    out = {}
    for fold in folds_by_video(gt_tracks, k, seed):
        held = set(fold)
        model = fit_durations([t for v, t in gt_tracks.items() if v not in held])
        out.update({v: model for v in fold})
    return out


def main_table(args, ref, gt_tracks, gt_segs, results):
    plain, robust = DecodeParams(), DecodeParams.robust()
    durations = cv_durations(gt_tracks)
    rows = []
    for model in args.models.split(","):
        path = args.data / "predictions" / f"{model}_rgb_top__segments_pred.csv.gz"
        t0 = time.perf_counter()
        tracks = read_ikea(path)
        t_parse = time.perf_counter() - t0
        frames = sum(t.frame_count for t in tracks.values())
        acts = action_metrics(gt_segs, tracks, ACTION_CLASSES)
        t_warm = warm_up(tracks, plain) + warm_up(tracks, robust)
        frame_tracks = {v: per_frame(t) for v, t in tracks.items()}
        builds = [
            ("naive (paper)", "none", plain, None),
            ("decoded", "viterbi", plain, None),
            ("decoded --robust", "viterbi", robust, None),
            ("robust + durations (CV)", "viterbi", robust, durations),
        ]
        entry = {"frames": frames, "parse_s": t_parse, "warm_up_s": t_warm}
        entry["actions"] = {k: acts[k] for k in ("top1", "top3", "macro_recall", "mAP")}
        speed = {}
        for name, mode, params, dur in builds:
            plans, t_seg = build_all(tracks, mode, params, dur)
            f1, ed, err, goals = score(ref, plans)
            t_frame = None
            if dur is None:
                _, t_frame = build_all(frame_tracks, mode, params)
            speed[name] = (t_seg, t_frame)
            entry[name] = {
                "unit_f1": f1,
                "edit_score": ed,
                "domain_errors": err,
                "reach_goal": goals,
                "frames_per_cpu_s_segments": frames / t_seg,
                "frames_per_cpu_s_frames": None if t_frame is None else frames / t_frame,
            }
            rows.append((model.upper(), name, f1, ed, err, goals, frames, t_seg, t_frame))
        results[model] = entry
        results[model]["speed_vs_naive"] = {
            name: (
                speed["naive (paper)"][0] / s,
                None if f is None else speed["naive (paper)"][1] / f,
            )
            for name, (s, f) in speed.items()
        }
    print(
        f"{'model':<6}{'build':<25}{'unit F1':>8}{'edit':>7}{'errors':>7}{'goal':>6}"
        f"{'f/CPU-s seg':>13}{'f/CPU-s frame':>15}{'F1-naive':>9}{'x naive seg/frame':>19}"
    )
    naive_f1 = {}
    for m, b, f1, ed, err, goals, frames, ts, tf in rows:
        if b.startswith("naive"):
            naive_f1[m] = (f1, ts, tf)
        n_f1, n_ts, n_tf = naive_f1[m]
        gain = "" if b.startswith("naive") else f"{f1 - n_f1:+.3f}"
        ff = "" if tf is None else f"{frames / tf:.3g}"
        ratio = (
            ""
            if b.startswith("naive")
            else f"{n_ts / ts:.2f} / " + ("-" if tf is None else f"{n_tf / tf:.2f}")
        )
        print(
            f"{m:<6}{b:<25}{f1:>8.3f}{ed:>7.3f}{err:>7d}{goals:>6d}{frames / ts:>13.3g}"
            f"{ff:>15}{gain:>9}{ratio:>19}"
        )
    for model in args.models.split(","):
        print(
            f"{model.upper()} decoder warm-up (kernel load/compile, not in the speeds): "
            f"{results[model]['warm_up_s']:.2f} s"
        )
    for model in args.models.split(","):
        a = results[model]["actions"]
        print(
            f"{model.upper()} action metrics (official protocol): top-1 {a['top1']:.2f}, "
            f"top-3 {a['top3']:.2f}, macro recall {a['macro_recall']:.2f}, mAP {a['mAP']:.2f}"
        )


def stress(args, ref, results):
    """Naive, decoded and robust builds of degraded predictions, mean over seeds."""
    builds = [
        ("naive", "none", DecodeParams()),
        ("decoded", "viterbi", DecodeParams()),
        ("robust", "viterbi", DecodeParams.robust()),
    ]
    out = {}
    print(
        f"\nstress test (mean over {args.seeds} seed(s)): unit F1 / edit score; "
        "margins are robust - naive"
    )
    print(
        f"{'model':<6}{'degradation':<12}{'strength':>9}{'naive':>14}{'decoded':>14}"
        f"{'robust':>14}{'margin F1/edit':>16}{'errors':>7}"
    )
    for model in args.models.split(","):
        path = args.data / "predictions" / f"{model}_rgb_top__segments_pred.csv.gz"
        tracks = read_ikea(path)
        domains = {v: load_domain(domain_for_video(v)) for v in tracks}
        for kind, fraction in [("background", 0.0), *STRESS]:
            sums = {name: np.zeros(2) for name, _, _ in builds}
            errors = 0
            seeds = 1 if fraction == 0.0 else args.seeds
            for seed in range(seeds):
                rng = np.random.default_rng(seed)
                degraded = {
                    v: degrade(t, domains[v], kind, fraction, rng) for v, t in tracks.items()
                }
                for name, mode, params in builds:
                    plans, _ = build_all(degraded, mode, params)
                    f1, ed, err, _ = score(ref, plans)
                    sums[name] += (f1, ed)
                    if name != "naive":
                        errors += err
            mean = {name: s / seeds for name, s in sums.items()}
            margin = mean["robust"] - mean["naive"]
            label = "none" if fraction == 0.0 else kind
            out.setdefault(model, []).append(
                {
                    "degradation": label,
                    "strength": fraction,
                    **{f"{n}_unit_f1": float(m[0]) for n, m in mean.items()},
                    **{f"{n}_edit": float(m[1]) for n, m in mean.items()},
                    "decoded_domain_errors": errors,
                }
            )
            cells = "".join(f"{m[0]:.3f}/{m[1]:.3f}".rjust(14) for m in mean.values())
            print(
                f"{model.upper():<6}{label:<12}{fraction:>9.1f}{cells}"
                f"{margin[0]:>+9.3f}/{margin[1]:+.3f}{errors:>7d}"
            )
    results["stress"] = out
    met = all(
        r["robust_unit_f1"] - r["naive_unit_f1"] >= 0.10
        and r["robust_edit"] - r["naive_edit"] >= 0.05
        for rows in out.values()
        for r in rows
        if r["degradation"] in ("none", "background") and r["strength"] <= 0.4
    )
    print(
        "target (robust >= naive + 0.10 unit F1 and + 0.05 edit score up to 40 % of runs "
        f"replaced by background, both models): {'met' if met else 'NOT met'}"
    )


#: The sweeps that chose ``DecodeParams.robust()`` on C3D: one parameter at a time.
SWEEPS = {
    "background_weight": [1.0, 0.1, 0.03, 0.01, 0.003],
    "hide_rate": [0.0, 0.003, 0.01, 0.03, 0.1],
    "goal": ["off", "soft 100", "soft 300", "soft 1000", "hard"],
    "switch_penalty": [3.0, 15.0, 25.0, 40.0, 60.0, 100.0],
    "irregular_penalty": [100.0, 300.0, 1000.0],
    "split_frames": [None, 50],
}


def calibrate(args, ref, results):
    """C3D only: each parameter of the robust decoder swept with the others at their values."""
    tracks = read_ikea(args.data / "predictions" / "c3d_rgb_top__segments_pred.csv.gz")
    chosen = DecodeParams.robust()
    print("\ncalibration on C3D (P3D held out): unit F1 / edit score, one parameter at a time")
    out = []
    for name, values in SWEEPS.items():
        for value in values:
            if name == "goal":
                mode, _, weight = str(value).partition(" ")
                params = replace(chosen, goal=mode, goal_weight=float(weight or chosen.goal_weight))
            else:
                params = replace(chosen, **{name: value})
            plans, _ = build_all(tracks, "viterbi", params)
            f1, ed, err, goals = score(ref, plans)
            mark = " (chosen)" if params == chosen else ""
            print(f"  {name:<18} {str(value):<10} {f1:.3f} / {ed:.3f}  sum {f1 + ed:.3f}{mark}")
            out.append({"parameter": name, "value": value, "unit_f1": f1, "edit_score": ed})
    results["calibration_c3d"] = out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=DEFAULT_DATA)
    ap.add_argument("--json", type=Path, default=None, help="also write the results here")
    ap.add_argument("--models", default="p3d,c3d")
    ap.add_argument("--stress", action="store_true", help="also run the stress test")
    ap.add_argument("--seeds", type=int, default=2, help="stress test: seeds per strength")
    ap.add_argument("--calibrate", action="store_true", help="also rerun the C3D sweeps")
    args = ap.parse_args()
    gt_path = args.data / "gt_segments_test_derived.json"
    gt_tracks = read_ikea(gt_path)
    ref, t_gt = build_all(gt_tracks, "none", DecodeParams())
    gt_frames = sum(t.frame_count for t in gt_tracks.values())
    gt_errors = score(ref, ref)[2]
    gt_goals = score(ref, ref)[3]
    gt_segs = segments_from_json(json.loads(gt_path.read_text()), str(gt_path))
    results = {
        "params": {"decoded": DecodeParams().record(), "robust": DecodeParams.robust().record()},
        "ground_truth": {
            "videos": len(ref),
            "frames": gt_frames,
            "domain_errors": gt_errors,
            "reach_goal": gt_goals,
            "build_s": t_gt,
        },
    }
    print(
        f"ground truth: {len(ref)} plans from {gt_frames} frames, {gt_errors} domain errors, "
        f"{gt_goals} reach their goal, built in {t_gt:.2f} s"
    )
    main_table(args, ref, gt_tracks, gt_segs, results)
    if args.stress:
        stress(args, ref, results)
    if args.calibrate:
        calibrate(args, ref, results)
    if args.json:
        args.json.write_text(json.dumps(results, indent=2, sort_keys=True, default=str) + "\n")


if __name__ == "__main__":
    main()
