"""Scores of the poses a whole recording's detections carry against the recording's true poses:
what ``bench/pose.py predicted`` reports.

Per estimate (an object with a pose in a frame) the error to a true part is the distance of
the model centres (the centre of the mesh's bounding box does not move under the part's
symmetries) and the rotation angle, exactly and under the part's best symmetry. Each track
(detection id, ``leg#2``) is matched to one true part of its class for the whole recording
(the assignment that maximises the frames in which the track is within :data:`NEAR` of it):
"same" errors are to that part, "any" errors to the nearest true part of the class.

Also: identity swaps (a track whose nearest true part, among those within :data:`NEAR`,
changes), missing estimates (a visible true part with no estimate within :data:`NEAR` in a
frame, after a one-to-one matching per frame), far estimates (more than :data:`FAR` from every
true part of the class), and for symmetric parts the share of estimates whose representative
is the true one (exact rotation within 5 degrees).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from foonkit.geometry import pose_to_matrix

#: A track is "at" a true part within this distance of the centres (metres).
NEAR = 0.05
#: An estimate further than this from every true part of its class is impossible (metres).
FAR = 0.10
#: Rotation error accepted as right (degrees).
DEGREES = 5.0


def _angle(Ra: np.ndarray, Rb: np.ndarray) -> float:
    c = (np.trace(Ra.T @ Rb) - 1) / 2
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


@dataclass
class Error:
    centre: float  #: metres between the model centres
    rot_exact: float  #: degrees, no symmetry
    rot_sym: float  #: degrees, under the best symmetry


def pose_error(T_est: np.ndarray, T_true: np.ndarray, centre: np.ndarray, symmetries) -> Error:
    """Errors of ``T_est`` against ``T_true`` (both T_camera_part) for a model whose
    bounding-box centre is ``centre`` (part frame) and whose symmetries are ``symmetries``."""
    c_est = T_est[:3, :3] @ centre + T_est[:3, 3]
    c_true = T_true[:3, :3] @ centre + T_true[:3, 3]
    exact = _angle(T_est[:3, :3], T_true[:3, :3])
    sym = min(_angle(T_est[:3, :3] @ g[:3, :3], T_true[:3, :3]) for g in symmetries)
    return Error(float(np.linalg.norm(c_est - c_true)), exact, sym)


def _poses(frame: dict) -> dict[str, tuple[str, np.ndarray]]:
    from foonkit.schema.common import Pose

    out = {}
    for o in frame.get("objects", []):
        if o.get("pose") is None:
            continue
        key = o.get("id") or o["label"]
        out[key] = (o["label"], pose_to_matrix(Pose.model_validate(o["pose"])))
    return out


def score_detections(
    detections: dict,
    truth: dict,
    models: dict[str, tuple[np.ndarray, np.ndarray]],
    visible: dict[int, set[str]] | None = None,
) -> dict:
    """Scores of ``detections`` (a detections document as a dict) against ``truth`` (the
    recording's annotations.json as a dict). ``models``: class label -> (bounding-box centre,
    symmetries (G, 4, 4)). ``visible``: frame -> true part ids visible in it (for missing
    estimates; default: every true part of a frame)."""
    true_frames = {f["index"]: _poses(f) for f in truth["frames"]}
    est_frames = {f["index"]: _poses(f) for f in detections["frames"]}
    classes = sorted({lab for f in true_frames.values() for lab, _ in f.values()} & set(models))
    out: dict = {"classes": {}}
    for label in classes:
        centre, sym = models[label]
        true_ids = sorted(
            {k for f in true_frames.values() for k, (lab, _) in f.items() if lab == label}
        )
        tracks = sorted(
            {k for f in est_frames.values() for k, (lab, _) in f.items() if lab == label}
        )
        # errors of every estimate to every true part of the class
        errs: dict[tuple[int, str], dict[str, Error]] = {}
        for i, est in est_frames.items():
            tru = true_frames.get(i, {})
            for k, (lab, T) in est.items():
                if lab != label:
                    continue
                errs[(i, k)] = {
                    t: pose_error(T, tru[t][1], centre, sym) for t in true_ids if t in tru
                }
        # one true part per track: the matching that maximises the frames within NEAR
        near = np.zeros((len(tracks), len(true_ids)))
        for (_, k), e in errs.items():
            for t, err in e.items():
                if err.centre <= NEAR:
                    near[tracks.index(k), true_ids.index(t)] += 1
        rows, cols = linear_sum_assignment(-near) if near.size else ([], [])
        match = {tracks[r]: true_ids[c] for r, c in zip(rows, cols, strict=True)}
        same, any_, far = [], [], 0
        for (_, k), e in errs.items():
            if not e:
                continue
            s = e.get(match.get(k, ""))
            same.append(s)
            best = min(e.values(), key=lambda x: x.centre)
            any_.append(best)
            far += best.centre > FAR
        n = len(errs)

        def share(errors, metres, rotation: str | None = "rot_sym"):
            ok = [
                e is not None
                and e.centre <= metres
                and (rotation is None or getattr(e, rotation) <= DEGREES)
                for e in errors
            ]
            return round(100.0 * float(np.mean(ok)), 2) if ok else None

        row = {"estimates": n, "tracks": len(tracks), "true_parts": len(true_ids)}
        for cm in (1, 2, 5):
            row[f"same_{cm}cm"] = share(same, cm / 100, None)
            row[f"any_{cm}cm"] = share(any_, cm / 100, None)
        row["same_2cm_5deg"] = share(same, 0.02)
        row["any_2cm_5deg"] = share(any_, 0.02)
        row["same_5deg_sym"] = share(same, np.inf)
        if len(sym) > 1:
            row["same_2cm_5deg_exact"] = share(same, 0.02, "rot_exact")
            row["same_representative"] = share(same, np.inf, "rot_exact")
        row["far"] = far
        row["far_pct"] = round(100.0 * far / n, 2) if n else None
        centres = sorted(e.centre for e in any_)
        row["any_median_cm"] = round(100 * centres[len(centres) // 2], 2) if centres else None
        row["any_p90_cm"] = (
            round(100 * centres[int(0.9 * (len(centres) - 1))], 2) if centres else None
        )
        # identity swaps: changes of the nearest true part (within NEAR) along each track
        swaps = {}
        for k in tracks:
            seq = []
            for i in sorted(est_frames):
                e = errs.get((i, k))
                if not e:
                    continue
                t, err = min(e.items(), key=lambda x: x[1].centre)
                if err.centre <= NEAR and (not seq or seq[-1] != t):
                    seq.append(t)
            swaps[k] = {"swaps": max(len(seq) - 1, 0), "matched": match.get(k)}
        row["swaps"] = swaps
        row["swaps_total"] = sum(s["swaps"] for s in swaps.values())
        # missing: visible true parts with no estimate within NEAR (one-to-one per frame)
        missing = seen = 0
        for i, tru in true_frames.items():
            ids = [t for t, (lab, _) in tru.items() if lab == label]
            if visible is not None:
                ids = [t for t in ids if t in visible.get(i, set())]
            if not ids:
                continue
            seen += len(ids)
            ks = [k for k, (lab, _) in est_frames.get(i, {}).items() if lab == label]
            if not ks:
                missing += len(ids)
                continue
            cost = np.array([[errs[(i, k)][t].centre for t in ids] for k in ks])
            r, c = linear_sum_assignment(cost)
            missing += len(ids) - int(np.sum(cost[r, c] <= NEAR))
        row["visible"] = seen
        row["missing"] = missing
        row["missing_pct"] = round(100.0 * missing / seen, 2) if seen else None
        out["classes"][label] = row
    return out
