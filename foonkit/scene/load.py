"""Reading scene files: ``read_scene`` returns diagnostics, ``load_scene`` raises."""

from __future__ import annotations

from pathlib import Path

from ..diagnostics import Diagnostic
from ..errors import InputError, ValidationFailed
from ..io.jsonfile import read_json
from ..schema.scene import Scene
from .validate import check_scene, scene_from_data


def read_scene(path: str | Path) -> tuple[Scene | None, list[Diagnostic]]:
    """The scene and all its diagnostics; None when it cannot be read or has errors."""
    path = Path(path)
    data, problems = read_json(path)
    if data is None:
        return None, problems
    scene, problems = scene_from_data(data, str(path))
    if scene is None:
        return None, problems
    problems = check_scene(scene, path.parent, str(path))
    if any(d.is_error for d in problems):
        return None, problems
    return scene, problems


def load_scene(path: str | Path) -> Scene:
    """Read and validate a scene; raise naming the first error (InputError when it cannot be
    read or parsed, ValidationFailed when it breaks a scene rule)."""
    scene, problems = read_scene(path)
    if scene is None:
        first = next(d for d in problems if d.is_error)
        error = (
            InputError
            if first.code in {"FK001", "FK002", "FK003", "FK004", "FK005"}
            else ValidationFailed
        )
        more = sum(d.is_error for d in problems) - 1
        suffix = f" (and {more} more error(s); run 'foonkit validate' for all)" if more else ""
        raise error(f"{first.code} {first.message}{suffix}", where=first.location())
    return scene
