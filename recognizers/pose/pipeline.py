"""Poses through a whole recording (see :mod:`foonkit.recognizers.pose.recognizer`).

1. Per frame: the class masks (the recording's, or the incoming detections'), the instances
   and their verified poses (:mod:`.frame`), each class's instances followed by a tracker
   (:mod:`.tracker`). A tracked part whose last pose still explains the new piece keeps it
   (:func:`_keep_still`): a leg whose far end is hidden gives the network nothing to hold it
   along its axis, and it would slide.
2. Per track: one symmetric representative along the whole track, weak estimates counting
   as evidence of the rotation and, for the anchor, the parts attached to it
   (:func:`_attachment_prior`); outliers dropped, a short weighted average, and the frames
   without a verified pose held or interpolated (:mod:`.smooth`).
3. The filled poses are checked against their frames again: one the depth image and class
   mask contradict (the part was carried away), or that shares space with another instance
   of its class, is dropped (:func:`_drop_contradicted`). The parts other than the anchor
   take the symmetric representative nearest the anchor's rotation (:func:`_align_to_anchor`).
"""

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
from .frame import MIN_COVERAGE, MIN_FIT, Candidate, FrameData, FrameEstimator
from .objects import bundled_furniture_object, furniture_of_domain
from .smooth import (
    AGREE_DEG,
    AGREE_M,
    Estimate,
    angle_deg,
    choose_representative,
    fill_gaps,
    reject_outliers,
    representatives,
    smooth,
)
from .tracker import InstanceTracker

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
#: A tracked instance keeps its (refined) last pose when that scores at least this share of
#: the new estimate's verification score (:func:`_keep_still`).
STILL_SCORE = 0.9
#: A held pose is contradicted when at least this many of its model points are seen (their
#: depth agrees with the image, or they would hide what the camera sees) and too few of them
#: fall in the class mask (:data:`.frame.MIN_COVERAGE`).
MIN_SEEN = 30
#: A part this close to where parts.json assembles a part of its class, relative to the
#: anchor, is attached to it; the anchor's representatives that do not put it there cost
#: ATTACH_DEG a frame (:func:`_attachment_prior`).
ATTACHED = 0.03
ATTACH_DEG = 20.0
#: What choosing the other end of a part than the network reported costs a frame (degrees;
#: :func:`_assembly_prior`).
END_DEG = 5.0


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


def class_masks_of_detections(frame: Frame, shape: tuple[int, int], where: str) -> dict:
    """Class label -> (H, W) bool mask of one detections frame (its objects' RLE masks)."""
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


def _frame_data(rec, i, masks, frames_in, keys, estimator, shape, rgb=True):
    """The :class:`.frame.FrameData` of frame ``i`` (depth checked against camera.json; class
    masks of the parts with a model), and the labels without a model."""
    depth_raw = rec.depth_raw(i)
    check_depth(rec, i, depth_raw)
    depth = depth_raw.astype(np.float32) * np.float32(rec.depth_scale)
    image = None
    if rgb:
        image = rec.rgb(i)
        if image.shape[:2] != shape:
            raise InputError(
                f"RGB frame is {image.shape[1]}x{image.shape[0]}, camera.json says "
                f"{shape[1]}x{shape[0]}",
                where=str(rec.folder / "rgb" / f"{i:06d}.png"),
            )
    if masks == "truth":
        cmasks = _class_masks_truth(rec, i)
    else:
        cmasks = class_masks_of_detections(frames_in[i], shape, f"/frames/{i}")
    known = {lab: m for lab, m in cmasks.items() if lab in keys and estimator.knows(keys[lab])}
    return FrameData(image, depth, rec.camera.K, known, seed=i), sorted(set(cmasks) - set(known))


