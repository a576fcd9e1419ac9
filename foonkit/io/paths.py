"""Files named inside a data file stay inside its folder.

A scene names its furniture file, a furniture file its meshes and URDFs, a URDF its meshes. A
file from elsewhere (downloaded, shared) must not make foonkit read whatever it names: only a
relative name without ``..`` whose target (links followed) lies inside the naming file's
folder is accepted, unless the user allows other files (``foonkit synth
--allow-outside-files``). Error messages name the path, never what is in it.
"""

from __future__ import annotations

from pathlib import Path, PurePosixPath, PureWindowsPath

from .quote import found_text


def outside_reason(folder: Path, name: str) -> str | None:
    """Why ``name`` (named by a file in ``folder``) is not a file inside ``folder``, or None
    when it is."""
    if not isinstance(name, str) or not name.strip():
        return "an empty file name"
    if "\x00" in name:
        return "a file name with a NUL character"
    if (
        PurePosixPath(name).is_absolute()
        or PureWindowsPath(name).is_absolute()
        or (PureWindowsPath(name).drive)
    ):
        return "an absolute path"
    if ".." in PurePosixPath(name.replace("\\", "/")).parts:
        return "a path with '..'"
    try:
        base = folder.resolve()
        resolved = (folder / name).resolve()
    except (OSError, RuntimeError):  # a loop of links
        return "a path that cannot be resolved (a loop of links?)"
    if resolved != base and base not in resolved.parents:
        return "a link to a file outside the folder"
    return None


def inside(folder: Path, name: str, allow_outside: bool = False) -> tuple[Path, str | None]:
    """``folder / name`` and why it is refused (None when it is fine or ``allow_outside``)."""
    if allow_outside:
        return folder / name, None
    reason = outside_reason(folder, name)
    if reason is not None:
        reason = (
            f"{found_text(name)} is {reason}; only files inside {str(folder) or '.'!r} are read"
        )
    return folder / name, reason
