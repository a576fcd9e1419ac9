"""Training data: the recordings of ``foonkit synth --count`` datasets, read lazily.

``--data`` is a dataset (a folder with ``splits.json``) or a folder of datasets (each
sub-folder with its own ``splits.json``, e.g. one per furniture). A recording's frames are
decoded and resized to the model's input size the first time one of them is asked for, and
kept in memory (uint8) for the next epochs. Labels: the per-frame IKEA ASM action of
``annotations.json`` and the part-class masks of ``masks/``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from foonkit.errors import InputError
from foonkit.io.dataset import dataset_recordings  # noqa: F401 (re-exported for train)
from foonkit.io.ikea_asm import ACTION_CLASSES
from foonkit.io.recording import Recording

from .config import HFSwinConfig

#: IKEA ASM part-class ids of the masks (0 = background), PART_CLASS_NAMES order + 1
IKEA_PART_IDS = {
    "table_top": 1,
    "leg": 2,
    "shelf": 3,
    "side_panel": 4,
    "front_panel": 5,
    "bottom_panel": 6,
    "rear_panel": 7,
}


def class_lut(parts) -> np.ndarray:
    """IKEA part-class id -> segmentation class of a model with ``parts`` (0 = background)."""
    lut = np.zeros(256, dtype=np.uint8)
    for k, part in enumerate(parts, start=1):
        lut[IKEA_PART_IDS[part]] = k
    return lut


def frame_labels(recording: Recording, n: int) -> tuple[np.ndarray, str | None]:
    """(per-frame action index in ACTION_CLASSES, domain) from annotations.json."""
    data = recording.annotations()
    if data is None:
        raise InputError(
            "training needs annotations.json (ground truth) in every recording",
            where=str(recording.folder),
        )
    index = {c: i for i, c in enumerate(ACTION_CLASSES)}
    labels = np.zeros(n, dtype=np.int64)
    for frame in data.get("frames") or []:
        i = int(frame.get("index", -1))
        actions = frame.get("actions") or []
        if 0 <= i < n and actions:
            best = max(actions, key=lambda a: a.get("score", 1.0))
            if best["label"] not in index:
                raise InputError(
                    f"frame {i}: action {best['label']!r} is not an IKEA ASM class",
                    where=str(recording.folder / "annotations.json"),
                )
            labels[i] = index[best["label"]]
    return labels, data.get("domain")


def resize_rgb(rgb: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """(H, W, 3) uint8 -> (h, w, 3) uint8 at ``size`` = (w, h), bilinear (antialiased)."""
    from PIL import Image

    if (rgb.shape[1], rgb.shape[0]) == tuple(size):
        return rgb
    return np.asarray(Image.fromarray(rgb).resize(size, Image.BILINEAR))


def resize_mask(mask: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    from PIL import Image

    if (mask.shape[1], mask.shape[0]) == tuple(size):
        return mask
    return np.asarray(Image.fromarray(mask).resize(size, Image.NEAREST))


@dataclass
class RecordingFrames:
    """One recording at the model's input size."""

    path: Path
    rgb: np.ndarray  #: (N, h, w, 3) uint8
    seg: np.ndarray  #: (N, h, w) uint8 segmentation class (config.seg_classes order)
    actions: np.ndarray  #: (N,) action index
    fps: float
    domain: str | None
    parts_seen: list[str]


def check_frame_size(frame: np.ndarray, expected: tuple[int, int], index: int, where: str) -> None:
    """All frames of a recording must have the size of the first (and of camera.json)."""
    if frame.ndim < 2 or (frame.shape[1], frame.shape[0]) != tuple(expected):
        found = f"{frame.shape[1]}x{frame.shape[0]}" if frame.ndim >= 2 else str(frame.shape)
        raise InputError(
            f"frame {index} is {found}, expected {expected[0]}x{expected[1]} like the others",
            where=where,
        )


