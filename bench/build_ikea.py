"""Benchmark: plans for the 117 IKEA ASM test videos, naive (the paper's method) vs decoded.

Builds the ground-truth plans from ``gt_segments_test_derived.json``, then plans from the
released P3D and C3D predictions with ``--decode none`` (baseline: per-frame argmax,
minimum-duration filter, merged repeats) and ``--decode viterbi``, and prints unit F1 and
segmental edit score against the ground-truth plans, the domain-check errors, and build speed
on the segment form (the CSV runs) and on per-frame scores (each run expanded to its frames).
The speed columns "x naive" are decoded / naive frames/s measured in the same run. The
decoder's compiled kernels (numba, when installed) are loaded or compiled once before timing,
on one video per domain; that one-off cost is printed separately.

    .venv/bin/python bench/build_ikea.py [--data ../shared/data/ikea_asm] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from foonkit.check.domain import check_plan_against_domain
from foonkit.decode.build import build_plan
from foonkit.decode.params import DecodeParams
from foonkit.domains import domain_for_video, load_domain
from foonkit.io.ikea_asm import ACTION_CLASSES, read_ikea, segments_from_json
from foonkit.metrics.actions import action_metrics
from foonkit.metrics.plans import edit_score, unit_prf, unit_sequence
from foonkit.schema.track import Track

HERE = Path(__file__).resolve().parent
DEFAULT_DATA = HERE.parent.parent / "shared" / "data" / "ikea_asm"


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


def build_all(tracks, mode, params):
    t0 = time.perf_counter()
    plans = {
        v: build_plan(t, load_domain(domain_for_video(v)), decode_mode=mode, params=params).plan
        for v, t in tracks.items()
    }
    return plans, time.perf_counter() - t0


def warm_up(tracks, params):
    """Load (or compile, on a first run) the decoder's kernels: one small video per domain."""
    t0 = time.perf_counter()
    first = {}
    for v, t in tracks.items():
        first.setdefault(domain_for_video(v), (v, t))
    for dom, (_, t) in first.items():
        build_plan(t, load_domain(dom), decode_mode="viterbi", params=params)
    return time.perf_counter() - t0


def score(ref, plans):
    f1 = np.mean([unit_prf(ref[v], p)["unit_f1"] for v, p in plans.items()])
    ed = np.mean([edit_score(unit_sequence(ref[v]), unit_sequence(p)) for v, p in plans.items()])
    errors = sum(
        sum(d.is_error for d in check_plan_against_domain(p, load_domain(domain_for_video(v))))
        for v, p in plans.items()
    )
    return float(f1), float(ed), int(errors)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=DEFAULT_DATA)
    ap.add_argument("--json", type=Path, default=None, help="also write the results here")
    ap.add_argument("--models", default="p3d,c3d")
    args = ap.parse_args()
    params = DecodeParams()
    gt_path = args.data / "gt_segments_test_derived.json"
    gt_tracks = read_ikea(gt_path)
    ref, t_gt = build_all(gt_tracks, "none", params)
    gt_frames = sum(t.frame_count for t in gt_tracks.values())
    gt_errors = score(ref, ref)[2]
    gt_segs = segments_from_json(json.loads(gt_path.read_text()), str(gt_path))
    rows, results = (
        [],
        {
            "params": params.__dict__,
            "ground_truth": {
                "videos": len(ref),
                "frames": gt_frames,
                "domain_errors": gt_errors,
                "build_s": t_gt,
            },
        },
    )
    for model in args.models.split(","):
        path = args.data / "predictions" / f"{model}_rgb_top__segments_pred.csv.gz"
        t0 = time.perf_counter()
        tracks = read_ikea(path)
        t_parse = time.perf_counter() - t0
        frames = sum(t.frame_count for t in tracks.values())
        acts = action_metrics(gt_segs, tracks, ACTION_CLASSES)
        t_warm = warm_up(tracks, params)
        naive, t_naive = build_all(tracks, "none", params)
        decoded, t_dec = build_all(tracks, "viterbi", params)
        frame_tracks = {v: per_frame(t) for v, t in tracks.items()}
        _, t_dec_frames = build_all(frame_tracks, "viterbi", params)
        _, t_naive_frames = build_all(frame_tracks, "none", params)
        n_f1, n_ed, n_err = score(ref, naive)
        d_f1, d_ed, d_err = score(ref, decoded)
        results[model] = {
            "frames": frames,
            "parse_s": t_parse,
            "warm_up_s": t_warm,
            "actions": {k: acts[k] for k in ("top1", "top3", "macro_recall", "mAP")},
            "naive": {
                "unit_f1": n_f1,
                "edit_score": n_ed,
                "domain_errors": n_err,
                "fps_segments": frames / t_naive,
                "fps_frames": frames / t_naive_frames,
            },
            "decoded": {
                "unit_f1": d_f1,
                "edit_score": d_ed,
                "domain_errors": d_err,
                "fps_segments": frames / t_dec,
                "fps_frames": frames / t_dec_frames,
            },
        }
        rows.append(
            (
                model.upper(),
                "naive (paper)",
                n_f1,
                n_ed,
                n_err,
                frames / t_naive,
                frames / t_naive_frames,
                None,
                None,
            )
        )
        rows.append(
            (
                model.upper(),
                "decoded",
                d_f1,
                d_ed,
                d_err,
                frames / t_dec,
                frames / t_dec_frames,
                d_f1 - n_f1,
                (t_naive / t_dec, t_naive_frames / t_dec_frames),
            )
        )
    print(
        f"ground truth: {len(ref)} plans from {gt_frames} frames, {gt_errors} domain errors, "
        f"built in {t_gt:.2f} s"
    )
    print(
        f"{'model':<6}{'build':<15}{'unit F1':>8}{'edit':>7}{'errors':>8}{'frames/s seg':>14}"
        f"{'frames/s frame':>16}{'F1 - naive':>12}{'x naive seg/frame':>19}"
    )
    for m, b, f1, ed, err, fs, ff, gain, ratio in rows:
        g = "" if gain is None else f"{gain:+.3f}"
        r = "" if ratio is None else f"{ratio[0]:.2f} / {ratio[1]:.2f}"
        print(f"{m:<6}{b:<15}{f1:>8.3f}{ed:>7.3f}{err:>8d}{fs:>14.3g}{ff:>16.3g}{g:>12}{r:>19}")
    for model in args.models.split(","):
        warm = results[model]["warm_up_s"]
        print(
            f"{model.upper()} decoder warm-up (kernel load/compile, not in frames/s): {warm:.2f} s"
        )
    for model in args.models.split(","):
        a = results[model]["actions"]
        print(
            f"{model.upper()} action metrics (official protocol): top-1 {a['top1']:.2f}, "
            f"top-3 {a['top3']:.2f}, "
            f"macro recall {a['macro_recall']:.2f}, mAP {a['mAP']:.2f}"
        )
    if args.json:
        args.json.write_text(json.dumps(results, indent=2, sort_keys=True) + "\n")


if __name__ == "__main__":
    main()
