"""Atomic file output: write to a temporary file beside the target, then rename.

A failed command never leaves a half-written output file behind.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path

from ..errors import InputError


@contextlib.contextmanager
def atomic_path(target: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``target``; on success it replaces ``target``."""
    target = Path(target)
    parent = target.parent if str(target.parent) else Path(".")
    make_parents(target)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=parent)
    except OSError as exc:
        raise InputError(f"cannot write here: {exc.strerror}", where=str(target)) from None
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        if tmp_path.exists():
            os.chmod(tmp_path, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual mode
        os.replace(tmp_path, target)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


def make_parents(target: Path) -> None:
    """Create the folders above ``target`` that are missing; a one-line error when one of them
    is a file or cannot be made."""
    parent = target.parent if str(target.parent) else Path(".")
    if parent.is_dir():
        return
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise InputError(
            f"cannot make the output folder {str(parent)!r}: a file is in the way",
            where=str(target),
        ) from None
    except OSError as exc:
        raise InputError(
            f"cannot make the output folder {str(parent)!r}: {exc.strerror}", where=str(target)
        ) from None


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text_atomic(target: str | os.PathLike, text: str) -> None:
    """Write ``text`` (UTF-8, ``\\n`` line ends as given) to ``target`` atomically."""
    with atomic_path(target) as tmp:
        tmp.write_bytes(text.encode("utf-8"))


def check_output(target: str | os.PathLike, overwrite: bool = False, folder: bool = False) -> None:
    """Refuse an output path before any work is done: one that exists (unless ``overwrite``),
    one that is not a regular file or folder (a device, a FIFO, a socket: never replaced), and
    a symbolic link (replaced only with ``overwrite``; the link, not what it points to)."""
    target = Path(target)
    for above in target.parents:  # the nearest existing folder above must be a folder
        if above.exists():
            if not above.is_dir():
                raise InputError(f"{str(above)!r} is a file, not a folder", where=str(target))
            break
    if target.is_symlink():
        if not overwrite:
            raise InputError(
                "output is a symbolic link; pass --overwrite to replace the link itself",
                where=str(target),
            )
        return
    if not target.exists():
        return
    mode = target.stat().st_mode
    kind_ok = stat.S_ISDIR(mode) if folder else stat.S_ISREG(mode)
    if not kind_ok:
        want = "a folder" if folder else "a file"
        found = "a folder" if stat.S_ISDIR(mode) else "not a regular file or folder"
        raise InputError(f"expected the output to be {want}, found {found}", where=str(target))
    if folder and not any(target.iterdir()):
        return  # an empty folder is there to be filled
    if not overwrite:
        raise InputError("output exists; pass --overwrite to replace it", where=str(target))