def load_recording_frames(path: Path, config: HFSwinConfig) -> RecordingFrames:
    rec = Recording(path)
    n = len(rec)
    if not rec.has_masks:
        raise InputError("training needs masks/ (part classes) in every recording", where=str(path))
    size = tuple(config.input_size)
    lut = class_lut(config.parts)  # IKEA part id -> segmentation class
    rgb = np.empty((n, size[1], size[0], 3), dtype=np.uint8)
    seg = np.empty((n, size[1], size[0]), dtype=np.uint8)
    first = None
    seen = np.zeros(len(config.parts) + 1, dtype=np.int64)
    for i in range(n):
        frame = rec.rgb(i)
        mask = rec.mask(i)
        first = first or (frame.shape[1], frame.shape[0])
        check_frame_size(frame, first, i, str(path))
        check_frame_size(mask, first, i, str(path / "masks"))
        rgb[i] = resize_rgb(frame, size)
        seg[i] = resize_mask(lut[mask], size)
        seen += np.bincount(seg[i].ravel(), minlength=len(seen))
    actions, domain = frame_labels(rec, n)
    parts_seen = [p for k, p in enumerate(config.parts, start=1) if seen[k] > 0]
    return RecordingFrames(path, rgb, seg, actions, rec.fps, domain, parts_seen)


class FrameStore:
    """Lazily loaded, cached recordings."""

    def __init__(self, paths: list[Path], config: HFSwinConfig) -> None:
        self.paths = list(paths)
        self.config = config
        self._cache: dict[int, RecordingFrames] = {}
        self.lengths = [len(Recording(p)) for p in self.paths]

    def __len__(self) -> int:
        return len(self.paths)

    def recording(self, i: int) -> RecordingFrames:
        if i not in self._cache:
            self._cache[i] = load_recording_frames(self.paths[i], self.config)
        return self._cache[i]

    def batch(self, items: list[tuple[int, int]]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(rgb (B, h, w, 3), seg (B, h, w), actions (B,)) of (recording, frame) pairs."""
        rgb = np.stack([self.recording(r).rgb[f] for r, f in items])
        seg = np.stack([self.recording(r).seg[f] for r, f in items])
        act = np.array([self.recording(r).actions[f] for r, f in items], dtype=np.int64)
        return rgb, seg, act


def augment(images, masks, generator):
    """Colour jitter, random resized crop (scale 0.75-1) and horizontal flip, on a batch.

    images (B, 3, H, W) float in [0, 1], masks (B, H, W) long. A flip mirrors the masks with
    the image; the action labels stay as they are (no IKEA ASM action names a side).
    """
    import torch
    import torch.nn.functional as F

    B, _, H, W = images.shape
    dev = images.device

    def u(lo, hi, *shape):
        return lo + (hi - lo) * torch.rand(*shape, generator=generator).to(dev)

    scale = u(0.75, 1.0, B)
    aspect = u(0.9, 1.1, B)
    sx = scale * aspect.sqrt()
    sy = scale / aspect.sqrt()
    sx, sy = sx.clamp(max=1.0), sy.clamp(max=1.0)
    tx = (1 - sx) * u(-1.0, 1.0, B)
    ty = (1 - sy) * u(-1.0, 1.0, B)
    flip = torch.where(u(0.0, 1.0, B) < 0.5, -1.0, 1.0)
    theta = torch.zeros(B, 2, 3, device=dev)
    theta[:, 0, 0] = sx * flip
    theta[:, 0, 2] = tx
    theta[:, 1, 1] = sy
    theta[:, 1, 2] = ty
    grid = F.affine_grid(theta, (B, 3, H, W), align_corners=False)
    images = F.grid_sample(images, grid, mode="bilinear", align_corners=False)
    masks = (
        F.grid_sample(masks[:, None].float(), grid, mode="nearest", align_corners=False)[:, 0]
        .round()
        .long()
    )
    # colour: brightness, contrast, saturation, per-channel gain, noise
    bright = u(0.7, 1.3, B, 1, 1, 1)
    gray = images.mean(dim=1, keepdim=True)
    contrast = u(0.7, 1.3, B, 1, 1, 1)
    mean = gray.mean(dim=(2, 3), keepdim=True)
    sat = u(0.6, 1.4, B, 1, 1, 1)
    gain = u(0.9, 1.1, B, 3, 1, 1)
    images = gray + (images - gray) * sat
    images = mean + (images - mean) * contrast
    images = images * bright * gain
    images = images + 0.02 * torch.randn(images.shape, generator=generator).to(dev)
    return images.clamp(0.0, 1.0), masks


def class_weights(counts: np.ndarray, power: float = 0.5) -> np.ndarray:
    """Inverse ``power`` of the class frequency, mean 1 over the classes present, 0 for absent."""
    w = np.zeros(len(counts))
    present = counts > 0
    w[present] = (counts[present] / counts[present].sum()) ** -power
    w[present] /= w[present].mean()
    return w
