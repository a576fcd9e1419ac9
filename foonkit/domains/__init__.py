"""Shipped domains and the loader.

``load_domain("ikea_lack_side_table")`` reads a shipped domain by name (``foonkit.resources``);
a path to a YAML or JSON file reads that file. Either is checked once (structure and references)
and cached. ``domain_for_video("Lack_Side_Table/0018_...")`` names the shipped domain of an IKEA
ASM video from its furniture folder, as the shipped domains declare it (``furniture``).
``named_domain`` is for a domain named *inside* a data file: only shipped names are accepted
there, so a data file cannot make foonkit read a file of its choosing.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from ..check.load import load_document
from ..errors import InputError, UnknownName
from ..resources import domain_file, shipped_domains
from ..schema.domain import Domain

__all__ = ["domain_for_video", "load_domain", "named_domain", "shipped_domains"]

DOMAIN_SUFFIXES = (".yaml", ".yml", ".json")


@lru_cache(maxsize=64)
def _load_path(path: str, mtime_ns: int) -> Domain:
    domain = load_document(Path(path), "domain")
    assert isinstance(domain, Domain)
    return domain


def _load_file(path: Path) -> Domain:
    if not path.is_file():
        raise InputError("no such domain file", where=str(path))
    return _load_path(str(path.resolve()), path.stat().st_mtime_ns)


def load_domain(name_or_path: str | Path | Domain) -> Domain:
    """A shipped domain by name, or a domain file by path (YAML or JSON), checked.

    Raises ``UnknownName`` listing the shipped domains when the name is neither.
    """
    if isinstance(name_or_path, Domain):
        return name_or_path
    text = str(name_or_path)
    path = Path(text)
    if path.suffix.lower() in DOMAIN_SUFFIXES or path.exists():
        return _load_file(path)
    return _load_file(domain_file(text))


def named_domain(name: str, where: str) -> Domain:
    """The shipped domain a data file names (``"domain": "ikea_lack_side_table"``); a path or an
    unknown name is an error that names the file and never reads what the name points to."""
    if name not in shipped_domains():
        raise UnknownName(
            "domain",
            name,
            shipped_domains(),
            where=f"{where} (a data file may name only a shipped domain; "
            "pass --domain PATH for another)",
        )
    return _load_file(domain_file(name))


@lru_cache(maxsize=1)
def _furniture_domains() -> dict[str, str]:
    """IKEA ASM furniture folder (``Lack_Side_Table``) -> shipped domain name."""
    out = {}
    for name in shipped_domains():
        domain = _load_file(domain_file(name))
        if domain.furniture:
            out.setdefault(domain.furniture, name)
    return out


def domain_for_video(video: str) -> str | None:
    """The shipped domain of an IKEA ASM video name (``Lack_TV_Bench/0025_...``), or None."""
    furniture = _furniture_domains()
    for part in str(video).replace("\\", "/").split("/"):
        if part in furniture:
            return furniture[part]
    lowered = str(video).lower()
    for folder, name in furniture.items():
        if folder.lower() in lowered:
            return name
    return None
