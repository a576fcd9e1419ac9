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

``python -m foonkit.synth.parts EXAMPLES_DIR [LACK_MESH_DIR]`` regenerates both folders:
the side table procedurally from its dimensions, the coffee table from the IKEA-Manual LACK
meshes (Y up, normalised units) rotated to Z up and scaled by :data:`LACK_SCALE` metres per
unit.
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from ..errors import InputError, UnknownName
from ..geometry import make_transform, matrix_to_pose, pose_to_matrix
from ..io.atomic import write_text_atomic
from ..io.jsonfile import load_json_file
from ..io.paths import inside
from ..io.quote import found_text
from ..io.urdf import urdf_meshes
from ..schema.common import Pose
from .mesh import Mesh, box, concatenate, cylinder, read_obj, write_obj

#: IKEA ASM part classes (mask ids); 0 is background (workbench, floor, the hand proxy).
PART_CLASSES = {"table_top": 1, "leg": 2, "shelf": 3}

#: Domain of the plan each furniture gives.
DOMAINS = {"side_table": "ikea_lack_side_table", "coffee_table": "ikea_lack_coffee_table"}

#: Side table dimensions in metres (top 35 x 35 cm as in the paper, section 4.3).
SIDE_TABLE = {
    "top_size": (0.35, 0.35, 0.04),
    "leg_size": (0.04, 0.04, 0.30),
    "screw_radius": 0.004,
    "screw_length": 0.03,
}

#: Metres per unit of the IKEA-Manual LACK meshes: the top is 1.569 units long and the LACK
#: coffee table is 90 cm long (0.90 / 1.569 = 0.5736); the total height 0.788 units then gives
#: 45.2 cm against IKEA's 45 cm, which confirms it. An inference, not an upstream value.
LACK_SCALE = 0.90 / 1.569

#: IKEA-Manual meshes are Y up; this rotation (+90 degrees about x) makes them Z up.
T_ZUP_YUP = np.array([[1.0, 0, 0, 0], [0, 0, -1.0, 0], [0, 1.0, 0, 0], [0, 0, 0, 1.0]])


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


# --------------------------------------------------------------------------- loading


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


# --------------------------------------------------------------------------- generation


def _urdf(name: str, mesh_file: str, size, center, mass: float) -> str:
    sx, sy, sz = size
    cx, cy, cz = center
    ixx, iyy, izz = (mass * (a**2 + b**2) / 12 for a, b in ((sy, sz), (sx, sz), (sx, sy)))
    return f"""<?xml version="1.0"?>
<!-- {name}: generated by foonkit.synth.parts; frame as documented in parts.json -->
<robot name="{name}">
  <link name="{name}">
    <inertial>
      <!-- at the part frame: pybullet places a base link by its inertial frame -->
      <origin xyz="0 0 0"/>
      <mass value="{mass:.3f}"/>
      <inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/>
    </inertial>
    <visual>
      <geometry><mesh filename="{mesh_file}" scale="1 1 1"/></geometry>
      <material name="wood"><color rgba="0.8 0.7 0.55 1"/></material>
    </visual>
    <collision>
      <origin xyz="{cx:.6f} {cy:.6f} {cz:.6f}"/>
      <geometry><box size="{sx:.6f} {sy:.6f} {sz:.6f}"/></geometry>
    </collision>
  </link>
</robot>
"""


def _site_json(site: Site) -> dict:
    r = lambda v: [round(float(x), 6) + 0.0 for x in v]  # noqa: E731
    return {"name": site.name, "position": r(site.position), "axis": r(site.axis)}


def _write_folder(folder: Path, name: str, models: dict, parts: list[dict], note: str) -> None:
    """Write OBJ + URDF per model and parts.json. ``models``: name -> (label, mesh, mass, sites)."""
    folder.mkdir(parents=True, exist_ok=True)
    model_json = {}
    for model_name, (label, mesh, mass, sites) in models.items():
        lo, hi = mesh.bounds()
        size, center = hi - lo, (hi + lo) / 2
        write_obj(mesh, folder / f"{model_name}.obj", f"{name} {model_name}, metres; {note}")
        write_text_atomic(
            folder / f"{model_name}.urdf",
            _urdf(model_name, f"{model_name}.obj", size, center, mass),
        )
        model_json[model_name] = {
            "label": label,
            "class_id": PART_CLASSES[label],
            "mesh": f"{model_name}.obj",
            "urdf": f"{model_name}.urdf",
            "size": [round(float(v), 6) for v in size],
            "sites": [_site_json(s) for s in sites],
        }
    doc = {
        "name": name,
        "domain": DOMAINS[name],
        "note": note,
        "models": model_json,
        "parts": parts,
    }
    write_text_atomic(folder / "parts.json", json.dumps(doc, indent=2, sort_keys=True) + "\n")


def _part_json(part_id: str, model: str, instance, T_top_part, site=None) -> dict:
    doc = {
        "id": part_id,
        "model": model,
        "instance": instance,
        "assembled_pose": matrix_to_pose(T_top_part, "object:table_top", 6).model_dump(mode="json"),
    }
    if site:
        doc["site"] = site
    return doc