def _keep_still(frames: FrameEstimator, data: FrameData, cand: Candidate, T_last: np.ndarray):
    """The pose of a tracked instance in this frame: the new estimate when it agrees with the
    last pose refined by a few ICP steps on the new piece's points (within the smoothing's
    :data:`.smooth.AGREE_M` and :data:`.smooth.AGREE_DEG`: its noise then averages out);
    when it does not, that refined last pose if it explains the piece and the image about as
    well as the new estimate (:data:`STILL_SCORE`), the new estimate otherwise. A part lying
    still keeps its pose when the new piece shows less of it (a leg whose end is hidden
    gives the network no hold along its axis); a part that moves does not fit its old pose."""
    from .refine import icp
    from .samples import backproject

    depth = data.depth
    ys, xs = np.nonzero(cand.mask & (depth > 0))
    if len(xs) > 400:
        pick = np.linspace(0, len(xs) - 1, 400).astype(int)
        ys, xs = ys[pick], xs[pick]
    points = backproject(xs, ys, depth[ys, xs], data.K)
    key = frames.keys[cand.label]
    model = frames.estimator.models[key]
    T = icp(T_last, points, frames.estimator.trees[key], model.points, 5, normals=model.normals)
    new = cand.result.T
    T_new = choose_representative(new, model.symmetries, T[:3, :3])
    if (
        np.linalg.norm(frames.centre(cand.label, T_new) - frames.centre(cand.label, T)) <= AGREE_M
        and angle_deg(T[:3, :3], T_new[:3, :3]) <= AGREE_DEG
    ):
        return new
    check = frames.check(data, cand.label, T, cand.mask)
    if check.fit >= MIN_FIT and check.coverage >= MIN_COVERAGE:
        if check.score() >= STILL_SCORE * cand.score:
            return T
    return cand.result.T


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
    shape = (rec.camera.height, rec.camera.width)
    trackers = {label: InstanceTracker(counts[label], frames=len(chosen)) for label in counts}
    frames = FrameEstimator(estimator, keys, counts)
    raw: dict[tuple[str, int], list[Estimate]] = {}
    last: dict[tuple[str, int], np.ndarray] = {}  # (label, track id) -> its last good pose
    seen: dict[tuple[int, str, int], np.ndarray] = {}  # (frame, label, track) -> mask
    missing: dict[int, list[str]] = {}  # frame -> labels with no usable mask
    spares: dict[int, dict] = {}  # frame -> its spare pixels (FrameEstimator.spare_pixels), RLE
    no_model: set[str] = set()
    anchor_pos = None
    for n, i in enumerate(chosen):
        data, unknown = _frame_data(rec, i, masks, frames_in, keys, estimator, shape)
        no_model.update(unknown)
        missing.setdefault(i, []).extend(unknown)
        found = frames.instances(data)
        if data.spare is not None and data.spare.any():
            spares[i] = encode_rle(data.spare)
        missing[i].extend(sorted(lab for lab, parts in found.items() if not parts.good))
        if found.get(ANCHOR) and found[ANCHOR].good:
            anchor_pos = found[ANCHOR].good[0].centre
        t = i / rec.fps
        for label, parts in sorted(found.items()):
            # a single image has no other frame to hold or repair a pose from: its weak
            # estimates are reported (their verification lowers their confidence) rather than
            # dropped, and the caller judges them (the robot cell's estimator does)
            good = parts.good + parts.weak if len(chosen) == 1 else parts.good
            weak_ids = {id(c) for c in parts.weak}
            ids = trackers[label].assign(t, [c.centre for c in good], anchor_pos)
            for c, tid in zip(good, ids, strict=True):
                if tid is None:
                    continue
                key = (label, tid)
                T = c.result.T if key not in last else _keep_still(frames, data, c, last[key])
                confidence = c.result.confidence
                if id(c) in weak_ids:
                    confidence *= min(1.0, c.check.coverage / MIN_COVERAGE)
                raw.setdefault(key, []).append(Estimate(i, T, confidence))
                last[key] = T
                seen[(i, label, tid)] = c.mask
            taken = {tid for tid in ids if tid is not None}
            weak_parts = [] if len(chosen) == 1 else parts.weak
            weak = trackers[label].match(t, [c.centre for c in weak_parts], taken)
            for c, tid in zip(weak_parts, weak, strict=True):
                if tid is not None:
                    weight = min(1.0, c.check.coverage / MIN_COVERAGE)
                    raw.setdefault((label, tid), []).append(
                        Estimate(i, c.result.T, c.result.confidence, False, weight)
                    )
        if progress is not None:
            progress(n + 1, len(chosen))
    # tracks that were parts, by instance number
    number = {
        (label, tid): (label, trackers[label].number(tid))
        for label, tid in raw
        if tid in trackers[label].confirmed
    }
    raw = {number[k]: v for k, v in raw.items() if k in number}
    seen = {(i, *number[(lab, t)]): m for (i, lab, t), m in seen.items() if (lab, t) in number}
    poses, filled = _track_poses(raw, frames, furniture, rec, chosen)
    _drop_contradicted(poses, filled, frames, rec, masks, frames_in, keys, estimator, shape, spares)
    _align_to_anchor(poses, estimator, keys)
    frames_out = []
    for i in indices:
        f = frames_in[i]
        objects = []
        for (label, num), track in sorted(poses.items()):
            est = track.get(i)
            if est is None:
                continue
            multi = counts[label] > 1
            m = None if ((label, num), i) in filled else seen.get((i, label, num))
            bbox = None
            if m is not None:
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
                    score=round(est.confidence, 6),
                    bbox=bbox,
                    mask=encode_rle(m) if m is not None else None,
                    pose=matrix_to_pose(est.T, "demo_camera", 6),
                )
            )
        posed = {o.label for o in objects}
        for label in missing.get(i, []):
            if label not in posed:
                objects.append(ObjectDetection(label=label, score=0.0))
        frames_out.append(f.model_copy(update={"objects": objects}))
    refine = f"ICP-refined ({estimator.refine} iterations)" if estimator.refine else "unrefined"
    step = "every frame" if every == 1 else f"every {every}th frame of the detections"
    step = step.replace("every 2th", "every 2nd").replace("every 3th", "every 3rd")
    notes = [
        f"pose: {estimator.config.name} model {estimator.weights.name}",
        f"masks from {mask_origin}, split into instances by connected components and depth, "
        "poses verified against depth and masks, instances tracked over frames",
        f"poses in {step}, {refine}, smoothed over +-{WINDOW} frames with outliers rejected, "
        "one symmetric representative along each track; frames without a verified pose hold "
        "or interpolate the track's pose where the image does not contradict it (objects "
        "without a mask, lowered score); score = pose confidence",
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


def _attachment_prior(anchor, raw, furniture, frames: FrameEstimator, symmetries):
    """Per estimate of the anchor, (G,) costs of its symmetric representatives from the parts
    attached to it: a part whose centre lies within :data:`ATTACHED` of where the
    furniture's parts.json assembles a part of its class, relative to the anchor at one
    representative, supports the representatives that put it there and costs the others
    :data:`ATTACH_DEG` (a table top turned over looks the same, but the legs screwed into it
    stay on its underside)."""
    assembled: dict[str, list[np.ndarray]] = {}
    for part in furniture.parts:
        if part.label != ANCHOR:
            if part.label in frames.keys:
                centre = frames.centre(part.label, part.T_top_part)
                assembled.setdefault(part.label, []).append(centre)
    by_frame: dict[int, list[tuple[str, np.ndarray]]] = {}
    for (label, _), ests in raw.items():
        if label in assembled:
            for e in ests:
                if e.good:
                    by_frame.setdefault(e.frame, []).append((label, frames.centre(label, e.T)))
    out = []
    for e in anchor:
        cost = np.zeros(len(symmetries))
        for label, centre in by_frame.get(e.frame, []):
            targets = np.stack(assembled[label])
            d = np.empty(len(symmetries))
            for g, S in enumerate(symmetries):
                T = e.T @ S
                local = T[:3, :3].T @ (centre - T[:3, 3])
                d[g] = np.min(np.linalg.norm(targets - local, axis=1))
            if d.min() <= ATTACHED:
                cost += np.where(d <= ATTACHED + d.min(), 0.0, ATTACH_DEG)
        out.append(cost)
    return out


def _assembly_prior(track, label, anchor: dict[int, Estimate], furniture, frames):
    """Per estimate of a part with near symmetries (a leg end over end), (G',) costs of its
    representatives among them: :data:`END_DEG` for each one the network did not report (the
    ends are told apart by a detail, and the network mostly sees it), and while the part is
    attached to the anchor (its centre within :data:`ATTACHED` of where parts.json assembles
    a part of its class), :data:`ATTACH_DEG` for each that does not turn it the way parts.json
    assembles it (a leg screwed into a table top turned over is turned over with it)."""
    model = frames.estimator.models[frames.keys[label]]
    near, exact = model.near_symmetries, model.symmetries
    base = np.array([0.0 if k < len(exact) else END_DEG for k in range(len(near))])
    assembled = [p for p in furniture.parts if p.label == label]
    centres = np.stack([frames.centre(label, p.T_top_part) for p in assembled])
    times = np.array(sorted(anchor))
    out = []
    for e in track:
        cost = base.copy()
        f = int(times[np.argmin(np.abs(times - e.frame))]) if len(times) else None
        if f is not None and abs(f - e.frame) <= WINDOW:
            T_top = anchor[f].T
            local = invert(T_top) @ np.append(frames.centre(label, e.T), 1.0)
            d = np.linalg.norm(centres - local[:3], axis=1)
            if d.min() <= ATTACHED:
                R_want = assembled[int(np.argmin(d))].T_top_part[:3, :3]
                for k, g in enumerate(near):
                    R = T_top[:3, :3].T @ (e.T @ g)[:3, :3]
                    off = min(angle_deg(R @ s[:3, :3], R_want) for s in exact)
                    cost[k] += 0.0 if off <= 90.0 else ATTACH_DEG
        out.append(cost)
    return out


def _track_poses(raw, frames: FrameEstimator, furniture, rec: Recording, chosen: list[int]):
    """Per track: one symmetric representative along the whole track (weak estimates count
    as evidence of its rotation, :func:`.smooth.representatives`; the anchor's starts
    nearest the world axes, camera.json's T_world_camera, and follows the parts attached to
    it, :func:`_attachment_prior`; a part with near symmetries chooses among those too,
    :func:`_assembly_prior`), outliers dropped, a windowed average, the frames without a
    good estimate filled (:func:`.smooth.fill_gaps`). Returns the poses by track and frame,
    and the filled (track, frame) pairs."""
    out: dict[tuple[str, int], dict[int, Estimate]] = {}
    filled: set[tuple[tuple[str, int], int]] = set()
    R_start = None
    if rec.camera.T_world_camera is not None:
        R_start = invert(rec.camera.T_world_camera)[:3, :3]
    anchor: dict[int, Estimate] = {}
    for key in sorted(raw, key=lambda k: (k[0] != ANCHOR, k)):
        label, _ = key
        model = frames.estimator.models[frames.keys[label]]
        sym = model.symmetries
        track = sorted(raw[key], key=lambda e: e.frame)
        if label == ANCHOR:
            prior = _attachment_prior(track, raw, furniture, frames, sym)
            chain = representatives(track, sym, R_start, prior)
        elif len(model.near_symmetries) > len(sym) and anchor:
            prior = _assembly_prior(track, label, anchor, furniture, frames)
            chain = representatives(track, model.near_symmetries, None, prior)
        else:
            chain = representatives(track, sym, None)
        kept = reject_outliers([e for e in chain if e.good])
        out[key], gaps = fill_gaps(smooth(kept, sym, WINDOW), chosen, rec.fps)
        filled |= {(key, f) for f in gaps}
        if label == ANCHOR:
            anchor.update(out[key])
    return out, filled


def _repair_held(frames: FrameEstimator, data: FrameData, label: str, T: np.ndarray):
    """A held or interpolated pose of a part of which there is one (the table top turned over
    between two verified poses), repaired on its class mask (:meth:`.frame.FrameEstimator.
    repair`); None when that does not pass verification, or the class has several instances
    (which piece would be whose is what the tracker could not tell)."""
    from .estimate import Result

    mask = data.masks.get(label)
    if frames.counts.get(label, 1) != 1 or mask is None or not mask.any():
        return None
    check = frames.check(data, label, T, mask)
    held = Candidate(label, mask, Result(T, 0.0, int(mask.sum()), (0, 0, 1)), check, T[:3, 3])
    repaired = frames.repair(data, held)
    return repaired.result.T if repaired.possible else None


def _drop_contradicted(
    poses, filled, frames, rec, masks, frames_in, keys, estimator, shape, spares
):
    """Filled poses are dropped (in place) where the frame contradicts them: its depth and
    class mask (see :data:`MIN_SEEN`: the part is not where it was held; a part of which
    there is one is first repaired on its mask, :func:`_repair_held`), or another instance
    of the class posed in the same place (one seen in the frame, or held with a higher
    confidence: two tracks on one part). The frame's spare pixels (``spares``: pixels of a
    class mask that the verified poses of that class showed are not it,
    :meth:`.frame.FrameEstimator.spare_pixels`) do not contradict a pose."""
    by_frame: dict[int, list[tuple[str, int]]] = {}
    for key, f in filled:
        by_frame.setdefault(f, []).append(key)
    empty = None
    for i in sorted(by_frame):
        data, _ = _frame_data(rec, i, masks, frames_in, keys, estimator, shape, rgb=False)
        if empty is None:
            empty = np.zeros(data.depth.shape, dtype=bool)
        spare = decode_rle(spares[i]) if i in spares else None
        for key in sorted(by_frame[i]):
            est = poses[key][i]
            check = frames.check(data, key[0], est.T, empty, spare)
            if check.seen >= MIN_SEEN and check.coverage < MIN_COVERAGE:
                T = _repair_held(frames, data, key[0], est.T)
                if T is None:
                    del poses[key][i]
                    filled.discard((key, i))
                else:
                    est.T = T
        # seen poses first, then held ones by confidence: each must not overlap those before
        here = [k for k in poses if i in poses[k]]
        here.sort(key=lambda k: ((k, i) in filled, -poses[k][i].confidence, k))
        for n, key in enumerate(here):
            if (key, i) not in filled:
                continue
            T = poses[key][i].T
            if any(
                o[0] == key[0] and i in poses[o] and frames.overlaps(key[0], T, poses[o][i].T)
                for o in here[:n]
            ):
                del poses[key][i]
                filled.discard((key, i))


def _align_to_anchor(poses, estimator: Estimator, keys) -> None:
    """The parts other than the anchor take, frame by frame, the symmetric representative
    nearest the anchor's rotation (the relative poses ``foonkit build`` stores use it)."""
    anchor_rot: dict[int, np.ndarray] = {}
    for (label, _), track in poses.items():
        if label == ANCHOR:
            anchor_rot.update({f: e.T[:3, :3] for f, e in track.items()})
    if not anchor_rot:
        return
    near = np.array(sorted(anchor_rot))
    for (label, _), track in poses.items():
        if label == ANCHOR:
            continue
        sym = estimator.models[keys[label]].symmetries
        for f, e in track.items():
            R = anchor_rot[int(near[np.argmin(np.abs(near - f))])]
            e.T = choose_representative(e.T, sym, R)
