"""Poses through a whole recording: masks -> instances -> poses -> tracks -> smoothed poses
-> detections (see :mod:`foonkit.recognizers.pose.recognizer`)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from foonkit.errors import InputError
from foonkit.geometry import invert, matrix_to_pose
from foonkit.io.recording import Recording
from foonkit.masks import decode as decode_rle
from foonkit.masks import encode as encode_rle
from foonkit.plugins import Progress
from foonkit.schema.detections import Detections, Frame, ObjectDetection

from .estimate import Estimator
from .instances import InstanceTracker, split_instances
from .objects import ObjectModel, bundled_furniture_object, furniture_of_domain
from .smooth import Estimate, choose_representative, follow_representative, reject_outliers, smooth

#: The part every other part's assembled pose is relative to (the plan's anchor).
ANCHOR = "table_top"
#: IKEA ASM part classes in mask-id order (id = index + 1; 0 = background).
PART_CLASSES = (
    "table_top",
    "leg",
    "shelf",
    "side_panel",
    "front_panel",
    "bottom_panel",
    "rear_panel",
)
#: Frames each side that the smoothing averages over.
WINDOW = 2


def _domain(rec: Recording, detections: Detections | None) -> str | None:
    if detections is not None and detections.domain:
        return detections.domain
    for name in ("annotations.json", "synth.json"):
        path = rec.folder / name
        if path.is_file():
            try:
                domain = json.loads(path.read_text(encoding="utf-8")).get("domain")
            except (OSError, ValueError, AttributeError):
                continue
            if domain:
                return domain
    return None


def check_depth(rec: Recording, index: int, depth_raw: np.ndarray) -> None:
    """InputError when a depth image does not match camera.json (size, or values that are not
    plausible distances at its depth_scale)."""
    cam = rec.camera
    where = str(rec.folder / "depth" / f"{index:06d}.png")
    if depth_raw.shape != (cam.height, cam.width):
        raise InputError(
            f"depth image is {depth_raw.shape[1]}x{depth_raw.shape[0]}, camera.json says "
            f"{cam.width}x{cam.height}",
            where=where,
        )
    valid = depth_raw[depth_raw > 0]
    if len(valid) == 0:
        return
    median = float(np.median(valid)) * rec.depth_scale
    near, far = cam.near, cam.far
    if not (0.5 * near <= median <= 2.0 * far):
        raise InputError(
            f"depth values do not look like distances at camera.json's depth_scale "
            f"{rec.depth_scale:g} m per unit: median {median:.4g} m, expected between "
            f"{near:g} and {far:g} m (is depth_scale right?)",
            where=where,
        )


def _class_masks_truth(rec: Recording, index: int) -> dict[str, np.ndarray]:
    ids = rec.mask(index)
    out = {}
    for k in np.unique(ids):
        if 1 <= k <= len(PART_CLASSES):
            out[PART_CLASSES[k - 1]] = ids == k
    return out


def _class_masks_detections(frame: Frame, shape: tuple[int, int], where: str) -> dict:
    out: dict[str, np.ndarray] = {}
    for k, obj in enumerate(frame.objects):
        if obj.mask is None:
            continue
        m = decode_rle(obj.mask, f"{where}/objects/{k}/mask")
        if m.shape != shape:
            raise InputError(
                f"mask of {obj.label!r} is {m.shape[1]}x{m.shape[0]}, the recording's frames "
                f"are {shape[1]}x{shape[0]}",
                where=f"{where}/objects/{k}/mask",
            )
        out[obj.label] = out[obj.label] | m if obj.label in out else m
    return out


def _centre(model: ObjectModel, T: np.ndarray) -> np.ndarray:
    lo, hi = model.points.min(0), model.points.max(0)
    return T[:3, :3] @ ((lo + hi) / 2) + T[:3, 3]


def estimate_recording(
    recording: Path,
    estimator: Estimator,
    *,
    detections: Detections | None = None,
    masks: str = "detections",
    every: int = 1,
    progress: Progress | None = None,
) -> Detections:
    rec = Recording(recording)
    if not rec.has_depth:
        raise InputError("the pose estimator needs depth: no depth/ frames", where=str(rec.folder))
    domain = _domain(rec, detections)
    furniture_name = furniture_of_domain(domain, str(rec.folder))
    furniture = bundled_furniture_object(furniture_name)
    keys = {}  # label -> object model key
    counts = {}
    for part in furniture.parts:
        keys[part.label] = f"{furniture_name}/{part.model.name}"
        counts[part.label] = counts.get(part.label, 0) + 1
    if masks == "truth":
        if not rec.has_masks:
            raise InputError(
                "--masks truth needs the recording's masks/ (part-class ids)",
                where=str(rec.folder),
            )
        mask_origin = "the recording's ground-truth class masks (masks/)"
    else:
        if detections is None or not detections.frames:
            raise InputError(
                "expected detections with per-frame part masks from the recognizer before "
                "the pose estimator; found none (use --masks truth)"
            )
        if not any(o.mask is not None for f in detections.frames for o in f.objects):
            raise InputError(
                f"the detections of {detections.source or 'the recognizer'!r} carry no part "
                "masks (use --masks truth, or a recognizer that segments parts)"
            )
        mask_origin = f"the masks of {detections.source or 'the incoming detections'}"
    if detections is not None and detections.frames:
        frames_in = {f.index: f for f in detections.frames}
    else:
        frames_in = {i: Frame(index=i, t=round(i / rec.fps, 6)) for i in range(len(rec))}
    indices = sorted(i for i in frames_in if i < len(rec))
    if not indices:
        raise InputError("the detections name no frame of the recording", where=str(rec.folder))
    chosen = indices[::every]
    K = rec.camera.K
    shape = (rec.camera.height, rec.camera.width)
    trackers = {label: InstanceTracker(counts[label]) for label in counts}
    raw: dict[tuple[str, int], list[Estimate]] = {}
    seen: dict[tuple[int, str, int], tuple] = {}  # (frame, label, number) -> (box, mask)
    missing: dict[int, list[str]] = {}  # frame -> labels with no usable mask
    no_model: set[str] = set()
    anchor_pos = None
    for n, i in enumerate(chosen):
        depth_raw = rec.depth_raw(i)
        check_depth(rec, i, depth_raw)
        depth = depth_raw.astype(np.float32) * np.float32(rec.depth_scale)
        rgb = rec.rgb(i)
        if rgb.shape[:2] != shape:
            raise InputError(
                f"RGB frame is {rgb.shape[1]}x{rgb.shape[0]}, camera.json says "
                f"{shape[1]}x{shape[0]}",
                where=str(rec.folder / "rgb" / f"{i:06d}.png"),
            )
        if masks == "truth":
            cmasks = _class_masks_truth(rec, i)
        else:
            cmasks = _class_masks_detections(frames_in[i], shape, f"/frames/{i}")
        jobs = []
        for label, cmask in sorted(cmasks.items()):
            if label not in keys or not estimator.knows(keys[label]):
                no_model.add(label)
                missing.setdefault(i, []).append(label)
                continue
            pieces = split_instances(cmask, depth)
            if not pieces:
                missing.setdefault(i, []).append(label)
            jobs += [(label, p) for p in pieces]
        results = estimator.estimate(rgb, depth, K, [(m, keys[lab]) for lab, m in jobs], seed=i)
        found = [(lab, m, r) for (lab, m), r in zip(jobs, results, strict=True) if r is not None]
        found = _merge_pieces(found, counts, estimator, rgb, depth, K, keys, i)
        for label in sorted({lab for lab, _ in jobs} - {lab for lab, _, _ in found}):
            missing.setdefault(i, []).append(label)
        for lab, _, r in found:
            if lab == ANCHOR:
                anchor_pos = _centre(estimator.models[keys[lab]], r.T)
        for label in sorted({lab for lab, _, _ in found}):
            mine = [(m, r) for lab, m, r in found if lab == label]
            model = estimator.models[keys[label]]
            numbers = trackers[label].assign(
                i, np.array([_centre(model, r.T) for _, r in mine]), anchor_pos
            )
            for (m, r), num in zip(mine, numbers, strict=True):
                raw.setdefault((label, num), []).append(Estimate(i, r.T, r.confidence))
                seen[(i, label, num)] = (r.box, m)
        if progress is not None:
            progress(n + 1, len(chosen))
    smoothed = _smooth_tracks(raw, estimator, keys, rec)
    frames_out = []
    for i in indices:
        f = frames_in[i]
        objects = []
        for (label, num), track in sorted(smoothed.items()):
            if (i, label, num) not in seen:
                continue
            _, m = seen[(i, label, num)]
            est = track.get(i)
            multi = counts[label] > 1
            ys, xs = np.nonzero(m)
            bbox = (
                float(xs.min()),
                float(ys.min()),
                float(xs.max() + 1 - xs.min()),
                float(ys.max() + 1 - ys.min()),
            )
            objects.append(
                ObjectDetection(
                    id=f"{label}#{num}" if multi else label,
                    label=label,
                    instance=num if multi else None,
                    score=round(est.confidence, 6) if est is not None else 0.0,
                    bbox=bbox,
                    mask=encode_rle(m),
                    pose=matrix_to_pose(est.T, "demo_camera", 6) if est is not None else None,
                )
            )
        for label in missing.get(i, []):
            objects.append(ObjectDetection(label=label, score=0.0))
        frames_out.append(f.model_copy(update={"objects": objects}))
    refine = f"ICP-refined ({estimator.refine} iterations)" if estimator.refine else "unrefined"
    step = "every frame" if every == 1 else f"every {every}th frame of the detections"
    step = step.replace("every 2th", "every 2nd").replace("every 3th", "every 3rd")
    notes = [
        f"pose: {estimator.config.name} model {estimator.weights.name}",
        f"masks from {mask_origin}, split into instances by connected components and depth, "
        "tracked by pose",
        f"poses in {step}, {refine}, smoothed over +-{WINDOW} frames with low-confidence "
        "estimates rejected; score = pose confidence",
    ]
    if no_model:
        notes.append(f"no part model for {', '.join(sorted(no_model))} (left without poses)")
    base = detections.source if detections is not None and detections.source else None
    source = (base + " + " if base else "") + "; ".join(notes)
    update = {"frames": frames_out, "source": source, "domain": domain}
    if detections is not None:
        out = detections.model_copy(update=update)
    else:
        out = Detections(
            video=rec.folder.name,
            fps=rec.fps,
            n_frames=len(rec),
            classes={"actions": [], "objects": list(PART_CLASSES)},
            **update,
        )
    return out


def _piece_points(mask: np.ndarray, depth: np.ndarray, K: np.ndarray, count: int = 300):
    from .samples import backproject

    ys, xs = np.nonzero(mask & (depth > 0))
    if len(xs) > count:
        pick = np.linspace(0, len(xs) - 1, count).astype(int)
        ys, xs = ys[pick], xs[pick]
    return backproject(xs, ys, depth[ys, xs], K)


def _explains(estimator: Estimator, key: str, T: np.ndarray, points: np.ndarray) -> float:
    """Fraction of ``points`` (camera frame) within 1.5 cm of the model placed at ``T``."""
    local = (points - T[:3, 3]) @ T[:3, :3]
    dist, _ = estimator.trees[key].query(local)
    return float(np.mean(dist < 0.015)) if len(dist) else 0.0


def _merge_pieces(found, counts, estimator, rgb, depth, K, keys, frame):
    """Pieces of one part (a leg cut in two by the hand that holds it) become one instance:
    two pieces of a class are merged, and the union re-estimated, when the model placed at
    one piece's pose covers most of the other's points, or when a class has more pieces than
    instances (then the two whose estimated centres are nearest)."""
    while True:
        by_label: dict[str, list[int]] = {}
        for k, (lab, _, _) in enumerate(found):
            by_label.setdefault(lab, []).append(k)
        pair = None
        for lab, ks in sorted(by_label.items()):
            if len(ks) < 2:
                continue
            pts = {k: _piece_points(found[k][1], depth, K) for k in ks}
            for x, a in enumerate(ks):
                for b in ks[x + 1 :]:
                    cover = max(
                        _explains(estimator, keys[lab], found[a][2].T, pts[b]),
                        _explains(estimator, keys[lab], found[b][2].T, pts[a]),
                    )
                    if cover >= 0.6:
                        pair = (lab, a, b)
                        break
                if pair:
                    break
            if pair is None and len(ks) > counts.get(lab, 1):
                model = estimator.models[keys[lab]]
                centres = {k: _centre(model, found[k][2].T) for k in ks}
                dists = [
                    (float(np.linalg.norm(centres[a] - centres[b])), a, b)
                    for x, a in enumerate(ks)
                    for b in ks[x + 1 :]
                ]
                _, a, b = min(dists)
                pair = (lab, a, b)
            if pair:
                break
        if pair is None:
            return found
        lab, a, b = pair
        merged = found[a][1] | found[b][1]
        r = estimator.estimate(rgb, depth, K, [(merged, keys[lab])], seed=frame)[0]
        rest = [f for k, f in enumerate(found) if k not in (a, b)]
        found = rest + ([(lab, merged, r)] if r is not None else [])


def _smooth_tracks(raw, estimator: Estimator, keys, rec: Recording):
    """Per track: outliers dropped, one symmetric representative, windowed average. The
    anchor's representative starts nearest the world axes (camera.json's T_world_camera)
    and follows the anchor; the other parts take the one nearest the anchor's rotation."""
    out: dict[tuple[str, int], dict[int, Estimate]] = {}
    R_start = None
    if rec.camera.T_world_camera is not None:
        R_start = invert(rec.camera.T_world_camera)[:3, :3]
    anchor_rot: dict[int, np.ndarray] = {}
    order = sorted(raw, key=lambda k: (k[0] != ANCHOR, k))
    for key in order:
        label, _ = key
        sym = estimator.models[keys[label]].symmetries
        kept = reject_outliers(sorted(raw[key], key=lambda e: e.frame))
        if label == ANCHOR:
            follow_representative(kept, sym, R_start)
        elif anchor_rot:
            frames = np.array(sorted(anchor_rot))
            for e in kept:
                near = int(frames[np.argmin(np.abs(frames - e.frame))])
                e.T = choose_representative(e.T, sym, anchor_rot[near])
        else:
            follow_representative(kept, sym, None)
        track = {e.frame: e for e in smooth(kept, sym, WINDOW)}
        if label == ANCHOR:
            anchor_rot.update({f: e.T[:3, :3] for f, e in track.items()})
        out[key] = track
    return out