def hole_sites(corners) -> list[Site]:
    """One hole per leg position on the underside of the top; the axis points out of it."""
    return [Site(f"hole{k}", tuple(c), (0.0, 0.0, -1.0)) for k, c in enumerate(corners, start=1)]


def write_side_table(folder: str | Path) -> None:
    """The IKEA side table, procedurally: a 35 x 35 cm top and four square legs with a screw."""
    folder = Path(folder)
    tx, ty, tz = SIDE_TABLE["top_size"]
    lx, ly, lz = SIDE_TABLE["leg_size"]
    r, s = SIDE_TABLE["screw_radius"], SIDE_TABLE["screw_length"]
    top = box((tx, ty, tz))
    leg = concatenate([box((lx, ly, lz), (0.0, 0.0, -lz / 2)), cylinder(r, 0.0, s)])
    inset_x, inset_y = tx / 2 - lx / 2, ty / 2 - ly / 2
    corners = [
        (sx * inset_x, sy * inset_y, -tz / 2) for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1))
    ]
    models = {
        "table_top": ("table_top", top, 2.0, hole_sites(corners)),
        "leg": ("leg", leg, 0.4, [Site("screw", (0.0, 0.0, 0.0), (0.0, 0.0, 1.0))]),
    }
    parts = [_part_json("table_top", "table_top", None, np.eye(4))]
    for k, c in enumerate(corners, start=1):
        parts.append(_part_json(f"leg#{k}", "leg", k, make_transform(c), f"hole{k}"))
    note = (
        "procedural from dimensions (foonkit.synth.parts.SIDE_TABLE): top "
        f"{tx} x {ty} x {tz} m, legs {lx} x {ly} x {lz} m with a screw r={r} m, l={s} m"
    )
    _write_folder(folder, "side_table", models, parts, note)


def write_coffee_table(folder: str | Path, lack_dir: str | Path) -> None:
    """The LACK coffee table from the IKEA-Manual meshes 00 (top), 01 (shelf), 02-05 (legs)."""
    folder, lack_dir = Path(folder), Path(lack_dir)
    S = np.diag([LACK_SCALE, LACK_SCALE, LACK_SCALE, 1.0]) @ T_ZUP_YUP
    raw = {k: read_obj(lack_dir / f"{k:02d}.obj").transformed(S) for k in range(6)}
    top_lo, top_hi = raw[0].bounds()
    T_world_top = make_transform((top_lo + top_hi) / 2)  # assembled frame of the source meshes
    # the top's mesh in its own frame; legs: origin at the centre of their upper end
    top = raw[0].transformed(np.linalg.inv(T_world_top))
    shelf_lo, shelf_hi = raw[1].bounds()
    T_world_shelf = make_transform((shelf_lo + shelf_hi) / 2)
    shelf = raw[1].transformed(np.linalg.inv(T_world_shelf))
    leg_T = []
    for k in range(2, 6):
        lo, hi = raw[k].bounds()
        leg_T.append(make_transform(((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, hi[2])))
    # the four legs are the same mesh up to translation; keep the first one as the model
    leg = raw[2].transformed(np.linalg.inv(leg_T[0]))
    inv_top = np.linalg.inv(T_world_top)
    T_top_legs = [inv_top @ T for T in leg_T]
    # number legs like the side table: (+x,+y), (-x,+y), (-x,-y), (+x,-y)
    order = sorted(
        range(4), key=lambda i: np.arctan2(T_top_legs[i][1, 3], T_top_legs[i][0, 3]) % (2 * np.pi)
    )
    T_top_legs = [T_top_legs[i] for i in order]
    tz = (top_hi - top_lo)[2]
    corners = [(T[0, 3], T[1, 3], -tz / 2) for T in T_top_legs]
    models = {
        "table_top": ("table_top", top, 4.0, hole_sites(corners)),
        "leg": ("leg", leg, 0.8, [Site("screw", (0.0, 0.0, 0.0), (0.0, 0.0, 1.0))]),
        "shelf": ("shelf", shelf, 2.0, []),
    }
    parts = [_part_json("table_top", "table_top", None, np.eye(4))]
    for k, T in enumerate(T_top_legs, start=1):
        parts.append(_part_json(f"leg#{k}", "leg", k, T, f"hole{k}"))
    parts.append(_part_json("shelf", "shelf", None, inv_top @ T_world_shelf))
    note = (
        "IKEA-Manual Table/lack meshes 00-05 (CC-BY-4.0, IKEA-Manuals-at-Work), Y up -> Z up, "
        f"scaled {LACK_SCALE:.6f} m/unit (0.90 m / 1.569 units)"
    )
    _write_folder(folder, "coffee_table", models, parts, note)


def main(argv: list[str]) -> int:
    examples = Path(argv[0]) if argv else Path("examples/ikea")
    lack = Path(argv[1]) if len(argv) > 1 else Path("../shared/data/ikea_manual/parts/Table/lack")
    write_side_table(examples / "side_table")
    if lack.is_dir():
        write_coffee_table(examples / "coffee_table", lack)
    else:
        print(f"skipped the coffee table: no LACK meshes at {lack}", file=sys.stderr)
    from .scenes import write_default_scenes

    write_default_scenes(examples)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main(sys.argv[1:]))
