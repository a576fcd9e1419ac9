"""Model configurations of the pose estimator: the paper's (``full``), a CPU one (``small``)
and the original DenseFusion as an ablation (``densefusion``: PointNet geometry, one-way
pixel-to-point fusion), trained and sized like ``small``.

Radii are metres (the point clouds are in the camera frame, centred on their mean): furniture
parts are 4 cm to 90 cm across, so the three scales of each set-abstraction level go from a
leg's width to a table top's half-size.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field

from foonkit.errors import InputError, UnknownName


@dataclass(frozen=True)
class SetAbstraction:
    """One PointNet++ multi-scale-grouping level: centroids, radii, neighbours, MLP widths."""

    centroids: int
    radii: tuple[float, ...]
    neighbours: tuple[int, ...]
    mlps: tuple[tuple[int, ...], ...]


@dataclass(frozen=True)
class PoseConfig:
    name: str
    geometry: str  #: "pointnet2" (PointNet++ MSG) or "pointnet" (DenseFusion's per-point MLP)
    fusion: str  #: "bidirectional" (pixel<->point over K neighbours) or "dense" (one-way)
    points: int  #: points sampled in an object's mask
    crop: int  #: side of the square RGB crop fed to the pixel network (pixels)
    pixel_widths: tuple[int, ...]  #: encoder widths of the pixel network, one per scale
    pixel_dim: int  #: per-pixel embedding (d_pi)
    geometry_dim: int  #: per-point embedding (d_geo)
    set_abstractions: tuple[SetAbstraction, ...]
    propagation: tuple[int, ...]  #: widths of the feature-propagation MLPs (deepest first)
    neighbours: int  #: K of the point-pixel fusion
    fused_dim: int  #: width of a fused point / pixel feature
    global_dim: int  #: the global feature
    head: tuple[int, ...]  #: hidden widths of the rotation / translation / confidence heads
    model_points: int  #: points on the object model in the loss
    loss: str = "symmetry"  #: "symmetry" (min over the part's symmetries), "adds", "add"
    w: float = 0.015  #: confidence regulariser of the loss (DenseFusion)
    lr: float = 1e-3
    batch: int = 32
    epochs: int = 12
    refine: int = 10  #: ICP refinement iterations at inference (0 = off)
    stride: int = 1  #: train on every stride-th frame of each recording
    extra: dict = field(default_factory=dict)

    @property
    def feature_grid(self) -> int:
        """Side of the pixel-embedding map (the decoder stops at half the crop)."""
        return self.crop // 2

    def to_json(self) -> str:
        return json.dumps(asdict(self), sort_keys=True)

    @classmethod
    def from_json(cls, text: str, where: str = "") -> PoseConfig:
        try:
            data = json.loads(text)
            data["set_abstractions"] = tuple(
                SetAbstraction(
                    s["centroids"],
                    tuple(s["radii"]),
                    tuple(s["neighbours"]),
                    tuple(tuple(m) for m in s["mlps"]),
                )
                for s in data["set_abstractions"]
            )
            for key in ("pixel_widths", "propagation", "head"):
                data[key] = tuple(data[key])
            return cls(**data)
        except (ValueError, KeyError, TypeError) as exc:
            raise InputError(f"malformed pose model config: {exc!r}", where=where) from None


_SMALL_SA = (
    SetAbstraction(32, (0.02, 0.05, 0.12), (8, 8, 8), ((16, 32),) * 3),
    SetAbstraction(8, (0.05, 0.12, 0.3), (8, 8, 8), ((32, 64),) * 3),
)

_FULL_SA = (
    SetAbstraction(
        512, (0.02, 0.05, 0.12), (16, 32, 64), ((32, 32, 64), (64, 64, 128), (64, 96, 128))
    ),
    SetAbstraction(
        128, (0.05, 0.12, 0.3), (16, 32, 64), ((64, 64, 128), (128, 128, 256), (128, 128, 256))
    ),
    SetAbstraction(
        32, (0.12, 0.3, 0.6), (16, 32, 64), ((128, 196, 256), (128, 196, 256), (128, 196, 256))
    ),
)

CONFIGS: dict[str, PoseConfig] = {
    "small": PoseConfig(
        name="small",
        geometry="pointnet2",
        fusion="bidirectional",
        points=128,
        crop=48,
        pixel_widths=(8, 16, 32, 32),
        pixel_dim=32,
        geometry_dim=32,
        set_abstractions=_SMALL_SA,
        propagation=(64,),
        neighbours=8,
        fused_dim=32,
        global_dim=64,
        head=(64,),
        model_points=48,
        batch=16,
        epochs=40,
        stride=8,
    ),
    "full": PoseConfig(
        name="full",
        geometry="pointnet2",
        fusion="bidirectional",
        points=1024,
        crop=128,
        pixel_widths=(64, 128, 256, 512),
        pixel_dim=1024,
        geometry_dim=1024,
        set_abstractions=_FULL_SA,
        propagation=(512, 512, 1024),
        neighbours=16,
        fused_dim=512,
        global_dim=1024,
        head=(640, 256, 128),
        model_points=500,
        lr=1e-4,
        batch=8,
        epochs=50,
    ),
    "densefusion": PoseConfig(
        name="densefusion",
        geometry="pointnet",
        fusion="dense",
        points=128,
        crop=48,
        pixel_widths=(8, 16, 32, 32),
        pixel_dim=32,
        geometry_dim=32,
        set_abstractions=(),
        propagation=(),
        neighbours=8,
        fused_dim=32,
        global_dim=64,
        head=(64,),
        model_points=48,
        batch=16,
        epochs=40,
        stride=8,
    ),
}


def get_config(name: str) -> PoseConfig:
    if name not in CONFIGS:
        raise UnknownName("pose config", name, CONFIGS)
    return CONFIGS[name]
