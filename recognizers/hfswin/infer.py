"""Recognition: a recording's frames -> frame-form detections.

Per recognized frame: the full distribution over the 33 IKEA ASM actions (from the temporal
head over the frame features, or the single-frame head), and one object per part class seen
(label = the part class, score = its mean probability over the mask, bbox, COCO-style RLE
mask at the recording's resolution). The domain (which furniture) is decided from the part
classes segmented across the recording, never read from the recording's ground truth.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from foonkit.errors import InputError
from foonkit.io.ikea_asm import ACTION_CLASSES
from foonkit.io.recording import Recording
from foonkit.masks import encode as encode_rle
from foonkit.schema.detections import (
    ActionScore,
    Classes,
    Detections,
    Frame,
    ObjectDetection,
)

from .data import check_frame_size, resize_rgb

#: a part class is reported in a frame from this fraction of the image's pixels on
MIN_PART_FRACTION = 0.001
#: for the domain, a part class counts in a frame from this fraction of the pixels on (stray
#: pixels of a class must not name the furniture) ...
DOMAIN_PART_FRACTION = 0.005
#: ... and as seen in the recording when it counts in at least this fraction of the frames
SEEN_FRAME_FRACTION = 0.1
HEADS = ("temporal", "frame")


class FrameSource:
    """RGB frames of a recording folder (PNG or rgb.mp4) or of a bare MP4 file."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self._reader = None
        if self.path.is_file() and self.path.suffix.lower() == ".mp4":
            try:
                import imageio.v2 as imageio
            except ImportError:
                raise InputError(
                    "reading MP4 needs imageio and imageio-ffmpeg: pip install 'foonkit[video]'",
                    where=str(path),
                ) from None
            try:
                self._reader = imageio.get_reader(str(self.path), format="FFMPEG")
                self.fps = float(self._reader.get_meta_data().get("fps") or 0) or 25.0
                self.count = self._reader.count_frames()
                first = np.asarray(self._reader.get_data(0))
            except Exception as exc:  # imageio raises several types for a bad file
                raise InputError(f"cannot read the video: {exc}", where=str(path)) from None
            self.size = (first.shape[1], first.shape[0])
            self.name = self.path.stem
        else:
            rec = Recording(self.path)
            self._rec = rec
            self.fps = rec.fps
            self.count = len(rec)
            self.size = (rec.camera.width, rec.camera.height)
            self.name = self.path.name
        if self.count == 0:
            raise InputError("the recording has no RGB frames", where=str(path))

    def rgb(self, index: int) -> np.ndarray:
        if self._reader is not None:
            try:
                frame = np.asarray(self._reader.get_data(index))[:, :, :3]
            except Exception as exc:
                raise InputError(
                    f"cannot read frame {index}: {exc}", where=str(self.path)
                ) from None
        else:
            frame = self._rec.rgb(index)
        if frame.ndim != 3 or frame.shape[2] != 3 or frame.dtype != np.uint8:
            raise InputError(
                f"frame {index}: expected 8-bit RGB, found shape {frame.shape} {frame.dtype}",
                where=str(self.path),
            )
        check_frame_size(frame, self.size, index, str(self.path))
        return frame


def frame_indices(count: int, fps: float, want: float | None) -> np.ndarray:
    """Frames to recognize: all of them, or ``want`` per second (frames skipped)."""
    if want is None or want >= fps:
        return np.arange(count)
    if not want > 0:
        raise InputError(f"expected a positive --fps, found {want}")
    step = fps / want
    return np.unique(np.round(np.arange(0, count, step)).astype(np.int64).clip(0, count - 1))


@dataclass
class Recognition:
    """What one pass over a recording gives (before it becomes detections)."""

    indices: np.ndarray
    times: np.ndarray
    frame_probs: np.ndarray  #: (T, A) single-frame head
    temporal_probs: np.ndarray  #: (T, A) temporal head (= frame_probs without one)
    objects: list[list[ObjectDetection]]
    seconds: float
    seen_counts: dict[str, int] = field(default_factory=dict)


def part_objects(probs, parts: list[str], min_pixels: int) -> list[ObjectDetection]:
    """One object per part class present in a (K, H, W) probability map (class 0 =
    background)."""
    best = probs.argmax(0)
    top = probs.max(0)
    out = []
    for k, part in enumerate(parts, start=1):
        mask = best == k
        n = int(mask.sum())
        if n < min_pixels:
            continue
        ys, xs = np.nonzero(mask)
        x0, y0 = int(xs.min()), int(ys.min())
        bbox = (float(x0), float(y0), float(xs.max() - x0 + 1), float(ys.max() - y0 + 1))
        out.append(
            ObjectDetection(
                label=part,
                score=round(float(top[mask].mean()), 4),
                bbox=bbox,
                mask=encode_rle(mask),
            )
        )
    return out


