"""Action recognition metrics exactly as the IKEA ASM protocol (``action/evaluation/evaluate.py``).

* top-1 / top-3: frame accuracy per video over all frames (NA included), averaged over videos;
* macro recall: balanced accuracy per video (recall averaged over the classes present in that
  video's ground truth, as ``sklearn.metrics.balanced_accuracy_score``), averaged over videos;
* mAP: ActivityNet untrimmed video classification. Ground truth = the set of (video, label)
  pairs of the ground-truth segments; each predicted segment (a run of the per-frame argmax) is
  scored by its label's mean probability; per class, predictions ranked by score, the first
  one per video with that label is a true positive, the rest false positives; VOC-2011
  interpolated AP; mean over the ground-truth classes.

Official quirks, on by default (``official=True``), off for a plain evaluation:

* ground truth is rasterised with ``labels[start:end]`` on inclusive segments, so the last
  frame of every segment (and every one-frame segment) counts as NA;
* one-frame runs are not segments (the official run finder drops them), for ground truth and
  predictions alike, and a predicted segment's score averages its frames but the last.

All values are percentages. Frames beyond the predictions count as wrong; frames beyond the
ground truth are NA.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..schema.track import Track


def track_segments(track: Track) -> list[tuple[str, int, int]]:
    """(label, start, end inclusive) of each run of a track's labels (ground truth form)."""
    starts, ends, lab = track.runs()
    return [
        (track.labels[int(c)], int(s), int(e)) for s, e, c in zip(starts, ends, lab, strict=True)
    ]


def rasterise(segments, n_frames: int, index: dict[str, int], official: bool = True) -> np.ndarray:
    """Per-frame class index (0 = NA) from (label, start, end inclusive) segments."""
    out = np.zeros(n_frames, dtype=np.int64)
    for label, start, end, *_ in segments:
        stop = end if official else end + 1
        out[start:stop] = index[label]
    return out


@dataclass
class FramePrediction:
    top1: np.ndarray  #: (T,) class index, -1 = no prediction
    top3: np.ndarray  #: (T, 3) class indices, -1 = none
    segments: list[tuple[int, float]]  #: (class index, score) of each predicted segment


def frame_prediction(
    track: Track, index: dict[str, int], n_frames: int, official: bool
) -> FramePrediction:
    """Rasterise a track's predictions onto ``n_frames`` frames in the metric's class order."""
    remap = np.array([index.get(label, -1) for label in track.labels])
    top1 = np.full(n_frames, -1, dtype=np.int64)
    top3 = np.full((n_frames, 3), -1, dtype=np.int64)
    segments = []
    if track.frame_probs is not None:
        P = track.frame_probs
        idx = track.frame_index
        inside = idx < n_frames
        order = np.argsort(-P, axis=1, kind="stable")[:, :3]
        top1[idx[inside]] = remap[order[inside, 0]]
        top3[idx[inside], : order.shape[1]] = remap[order[inside]]
        arg = order[:, 0]
        cut = np.flatnonzero(np.diff(arg)) + 1
        first = np.concatenate(([0], cut))
        last = np.concatenate((cut - 1, [len(arg) - 1]))
        for a, b in zip(first, last, strict=False):
            if official and b == a:
                continue
            stop = b if official else b + 1
            segments.append((int(remap[arg[a]]), float(np.mean(P[a:stop, arg[a]]))))
        return FramePrediction(top1, top3, segments)
    starts, ends, lab = track.runs()
    for r, (s, e, c) in enumerate(zip(starts, ends, lab, strict=False)):
        s, e = int(s), int(min(e, n_frames - 1))
        if s <= e:
            top1[s : e + 1] = remap[c]
            if track.probs is not None:
                order = np.argsort(-track.probs[r], kind="stable")[:3]
                top3[s : e + 1, : len(order)] = remap[order]
            else:
                top3[s : e + 1, 0] = remap[c]
        if official and ends[r] == starts[r]:
            continue
        score = float(track.probs[r, c]) if track.probs is not None else 1.0
        segments.append((int(remap[c]), score))
    return FramePrediction(top1, top3, segments)


