"""Model configurations of the Hierarchical Fusion Swin-T recognizer.

``t`` is the paper's network: Swin-T (C = 96, depths 2-2-6-2, heads 3-6-12-24, window 7) with a
Hierarchical Feature Fusion module after stages 2-4. ``small`` is the CPU configuration the
bundled model uses (C = 32, depths 2-2-2-2, window 4, 128 x 96 input, a segmentation refiner
at 256 x 192, a temporal window of 63 steps at 4 fps). ``tiny`` is for tests
and smoke runs. ``fusion = "none"`` gives the plain Swin-T baseline (``t-plain``,
``small-plain``). A config travels inside every weights file (safetensors metadata), so a
file always says what network it holds.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass

from foonkit.errors import InputError, UnknownName

FUSIONS = ("sum", "concat", "none")


@dataclass(frozen=True)
class HFSwinConfig:
    """Everything that fixes the network's shape, plus the training defaults."""

    name: str
    # Swin backbone (Microsoft's names and meaning)
    embed_dim: int = 96
    depths: tuple[int, ...] = (2, 2, 6, 2)
    num_heads: tuple[int, ...] = (3, 6, 12, 24)
    window_size: int = 7
    patch_size: int = 4
    mlp_ratio: float = 4.0
    drop_path_rate: float = 0.2
    imagenet_classes: int = 0  #: size of the backbone's ImageNet head (1000 for ``t``; unused)
    # Hierarchical Feature Fusion: "sum", "concat" (+ linear) or "none" (plain Swin)
    fusion: str = "sum"
    fusion_feeds_next: bool = False  #: the fused map (not the plain one) goes on to the next stage
    # heads
    seg_dim: int = 32  #: common width of the segmentation head
    seg_final_dim: int = 16  #: width after the final x4 patch expanding
    refine_dim: int = 0  #: width of the segmentation refiner (0: none, the paper's head alone)
    refine_scale: int = 2  #: the refiner works at this multiple of the input size
    refine_epochs: int = 4
    feature_dim: int = 256  #: per-frame feature for the action heads
    pool_grid: tuple[int, int] = (3, 4)  #: (rows, cols) of the pooled stage-4 map
    temporal: bool = True  #: train a temporal head over per-frame features
    temporal_dim: int = 128
    temporal_dilations: tuple[int, ...] = (1, 2, 4)  #: 3-tap convs: window 1 + 2 * sum(dil)
    # input
    input_size: tuple[int, int] = (160, 120)  #: (width, height) the frames are resized to
    fps: float = 8.0  #: frame rate the temporal head works at (features are resampled to it)
    parts: tuple[str, ...] = ("table_top", "leg", "shelf")  #: segmented part classes
    # training defaults
    epochs: int = 3
    frame_stride: int = 1  #: an epoch visits every n-th frame (a random offset per epoch)
    batch_size: int = 16
    lr: float = 1e-3
    weight_decay: float = 0.05
    warmup_fraction: float = 0.05
    temporal_epochs: int = 40
    temporal_lr: float = 2e-3
    seg_weight: float = 1.0

    def __post_init__(self) -> None:
        if self.fusion not in FUSIONS:
            raise UnknownName("fusion", self.fusion, FUSIONS)
        if len(self.depths) != len(self.num_heads):
            raise InputError(
                f"config {self.name!r}: {len(self.depths)} depths but {len(self.num_heads)} heads"
            )

    @property
    def num_stages(self) -> int:
        return len(self.depths)

    def stage_dims(self) -> list[int]:
        return [self.embed_dim * 2**i for i in range(self.num_stages)]

    @property
    def refine_size(self) -> tuple[int, int] | None:
        """(width, height) the refiner works at, None without one."""
        if self.refine_dim <= 0:
            return None
        return (self.input_size[0] * self.refine_scale, self.input_size[1] * self.refine_scale)

    @property
    def temporal_window(self) -> int:
        """Frames (at ``fps``) the temporal head sees around each frame."""
        return 1 + 2 * sum(self.temporal_dilations) if self.temporal else 1

    @property
    def seg_classes(self) -> list[str]:
        return ["background", *self.parts]

    def to_json(self) -> str:
        return json.dumps(dataclasses.asdict(self), sort_keys=True)

    @classmethod
    def from_json(cls, text: str, where: str = "") -> HFSwinConfig:
        try:
            data = json.loads(text)
            if not isinstance(data, dict):
                raise ValueError(f"expected a JSON object, found {type(data).__name__}")
            names = {f.name for f in dataclasses.fields(cls)}
            unknown = sorted(set(data) - names)
            if unknown:
                raise ValueError(f"unknown config field {unknown[0]!r}")
            for key, value in data.items():
                if isinstance(value, list):
                    data[key] = tuple(value)
            return cls(**data)
        except (ValueError, TypeError, RecursionError) as exc:
            message = " ".join(str(exc).split())[:160]
            raise InputError(
                f"malformed model config in the weights file: {message}", where=where
            ) from None

    def replace(self, **changes) -> HFSwinConfig:
        return dataclasses.replace(self, **changes)


_T = HFSwinConfig(
    name="t",
    input_size=(320, 240),
    imagenet_classes=1000,
    seg_dim=96,
    seg_final_dim=32,
    feature_dim=512,
    temporal_dim=256,
    batch_size=16,
    lr=2e-4,
)
_SMALL = HFSwinConfig(
    name="small",
    embed_dim=32,
    depths=(2, 2, 2, 2),
    num_heads=(1, 2, 4, 8),
    window_size=4,
    drop_path_rate=0.1,
    input_size=(128, 96),
    fps=4.0,
    temporal_dilations=(1, 2, 4, 8, 16),
    temporal_epochs=200,
    refine_dim=16,
    epochs=1,
    frame_stride=2,
    batch_size=8,
)
_TINY = HFSwinConfig(
    name="tiny",
    embed_dim=16,
    depths=(1, 1, 1, 1),
    num_heads=(1, 1, 2, 2),
    window_size=4,
    drop_path_rate=0.0,
    seg_dim=16,
    seg_final_dim=8,
    feature_dim=32,
    pool_grid=(2, 2),
    temporal_dim=16,
    temporal_dilations=(1, 2),
    refine_dim=8,
    refine_scale=1,
    refine_epochs=1,
    input_size=(64, 48),
    epochs=1,
    batch_size=8,
    temporal_epochs=5,
)

CONFIGS: dict[str, HFSwinConfig] = {
    "t": _T,
    "t-plain": _T.replace(name="t-plain", fusion="none"),
    "small": _SMALL,
    "small-plain": _SMALL.replace(name="small-plain", fusion="none"),
    "tiny": _TINY,
}


def get_config(name: str) -> HFSwinConfig:
    if name not in CONFIGS:
        raise UnknownName("hfswin config", name, CONFIGS)
    return CONFIGS[name]
