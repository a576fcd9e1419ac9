"""What a URDF file names, read without following anything: its links and the mesh files its
geometry uses (for checking a URDF before a simulator loads it, since a simulator reads any
file a URDF names and fails with a message that says little)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from ..errors import InputError
from .jsonfile import read_bytes

#: Bytes of a URDF file (the bundled ones are under 2 KB).
MAX_URDF_BYTES = 1 << 20


def read_urdf(path: Path) -> ET.Element:
    """The root ``<robot>`` of the URDF at ``path``, read within ``MAX_URDF_BYTES`` and without
    a DOCTYPE or entities; an ``InputError`` for a file that is not a URDF with a link."""
    raw = read_bytes(path, MAX_URDF_BYTES)
    if b"<!DOCTYPE" in raw or b"<!ENTITY" in raw:
        raise InputError("expected a URDF without a DOCTYPE or entities", where=str(path))
    try:
        root = ET.fromstring(raw)
    except ET.ParseError as exc:
        raise InputError(f"expected URDF (XML): {exc}", where=str(path)) from None
    if root.tag != "robot" or root.find("link") is None:
        raise InputError("expected a URDF <robot> with at least one <link>", where=str(path))
    return root


def urdf_meshes(path: Path) -> list[str]:
    """The ``filename`` of every ``<mesh>`` in the URDF at ``path`` (as written); an
    ``InputError`` for a file that is not a URDF with at least one link."""
    names = []
    for mesh in read_urdf(path).iter("mesh"):
        name = mesh.get("filename")
        if not name:
            raise InputError("a <mesh> without a filename", where=str(path))
        names.append(name)
    return names
