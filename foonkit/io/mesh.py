"""Triangle meshes: procedural boxes and cylinders, Wavefront OBJ reading and writing, and
surface sampling (for tests and pose metrics).

A mesh is vertices (N, 3) in metres, triangles (M, 3) of vertex indices, and one normal per
vertex (N, 3). Flat-shaded shapes repeat corner vertices so that each face has its own normal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from .jsonfile import load_text


@dataclass
class Mesh:
    vertices: np.ndarray  # (N, 3) float
    triangles: np.ndarray  # (M, 3) int
    normals: np.ndarray  # (N, 3) float, unit

    def transformed(self, T) -> Mesh:
        T = np.asarray(T, dtype=float)
        return Mesh(
            self.vertices @ T[:3, :3].T + T[:3, 3], self.triangles, self.normals @ T[:3, :3].T
        )

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.vertices.min(axis=0), self.vertices.max(axis=0)


def concatenate(meshes: list[Mesh]) -> Mesh:
    vertices, triangles, normals, offset = [], [], [], 0
    for m in meshes:
        vertices.append(m.vertices)
        triangles.append(m.triangles + offset)
        normals.append(m.normals)
        offset += len(m.vertices)
    return Mesh(np.concatenate(vertices), np.concatenate(triangles), np.concatenate(normals))


def box(size, center=(0.0, 0.0, 0.0)) -> Mesh:
    """An axis-aligned box, flat shaded (4 vertices per face)."""
    half = np.asarray(size, dtype=float) / 2.0
    c = np.asarray(center, dtype=float)
    vertices, triangles, normals = [], [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            n = np.zeros(3)
            n[axis] = sign
            u, v = np.zeros(3), np.zeros(3)
            u[(axis + 1) % 3], v[(axis + 2) % 3] = 1.0, 1.0
            if sign < 0:
                u, v = v, u  # keep the winding counter-clockwise seen from outside
            base = len(vertices)
            for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                vertices.append(c + half * (n + a * u + b * v))
                normals.append(n)
            triangles += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
    return Mesh(np.array(vertices), np.array(triangles), np.array(normals))


def cylinder(radius: float, z0: float, z1: float, segments: int = 12) -> Mesh:
    """A closed cylinder along z from ``z0`` to ``z1``, smooth sides and flat caps."""
    angles = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    ring = np.stack([np.cos(angles), np.sin(angles), np.zeros(segments)], axis=1)
    vertices, triangles, normals = [], [], []
    # sides: bottom ring then top ring, normals radial
    for z in (z0, z1):
        vertices += list(ring * radius + [0.0, 0.0, z])
        normals += list(ring)
    for i in range(segments):
        j = (i + 1) % segments
        triangles += [(i, j, segments + j), (i, segments + j, segments + i)]
    # caps: a centre vertex and a ring each, normals along -z / +z
    for z, nz in ((z0, -1.0), (z1, 1.0)):
        centre = len(vertices)
        vertices.append([0.0, 0.0, z])
        normals.append([0.0, 0.0, nz])
        vertices += list(ring * radius + [0.0, 0.0, z])
        normals += [[0.0, 0.0, nz]] * segments
        for i in range(segments):
            a, b = centre + 1 + i, centre + 1 + (i + 1) % segments
            triangles.append((centre, b, a) if nz < 0 else (centre, a, b))
    return Mesh(np.array(vertices), np.array(triangles), np.array(normals))


def write_obj(mesh: Mesh, path: str | Path, comment: str = "") -> None:
    """Write a mesh as OBJ text (v, vn, f v//vn), 6 decimals, deterministic."""
    from .atomic import write_text_atomic

    lines = [f"# {line}" for line in comment.splitlines()]
    lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in mesh.vertices + 0.0]
    lines += [f"vn {x:.6f} {y:.6f} {z:.6f}" for x, y, z in mesh.normals + 0.0]
    lines += [f"f {a + 1}//{a + 1} {b + 1}//{b + 1} {c + 1}//{c + 1}" for a, b, c in mesh.triangles]
    write_text_atomic(path, "\n".join(lines) + "\n")


#: Bytes of an OBJ mesh foonkit reads (the bundled part meshes are under 20 KB).
MAX_OBJ_BYTES = 64 << 20


