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

import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from ..errors import InputError, UnknownName
from ..geometry import pose_to_matrix
from ..schema.common import Pose
from .jsonfile import load_json_file
from .mesh import Mesh, read_obj
from .paths import inside
from .quote import found_text
from .urdf import urdf_meshes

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


def load_furniture(path: str | Path, allow_outside: bool = False) -> Furniture:
    """Read ``parts.json`` (or the folder holding it), checked: the meshes and URDFs it names
    (and the meshes those URDFs name) must be files inside its folder unless
    ``allow_outside``; every mesh is read here, so a broken one fails before any rendering."""
    path = Path(path)
    if path.is_dir():
        path = path / "parts.json"
    if not path.is_file():
        raise InputError("no furniture file (parts.json) here", where=str(path))
    data = load_json_file(path, "furniture file")
    folder = path.parent

    def named(name: object, what: str, base: Path = folder) -> Path:
        file, outside = inside(base, name, allow_outside)
        if outside is not None:
            raise InputError(f"{what}: {outside} (or pass --allow-outside-files)", where=str(path))
        if not file.is_file():
            raise InputError(f"{what}: file {found_text(name)} not found", where=str(path))
        return file

    try:
        models = {}
        for name, m in data["models"].items():
            if m["label"] not in PART_CLASSES:
                raise InputError(
                    f"model {found_text(name)}: label {found_text(m['label'])} is not a part "
                    f"class ({', '.join(PART_CLASSES)})",
                    where=str(path),
                )
            urdf_file = named(m["urdf"], f"model {found_text(name)} urdf")
            for mesh in urdf_meshes(urdf_file):
                named(mesh, f"the URDF of model {found_text(name)}", urdf_file.parent)
            size = tuple(float(v) for v in m["size"])
            if len(size) != 3 or not all(math.isfinite(v) and v > 0 for v in size):
                raise ValueError(f"model {name!r}: size must be 3 positive numbers")
            models[name] = PartModel(
                name=name,
                label=m["label"],
                mesh_file=named(m["mesh"], f"model {found_text(name)} mesh"),
                urdf_file=urdf_file,
                size=size,
                sites=[Site(s["name"], _vec3(s["position"]), _vec3(s["axis"])) for s in m["sites"]],
            )
            models[name].mesh  # noqa: B018 - read now: a broken mesh fails before rendering
        parts = []
        for p in data["parts"]:
            pose = Pose.model_validate(p["assembled_pose"])
            if not pose.is_finite():
                raise ValueError(f"part {p['id']!r}: assembled_pose is not finite")
            parts.append(
                PartInstance(
                    id=p["id"],
                    model=models[p["model"]],
                    instance=p.get("instance"),
                    T_top_part=pose_to_matrix(pose),
                    site=p.get("site"),
                )
            )
        return Furniture(data["name"], data["domain"], folder, models, parts)
    except KeyError as exc:
        raise InputError(
            f"malformed furniture file: no {found_text(exc.args[0])} where one is expected",
            where=str(path),
        ) from None
    except (TypeError, ValueError, AttributeError) as exc:
        message = " ".join(str(exc).split())[:160]
        raise InputError(f"malformed furniture file: {message}", where=str(path)) from None


def _vec3(value) -> tuple[float, float, float]:
    out = tuple(float(v) for v in value)
    if len(out) != 3 or not all(math.isfinite(v) for v in out):
        raise ValueError(f"expected 3 finite numbers, found {found_text(value)}")
    return out
