"""Object models: points on the part meshes named in a furniture's parts.json, and each
part's symmetries.

An object model is keyed ``furniture/model`` (``side_table/leg``). Its symmetries are the
proper rotations of the cube group about the centre of the mesh's bounding box that map the
surface onto itself (a dense surface sample lands within the sampling spacing of another):
a square leg has four (about its axis), the square side-table top eight, the LACK coffee
table's parts fewer or none. A pose ``T`` and ``T @ g`` look the same for every symmetry
``g``; the loss and the metrics treat them alike.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import cache

import numpy as np

from foonkit.errors import InputError
from foonkit.io.furniture import DOMAINS, Furniture, PartModel, load_furniture
from foonkit.io.mesh import sample_surface
from foonkit.resources import bundled_furniture, furniture_dir


@dataclass(frozen=True)
class ObjectModel:
    key: str  #: ``furniture/model``
    label: str  #: part class (``leg``)
    points: np.ndarray  #: (M, 3) surface points in the part frame, metres
    normals: np.ndarray  #: (M, 3) the surface normal at each point (unit)
    symmetries: np.ndarray  #: (G, 4, 4) transforms T_part_part' with the identity first
    diameter: float
    #: (G', 4, 4) the symmetries and the rotations that map all but a small detail onto the
    #: surface (a leg end over end: only its screw tells the ends apart), symmetries first
    near_symmetries: np.ndarray | None = None

    def sample(self, count: int, seed: int = 0) -> np.ndarray:
        """``count`` of the model points, the same ones for the same seed."""
        rng = np.random.default_rng(seed)
        idx = rng.choice(len(self.points), size=count, replace=count > len(self.points))
        return self.points[idx]


def _cube_rotations() -> list[np.ndarray]:
    out = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1.0, -1.0), repeat=3):
            R = np.zeros((3, 3))
            for row, (col, s) in enumerate(zip(perm, signs, strict=True)):
                R[row, col] = s
            if np.linalg.det(R) > 0:
                out.append(R)
    # identity first, then a fixed order
    out.sort(key=lambda R: (not np.allclose(R, np.eye(3)), tuple(R.flatten())))
    return out


def find_symmetries(
    mesh, samples: int = 6000, seed: int = 0, quantile: float = 0.99, centroid: bool = False
) -> np.ndarray:
    """(G, 4, 4) rotations of the cube group about the bounding-box centre (``centroid``: the
    centre of the surface, which a small detail at one end hardly moves) that map the mesh
    surface onto itself (``quantile`` of a surface sample lands on it), identity first."""
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(seed)
    a = sample_surface(mesh, samples, rng)
    b = sample_surface(mesh, 2 * samples, rng)
    tree = cKDTree(b)
    lo, hi = mesh.bounds()
    centre = b.mean(axis=0) if centroid else (lo + hi) / 2
    noise = np.quantile(tree.query(a)[0], 0.99)
    tolerance = 2.0 * noise + 1e-3
    found = []
    for R in _cube_rotations():
        mapped = (a - centre) @ R.T + centre
        if np.quantile(tree.query(mapped)[0], quantile) <= tolerance:
            T = np.eye(4)
            T[:3, :3] = R
            T[:3, 3] = centre - R @ centre
            found.append(T)
    return np.stack(found)


def sample_with_normals(mesh, count: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``count`` points spread uniformly over the surface and the normal of the triangle
    each lies on."""
    rng = np.random.default_rng(seed)
    a, b, c = (mesh.vertices[mesh.triangles[:, k]] for k in range(3))
    cross = np.cross(b - a, c - a)
    areas = 0.5 * np.linalg.norm(cross, axis=1)
    chosen = rng.choice(len(areas), size=count, p=areas / areas.sum())
    r1, r2 = rng.random(count), rng.random(count)
    flip = r1 + r2 > 1.0
    r1[flip], r2[flip] = 1.0 - r1[flip], 1.0 - r2[flip]
    a, b, c = a[chosen], b[chosen], c[chosen]
    points = a + r1[:, None] * (b - a) + r2[:, None] * (c - a)
    normals = cross[chosen] / np.maximum(
        np.linalg.norm(cross[chosen], axis=1, keepdims=True), 1e-12
    )
    return points, normals


#: A rotation that maps this share of the surface onto itself is a near symmetry.
NEAR_QUANTILE = 0.9


def _with_near(symmetries: np.ndarray, near: np.ndarray) -> np.ndarray:
    """The symmetries, then the near symmetries that are not among them."""
    extra = [
        g for g in near if not any(np.allclose(g[:3, :3], s[:3, :3], atol=1e-6) for s in symmetries)
    ]
    return np.concatenate([symmetries, np.array(extra).reshape(-1, 4, 4)])


def _model(furniture: str, model: PartModel, count: int) -> ObjectModel:
    mesh = model.mesh
    symmetries = find_symmetries(mesh)
    points, normals = sample_with_normals(mesh, count)
    lo, hi = mesh.bounds()
    return ObjectModel(
        key=f"{furniture}/{model.name}",
        label=model.label,
        points=points,
        normals=normals,
        symmetries=symmetries,
        diameter=float(np.linalg.norm(hi - lo)),
        near_symmetries=_with_near(
            symmetries, find_symmetries(mesh, quantile=NEAR_QUANTILE, centroid=True)
        ),
    )


@cache
def furniture_models(name: str, count: int = 2000) -> dict[str, ObjectModel]:
    """Object models of a bundled furniture, keyed ``furniture/model``."""
    furniture = load_furniture(furniture_dir(name))
    return {m.key: m for m in (_model(name, pm, count) for pm in furniture.models.values())}


@cache
def dense_surface(key: str, spacing: float = 0.0015):
    """A ``cKDTree`` of the surface of model ``key`` sampled about every ``spacing`` metres
    (at most 500,000 points), for ADD-S without a sampling floor."""
    from scipy.spatial import cKDTree

    furniture, _, name = key.partition("/")
    mesh = bundled_furniture_object(furniture).models[name].mesh
    a, b, c = (mesh.vertices[mesh.triangles[:, k]] for k in range(3))
    area = float(0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum())
    count = int(min(500_000, max(2000, area / spacing**2)))
    return cKDTree(sample_with_normals(mesh, count, seed=1)[0])


@cache
def bundled_furniture_object(name: str) -> Furniture:
    return load_furniture(furniture_dir(name))


def all_models(names: tuple[str, ...] | None = None) -> dict[str, ObjectModel]:
    """Object models of several bundled furniture (all of them by default), sorted by key."""
    out: dict[str, ObjectModel] = {}
    for name in names or tuple(bundled_furniture()):
        out.update(furniture_models(name))
    return dict(sorted(out.items()))


def furniture_of_domain(domain: str | None, where: str = "") -> str:
    """The bundled furniture whose plans use ``domain`` (``ikea_lack_side_table`` ->
    ``side_table``)."""
    for name, dom in DOMAINS.items():
        if dom == domain:
            return name
    raise InputError(
        f"expected a recording of bundled furniture (domains "
        f"{', '.join(sorted(DOMAINS.values()))}), found domain {domain!r}: no part models "
        "to estimate poses with",
        where=where,
    )


def model_key(furniture: str, part_id: str) -> str:
    """``side_table``, ``leg#2`` -> ``side_table/leg`` (the part's model in parts.json)."""
    return f"{furniture}/{bundled_furniture_object(furniture).part(part_id).model.name}"
