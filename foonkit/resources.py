"""Bundled data, found through importlib's package finders: domains, JSON Schemas, examples,
models.

The same calls work in a source checkout (editable install) and in an installed wheel:

* ``foonkit/domains/*.yaml``: the shipped domains (package ``foonkit.domains``);
* ``schemas/*.schema.json``: the published JSON Schemas (installed as ``foonkit.schema_files``);
* ``examples/``: the FOON subgraphs, the IKEA furniture, scenes, the bundled demonstration and
  the bundled trained models (installed as ``foonkit.examples``).

Each data package is located with ``importlib.util.find_spec`` (what ``importlib.resources``
does, without running the package's ``__init__``: listing the domains must not load the
checkers). Nothing here imports a stage: every layer may use it.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

from .errors import InputError, UnknownName

DOMAINS_PACKAGE = "foonkit.domains"
SCHEMAS_PACKAGE = "foonkit.schema_files"
EXAMPLES_PACKAGE = "foonkit.examples"


def _folder(package: str) -> Path:
    """The folder of a data package as a real path (wheels and editable installs unpack files,
    so no temporary extraction is needed)."""
    try:
        spec = importlib.util.find_spec(package)
    except ModuleNotFoundError:
        spec = None
    if spec is None or not spec.submodule_search_locations:
        raise InputError(
            f"foonkit's bundled data package {package!r} is not installed; reinstall foonkit"
        )
    path = Path(next(iter(spec.submodule_search_locations)))
    if not path.is_dir():
        raise InputError(f"bundled data of {package!r} is not a folder on disk", where=str(path))
    return path


def domains_dir() -> Path:
    """Folder of the shipped domain files."""
    return _folder(DOMAINS_PACKAGE)


def shipped_domains() -> list[str]:
    """Names of the domains shipped with foonkit, sorted."""
    return sorted(p.stem for p in domains_dir().glob("*.yaml"))


def domain_file(name: str) -> Path:
    """The file of shipped domain ``name``; ``UnknownName`` listing the shipped ones."""
    path = domains_dir() / f"{name}.yaml"
    if not path.is_file():
        raise UnknownName("domain", name, shipped_domains())
    return path


def schemas_dir() -> Path:
    """Folder of the published JSON Schemas (``<name>.schema.json``)."""
    return _folder(SCHEMAS_PACKAGE)


def examples_dir() -> Path:
    """Folder of the bundled examples."""
    return _folder(EXAMPLES_PACKAGE)


def example(relative: str) -> Path:
    """A bundled example file or folder (``"ikea/demo"``, ``"foon/subgraphs"``); an error that
    names the path when it is not bundled."""
    path = examples_dir() / relative
    if not path.exists():
        raise InputError(
            f"expected the bundled example {relative!r}, found nothing there", where=str(path)
        )
    return path


def furniture_dir(name: str) -> Path:
    """The bundled furniture folder (``side_table``, ``coffee_table``): parts.json, meshes,
    URDFs and the default scene."""
    known = bundled_furniture()
    if name not in known:
        raise UnknownName("furniture", name, known)
    return examples_dir() / "ikea" / name


def bundled_furniture() -> list[str]:
    """Names of the bundled furniture (folders of ``examples/ikea`` with a ``scene.json``)."""
    folder = examples_dir() / "ikea"
    if not folder.is_dir():
        return []
    return sorted(p.name for p in folder.iterdir() if (p / "scene.json").is_file())


def default_scene(furniture: str) -> Path:
    """The bundled scene of ``furniture``."""
    return furniture_dir(furniture) / "scene.json"


def model_file(name: str) -> Path:
    """A bundled trained model (``examples/ikea/models/<name>``); an error that says how to
    train one when it is not bundled."""
    path = examples_dir() / "ikea" / "models" / name
    if not path.is_file():
        raise InputError(
            f"no bundled model {name!r}; pass --weights FILE (train one with 'foonkit train')",
            where=str(path),
        )
    return path