def as_batch(frames, device: str):
    """uint8 (h, w, 3) frames (a list, or an array of them) -> (B, 3, h, w) float tensor in
    [0, 1]."""
    import torch

    return torch.from_numpy(np.stack(frames)).to(device).permute(0, 3, 1, 2).float() / 255.0


def network_inputs(model, frames: list[np.ndarray], device: str):
    """(frames at the input size, frames at the refiner's size or None) of uint8 frames, as
    :meth:`HFSwin.segment` takes them."""
    cfg = model.config
    x = as_batch([resize_rgb(f, tuple(cfg.input_size)) for f in frames], device)
    if model.seg_refine is None:
        return x, None
    return x, as_batch([resize_rgb(f, tuple(cfg.refine_size)) for f in frames], device)


def run(model, source: FrameSource, *, device: str, fps: float | None, progress=None, batch=16):
    """Recognize ``source`` with ``model``."""
    import torch
    import torch.nn.functional as F

    from .model import normalise
    from .temporal import temporal_scores

    cfg = model.config
    indices = frame_indices(source.count, source.fps, fps)
    times = indices / source.fps
    W, H = source.size
    min_pixels = max(1, int(MIN_PART_FRACTION * W * H))
    feats, frame_logits, objects = [], [], []
    started = time.perf_counter()
    model.eval()
    with torch.no_grad():
        for lo in range(0, len(indices), batch):
            chunk = indices[lo : lo + batch]
            x, fine = network_inputs(model, [source.rgb(int(i)) for i in chunk], device)
            maps = model.stage_maps(normalise(x))
            seg = model.segment(maps, x.shape[-2:], fine)
            seg = F.interpolate(seg, size=(H, W), mode="bilinear", align_corners=False)
            probs = seg.softmax(1).cpu().numpy()
            f = model.features_from(maps[-1])
            feats.append(f)
            frame_logits.append(model.frame_head(f))
            objects += [part_objects(p, list(cfg.parts), min_pixels) for p in probs]
            if progress is not None:
                progress(min(lo + batch, len(indices)), len(indices))
        features = torch.cat(feats)
        frame_probs = torch.cat(frame_logits).softmax(1).cpu().numpy()
        temporal = temporal_scores(model, features, times).softmax(1).cpu().numpy()
    seen: dict[str, int] = {}
    big = DOMAIN_PART_FRACTION * W * H
    for objs in objects:
        for o in objs:
            if sum(o.mask.counts[1::2]) >= big:
                seen[o.label] = seen.get(o.label, 0) + 1
    return Recognition(
        indices, times, frame_probs, temporal, objects, time.perf_counter() - started, seen
    )


def decide_domain(seen: dict[str, int], frames: int, domains: dict[str, list[str]]) -> str | None:
    """The domain whose part classes were all seen (in enough frames), the one with the most
    parts if several fit, else the one overlapping most; None without domain knowledge."""
    if not domains:
        return None
    seen_set = {p for p, n in seen.items() if n >= SEEN_FRAME_FRACTION * frames}

    def rank(item):
        name, parts = item
        parts = set(parts)
        fits = parts <= seen_set
        return (fits, len(parts & seen_set) - len(parts - seen_set), len(parts), name)

    return max(domains.items(), key=rank)[0]


def to_detections(
    result: Recognition,
    source: FrameSource,
    *,
    parts: list[str],
    domains: dict[str, list[str]],
    head: str,
    source_name: str,
) -> Detections:
    probs = result.temporal_probs if head == "temporal" else result.frame_probs
    frames = []
    for k, index in enumerate(result.indices):
        p = probs[k]
        frames.append(
            Frame(
                index=int(index),
                t=round(float(result.times[k]), 4),
                actions=[
                    ActionScore(label=label, score=round(float(s), 6))
                    for label, s in zip(ACTION_CLASSES, p, strict=True)
                ],
                objects=result.objects[k],
            )
        )
    return Detections(
        video=source.name,
        domain=decide_domain(result.seen_counts, len(result.indices), domains),
        fps=source.fps,
        n_frames=source.count,
        classes=Classes(actions=list(ACTION_CLASSES), objects=list(parts)),
        frames=frames,
        source=source_name,
    )


def domains_of(metadata: dict) -> dict[str, list[str]]:
    """Domain -> part classes from the weights' metadata ({} when it is not such a map)."""
    try:
        domains = json.loads(metadata.get("domains", "{}"))
    except (ValueError, RecursionError):
        return {}
    if not isinstance(domains, dict) or not all(
        isinstance(parts, list) and all(isinstance(p, str) for p in parts)
        for parts in domains.values()
    ):
        return {}
    return domains