def read_obj(path: str | Path) -> Mesh:
    """Read the vertices and faces of an OBJ file (polygons are fanned into triangles).

    Vertex normals are taken from the file when each vertex has one consistent normal,
    otherwise they are zero (only the renderer uses them, and it reads the file itself).
    A file that is not such a mesh (garbage, no faces, an index beyond the vertices, a number
    that is not finite) is an ``InputError`` naming the line.
    """
    path = Path(path)
    text = load_text(path, MAX_OBJ_BYTES)
    vertices, normals_in, triangles = [], [], []
    normal_of: dict[int, int] = {}
    for lineno, raw in enumerate(text.splitlines(), 1):
        parts = raw.split()
        if not parts or parts[0].startswith("#"):
            continue
        try:
            if parts[0] == "v":
                vertices.append(_finite(parts[1:4]))
            elif parts[0] == "vn":
                normals_in.append(_finite(parts[1:4]))
            elif parts[0] == "f":
                if len(parts) < 4:
                    raise ValueError("a face needs at least 3 corners")
                corners = []
                for item in parts[1:]:
                    fields = item.split("/")
                    vi = _index(fields[0], len(vertices), "vertex")
                    corners.append(vi)
                    if len(fields) == 3 and fields[2]:
                        normal_of[vi] = _index(fields[2], len(normals_in), "normal")
                for k in range(1, len(corners) - 1):
                    triangles.append((corners[0], corners[k], corners[k + 1]))
        except ValueError as exc:
            raise InputError(
                f"expected an OBJ mesh line: {exc}", where=f"{path}:{lineno}"
            ) from None
    if not triangles:
        raise InputError(
            "expected an OBJ mesh with vertices and faces, found no face", where=str(path)
        )
    if max(max(t) for t in triangles) >= len(vertices) or max(
        normal_of.values(), default=-1
    ) >= len(normals_in):
        raise InputError(
            "expected an OBJ mesh: a face names a vertex or normal it lacks", where=str(path)
        )
    v = np.array(vertices, dtype=float)
    n = np.zeros_like(v)
    if normals_in:
        ns = np.array(normals_in, dtype=float)
        for vi, ni in normal_of.items():
            n[vi] = ns[ni]
    return Mesh(v, np.array(triangles, dtype=int).reshape(-1, 3), n)


def _finite(fields: list[str]) -> list[float]:
    if len(fields) < 3:
        raise ValueError(f"expected 3 numbers, found {len(fields)}")
    values = [float(v) for v in fields]
    if not all(math.isfinite(v) for v in values):
        raise ValueError("a coordinate is not finite")
    return values


def _index(field: str, count: int, what: str) -> int:
    """A 1-based OBJ index (or a negative one, counted back from the ``count`` given so far)
    as a 0-based one; positive indices are checked once the whole file is read."""
    i = int(field)
    if i == 0 or -i > count:
        raise ValueError(f"{what} index {field} is not among the {count} {what}s given so far")
    return i - 1 if i > 0 else count + i


def sample_surface(mesh: Mesh, count: int, rng: np.random.Generator) -> np.ndarray:
    """``count`` points spread uniformly over the mesh surface (area-weighted)."""
    a, b, c = (mesh.vertices[mesh.triangles[:, k]] for k in range(3))
    areas = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    chosen = rng.choice(len(areas), size=count, p=areas / areas.sum())
    r1, r2 = rng.random(count), rng.random(count)
    flip = r1 + r2 > 1.0
    r1[flip], r2[flip] = 1.0 - r1[flip], 1.0 - r2[flip]
    return a[chosen] + r1[:, None] * (b[chosen] - a[chosen]) + r2[:, None] * (c[chosen] - a[chosen])


def point_to_mesh_distance(mesh: Mesh, points, samples: int = 20000, seed: int = 0) -> np.ndarray:
    """Approximate distance of each point to the mesh surface: the nearest of a dense surface
    sample (error below the sample spacing, about 1-2 mm for furniture parts)."""
    from scipy.spatial import cKDTree

    surface = sample_surface(mesh, samples, np.random.default_rng(seed))
    distances, _ = cKDTree(surface).query(np.asarray(points, dtype=float).reshape(-1, 3))
    return distances
