"""Furniture part models: geometry, connection sites and assembled relative poses.

A furniture folder (``examples/ikea/side_table/``, ``examples/ikea/coffee_table/``) holds one
OBJ mesh and one URDF per part model and ``parts.json``, which lists

- the part models (label, IKEA ASM class id, files, connection sites: a name, a position and
  an axis in the part frame), and
- the part instances (``table_top``, ``leg#1`` ...) with their assembled pose relative to the
  table top (``frame = "object:table_top"``) and the site of the top they connect to.

Part frames: the table top's origin is the centre of its slab, z along the top surface normal.
A leg's origin is the centre of the end that meets the top, +z along the leg axis pointing out
of that end (for the side table the screw sticks out along +z from there); assembled, the leg
frame sits on its hole on the underside of the top with the same orientation as the top.
``foonkit.synth.parts`` writes these folders.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from ..errors import InputError, UnknownName
from ..geometry import pose_to_matrix
from ..schema.common import Pose
from .mesh import Mesh, read_obj

#: IKEA ASM part classes (mask ids); 0 is background (workbench, floor, the hand proxy).
PART_CLASSES = {"table_top": 1, "leg": 2, "shelf": 3}

#: Domain of the plan each furniture gives.
DOMAINS = {"side_table": "ikea_lack_side_table", "coffee_table": "ikea_lack_coffee_table"}


@dataclass(frozen=True)
class Site:
    """A connection site in the part frame: a hole on the top or a screw on a leg."""

    name: str
    position: tuple[float, float, float]
    axis: tuple[float, float, float]


@dataclass
class PartModel:
    name: str
    label: str
    mesh_file: Path
    urdf_file: Path
    size: tuple[float, float, float]
    sites: list[Site] = field(default_factory=list)

    @property
    def class_id(self) -> int:
        return PART_CLASSES[self.label]

    @cached_property
    def mesh(self) -> Mesh:
        return read_obj(self.mesh_file)


@dataclass
class PartInstance:
    id: str  # "table_top", "leg#2"
    model: PartModel
    instance: int | None
    T_top_part: np.ndarray  # assembled pose relative to the table top
    site: str | None = None  # the site of the top it connects to

    @property
    def label(self) -> str:
        return self.model.label


@dataclass
class Furniture:
    name: str
    domain: str
    folder: Path
    models: dict[str, PartModel]
    parts: list[PartInstance]

    def part(self, part_id: str) -> PartInstance:
        for p in self.parts:
            if p.id == part_id:
                return p
        raise UnknownName("part", part_id, [p.id for p in self.parts])

    @property
    def legs(self) -> list[PartInstance]:
        return [p for p in self.parts if p.label == "leg"]

    def by_label(self, label: str) -> list[PartInstance]:
        return [p for p in self.parts if p.label == label]


def load_furniture(path: str | Path) -> Furniture:
    """Read ``parts.json`` (or the folder holding it)."""
    path = Path(path)
    if path.is_dir():
        path = path / "parts.json"
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError("no furniture file (parts.json) here", where=str(path)) from None
    except (OSError, ValueError) as exc:
        raise InputError(f"cannot read the furniture file: {exc}", where=str(path)) from None
    folder = path.parent
    try:
        models = {
            name: PartModel(
                name=name,
                label=m["label"],
                mesh_file=folder / m["mesh"],
                urdf_file=folder / m["urdf"],
                size=tuple(m["size"]),
                sites=[Site(s["name"], tuple(s["position"]), tuple(s["axis"])) for s in m["sites"]],
            )
            for name, m in data["models"].items()
        }
        parts = [
            PartInstance(
                id=p["id"],
                model=models[p["model"]],
                instance=p.get("instance"),
                T_top_part=pose_to_matrix(Pose.model_validate(p["assembled_pose"])),
                site=p.get("site"),
            )
            for p in data["parts"]
        ]
        return Furniture(data["name"], data["domain"], folder, models, parts)
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"malformed furniture file: {exc!r}", where=str(path)) from None