def interpolated_ap(prec: np.ndarray, rec: np.ndarray) -> float:
    """VOC 2011 interpolated average precision."""
    mprec = np.concatenate(([0.0], prec, [0.0]))
    mrec = np.concatenate(([0.0], rec, [1.0]))
    mprec = np.maximum.accumulate(mprec[::-1])[::-1]
    idx = np.flatnonzero(mrec[1:] != mrec[:-1]) + 1
    return float(np.sum((mrec[idx] - mrec[idx - 1]) * mprec[idx]))


def classification_map(
    gt_pairs: dict[str, set[int]], preds: dict[str, list[tuple[int, float]]]
) -> tuple[float, dict[int, float]]:
    """ActivityNet untrimmed classification mAP (fraction) and AP per class."""
    classes = sorted({c for labels in gt_pairs.values() for c in labels})
    aps = {}
    for c in classes:
        videos_with = {v for v, labels in gt_pairs.items() if c in labels}
        scored = [(score, v) for v, segs in preds.items() for cc, score in segs if cc == c]
        if not videos_with:
            continue
        scored.sort(key=lambda x: -x[0])
        hit = set()
        tp = np.zeros(len(scored))
        for i, (_, v) in enumerate(scored):
            if v in videos_with and v not in hit:
                tp[i] = 1
                hit.add(v)
        fp = 1 - tp
        tpc, fpc = np.cumsum(tp), np.cumsum(fp)
        rec = tpc / len(videos_with)
        prec = tpc / np.maximum(tpc + fpc, 1e-12)
        aps[c] = interpolated_ap(prec, rec)
    return (float(np.mean(list(aps.values()))) if aps else 0.0), aps


def action_metrics(
    gt: dict[str, list],
    pred: dict[str, Track],
    classes: list[str],
    *,
    official: bool = True,
    n_frames: dict[str, int] | None = None,
) -> dict:
    """top1, top3, macro_recall, mAP (percent) and per-video rows.

    ``gt``: {video: [(label, start, end inclusive), ...]}; ``pred``: {video: Track}. Videos are
    those of the ground truth; a video without predictions is an error.
    """
    if not gt:
        raise InputError("the ground truth holds no videos")
    missing = [v for v in gt if v not in pred]
    if missing:
        raise InputError(
            f"{len(missing)} ground-truth video(s) have no predictions, e.g. {missing[0]!r}"
        )
    index = {label: i for i, label in enumerate(classes)}
    for video, segs in gt.items():
        for label, *_ in segs:
            if label not in index:
                raise InputError(
                    f"video {video!r}: ground-truth label {label!r} is not a known class"
                )
    rows = []
    gt_pairs: dict[str, set[int]] = {}
    pred_segs: dict[str, list] = {}
    for video, segs in gt.items():
        track = pred[video]
        pstarts, pends, _ = track.runs()
        gt_end = max((s[2] for s in segs), default=-1)
        pr_end = int(pends.max()) if len(pends) else -1
        if track.frame_index is not None and len(track.frame_index):
            pr_end = int(track.frame_index.max())
        T = (n_frames or {}).get(video) or max(gt_end, pr_end) + 1
        truth = rasterise(segs, T, index, official)
        fp = frame_prediction(track, index, T, official)
        acc1 = float(np.mean(fp.top1 == truth))
        acc3 = float(np.mean(np.any(fp.top3 == truth[:, None], axis=1)))
        present = np.unique(truth)
        recalls = [float(np.mean(fp.top1[truth == c] == c)) for c in present]
        macro = float(np.mean(recalls))
        rows.append(
            {
                "video": video,
                "frames": int(T),
                "top1": 100 * acc1,
                "top3": 100 * acc3,
                "macro_recall": 100 * macro,
            }
        )
        gt_pairs[video] = {index[s[0]] for s in segs if not (official and s[1] == s[2])}
        pred_segs[video] = [(c, sc) for c, sc in fp.segments if c >= 0]
    mean_ap, _ = classification_map(gt_pairs, pred_segs)
    return {
        "top1": float(np.mean([r["top1"] for r in rows])),
        "top3": float(np.mean([r["top3"] for r in rows])),
        "macro_recall": float(np.mean([r["macro_recall"] for r in rows])),
        "mAP": 100 * mean_ap,
        "official": official,
        "videos": rows,
    }
