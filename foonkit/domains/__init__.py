"""Shipped domains and the loader.

``load_domain("ikea_lack_side_table")`` reads a shipped domain by name; a path to a YAML or JSON
file reads that file. ``domain_for_video("Lack_Side_Table/0018_...")`` names the shipped domain
of an IKEA ASM video from its furniture folder.
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import yaml

from ..errors import InputError, UnknownName
from ..schema.domain import Domain

DOMAIN_DIR = Path(__file__).resolve().parent

#: IKEA ASM furniture folder -> shipped domain name.
IKEA_FURNITURE = {
    "Lack_Side_Table": "ikea_lack_side_table",
    "Lack_Coffee_Table": "ikea_lack_coffee_table",
    "Lack_TV_Bench": "ikea_lack_tv_bench",
    "Kallax_Shelf_Drawer": "ikea_kallax_drawer",
}


def shipped_domains() -> list[str]:
    """Names of the domains shipped with foonkit."""
    return sorted(p.stem for p in DOMAIN_DIR.glob("*.yaml"))


def read_domain_data(path: Path) -> object:
    """Parsed YAML or JSON of a domain file; InputError when it cannot be read or parsed."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError("no such domain file", where=str(path)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read the domain file: {exc}", where=str(path)) from None
    try:
        if path.suffix.lower() == ".json":
            return json.loads(text)
        return yaml.safe_load(text)
    except (yaml.YAMLError, json.JSONDecodeError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(f"expected YAML or JSON: {first}", where=str(path)) from None


def domain_from_data(data: object, where: str) -> Domain:
    """A Domain from parsed data; InputError naming the first problem when it is invalid."""
    from .check import validate_domain_data

    problems = [d for d in validate_domain_data(data, where) if d.is_error]
    if problems:
        first = problems[0]
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        raise InputError(f"{first.code} {first.message}{more}", where=first.location())
    return Domain.model_validate(data)


@lru_cache(maxsize=64)
def _load_path(path: str, mtime: float) -> Domain:
    return domain_from_data(read_domain_data(Path(path)), path)


def load_domain(name_or_path: str | Path) -> Domain:
    """A shipped domain by name, or a domain file by path (YAML or JSON).

    Raises ``UnknownName`` listing the shipped domains when the name is neither.
    """
    if isinstance(name_or_path, Domain):
        return name_or_path
    text = str(name_or_path)
    path = Path(text)
    if path.suffix.lower() in (".yaml", ".yml", ".json") or path.exists():
        if not path.is_file():
            raise InputError("no such domain file", where=text)
        return _load_path(str(path.resolve()), path.stat().st_mtime)
    shipped = DOMAIN_DIR / f"{text}.yaml"
    if not shipped.is_file():
        raise UnknownName("domain", text, shipped_domains())
    return _load_path(str(shipped), shipped.stat().st_mtime)


def domain_for_video(video: str) -> str | None:
    """The shipped domain of an IKEA ASM video name (``Lack_TV_Bench/0025_...``), or None."""
    for part in str(video).replace("\\", "/").split("/"):
        if part in IKEA_FURNITURE:
            return IKEA_FURNITURE[part]
    lowered = str(video).lower()
    for folder, name in IKEA_FURNITURE.items():
        if folder.lower() in lowered:
            return name
    return None
