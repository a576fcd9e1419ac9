"""Atomic output: nothing half-written, nothing lost, one writer per output.

* A file is written to a hidden temporary file beside it (``.plan.json.XXXX.tmp``) and renamed
  into place at the end (:func:`atomic_path`, :func:`write_text_atomic`); a folder of many
  files is built in a hidden staging folder beside it (``.plans.XXXX.partial``) and renamed
  into place at the end (:func:`staged_directory`). A failure at any point (a bad input, a full
  disk, ``kill -9``) leaves the output as it was.
* Without ``replace``/``overwrite`` the final rename never replaces anything: an output that
  appeared while foonkit worked (another run) is an error, not silently lost.
* Each temporary file or staging folder is locked (``flock``) while its writer lives. A second
  foonkit run writing the same folder fails at once; a temporary left by a run that was
  killed is unlocked, and the next run that writes beside it removes it.
* :func:`check_output` refuses, before any work starts, an output that exists (without
  ``--overwrite``), a device, FIFO or socket (never replaced), and a symbolic link (only with
  ``--overwrite``: the link itself is replaced, not what it points to).
"""

from __future__ import annotations

import contextlib
import errno
import os
import shutil
import stat
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

from ..errors import InputError

try:  # POSIX: lock temporaries while they are written
    import fcntl
except ImportError:  # pragma: no cover - Windows: no locks, no clean-up of others' temporaries
    fcntl = None

TEMP_SUFFIX = ".tmp"
STAGE_SUFFIX = ".partial"


def _parent(target: Path) -> Path:
    return target.parent if str(target.parent) else Path(".")


def _lock(fd: int) -> bool:
    """Take an exclusive lock on ``fd`` without waiting; False when another process holds it."""
    if fcntl is None:
        return True
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        return True
    except OSError:
        return False


def _temporaries(target: Path) -> list[Path]:
    """Hidden temporaries and staging folders of ``target`` beside it (this module's names)."""
    prefix = f".{target.name}."
    try:
        names = os.listdir(_parent(target))
    except OSError:
        return []
    return [
        _parent(target) / name
        for name in names
        if name.startswith(prefix) and name.endswith((TEMP_SUFFIX, STAGE_SUFFIX))
    ]


def _is_live(path: Path) -> bool:
    """Whether a temporary is locked by a running writer."""
    if fcntl is None:
        return True
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return False
    try:
        return not _lock(fd)
    finally:
        os.close(fd)


def clean_stale(target: str | os.PathLike, keep: Path | None = None) -> list[Path]:
    """Remove the temporaries of ``target`` that no running writer holds (left by a run that
    was killed); returns those removed. Live ones (another run) are left alone."""
    removed = []
    for path in _temporaries(Path(target)):
        if path == keep or _is_live(path):
            continue
        try:
            if path.is_dir() and not path.is_symlink():
                shutil.rmtree(path)
            else:
                path.unlink()
            removed.append(path)
        except OSError:
            pass
    return removed


def _other_writer(target: Path, mine: Path) -> Path | None:
    """A live staging folder of ``target`` made before ``mine`` by another run, if there is
    one (staging names begin with their creation time, so the older run goes on)."""
    for path in _temporaries(target):
        if path != mine and path.name < mine.name and _is_live(path):
            return path
    return None


#: OSErrors in the work inside a staging folder that mean "cannot write there".
WRITE_ERRORS = {errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EROFS, errno.EACCES, errno.EPERM}


def _busy(target: Path) -> InputError:
    return InputError(
        "another foonkit run is writing this output now; wait for it or choose another output",
        where=str(target),
    )


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _cannot_write(target: Path, exc: OSError) -> InputError:
    reason = exc.strerror or str(exc)
    if exc.errno in (errno.ENOSPC, errno.EDQUOT, errno.EFBIG):
        reason += " (nothing was written)"
    return InputError(f"cannot write the output: {reason}", where=str(target))


@contextlib.contextmanager
def atomic_path(target: str | os.PathLike, replace: bool = True) -> Iterator[Path]:
    """Yield a temporary path beside ``target``; on success it becomes ``target``. Without
    ``replace``, an existing ``target`` (one that appeared meanwhile) is an error and stays."""
    target = Path(target)
    make_parents(target)
    try:
        fd, tmp = tempfile.mkstemp(
            prefix=f".{target.name}.", suffix=TEMP_SUFFIX, dir=_parent(target)
        )
    except OSError as exc:
        raise InputError(f"cannot write here: {exc.strerror}", where=str(target)) from None
    tmp_path = Path(tmp)
    _lock(fd)  # held until the temporary is renamed or removed
    try:
        clean_stale(target, keep=tmp_path)
        try:
            yield tmp_path
            if tmp_path.exists():
                os.chmod(tmp_path, 0o666 & ~_umask())  # mkstemp makes 0600; the usual mode
            _commit_file(tmp_path, target, replace)
        except OSError as exc:
            raise _cannot_write(target, exc) from None
    finally:
        os.close(fd)
        if tmp_path.exists():
            tmp_path.unlink()


def _commit_file(tmp: Path, target: Path, replace: bool) -> None:
    if replace:
        os.replace(tmp, target)
        return
    try:
        os.link(tmp, target)  # fails when target exists: never replaces
    except FileExistsError:
        raise InputError(
            "output appeared while foonkit was writing it (another run?); it was left as it "
            "is: pass --overwrite to replace it",
            where=str(target),
        ) from None
    except OSError:  # a file system without hard links
        if os.path.lexists(target):
            raise InputError(
                "output exists; pass --overwrite to replace it", where=str(target)
            ) from None
        os.replace(tmp, target)
        return
    tmp.unlink()


def make_parents(target: Path) -> None:
    """Create the folders above ``target`` that are missing; a one-line error when one of them
    is a file or cannot be made."""
    parent = _parent(target)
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


def write_text_atomic(target: str | os.PathLike, text: str, replace: bool = True) -> None:
    """Write ``text`` (UTF-8, ``\\n`` line ends as given) to ``target`` atomically."""
    with atomic_path(target, replace) as tmp:
        tmp.write_bytes(text.encode("utf-8"))


@contextlib.contextmanager
def staged_directory(target: str | os.PathLike, overwrite: bool = False) -> Iterator[Path]:
    """Yield an empty, locked staging folder beside ``target``; on success it becomes
    ``target`` in one rename.

    ``target`` may exist only as an empty folder, or with ``overwrite`` (then the old one is
    moved aside first and removed only once the new one is in place). A second run staging the
    same ``target`` fails at once; staging folders of killed runs are removed.
    """
    target = Path(target)
    if target.is_symlink() or (target.exists() and not target.is_dir()):
        raise InputError("output exists and is not a folder", where=str(target))
    if not overwrite and _non_empty(target):
        raise InputError(
            "output folder exists and is not empty (use --overwrite)", where=str(target)
        )
    make_parents(target)
    try:
        prefix = f".{target.name}.{time.time_ns():020d}."
        stage = Path(tempfile.mkdtemp(prefix=prefix, suffix=STAGE_SUFFIX, dir=_parent(target)))
        fd = os.open(stage, os.O_RDONLY)
    except OSError as exc:
        raise _cannot_write(target, exc) from None
    try:
        _lock(fd)
        if _other_writer(target, stage) is not None:
            raise _busy(target)
        clean_stale(target, keep=stage)
        try:
            yield stage
            os.chmod(stage, 0o777 & ~_umask())
            _commit_folder(stage, target, overwrite)
        except OSError as exc:
            if exc.errno not in WRITE_ERRORS:
                raise
            raise _cannot_write(target, exc) from None
        except InputError as exc:  # name the output, not the hidden staging folder
            if exc.where and exc.where.startswith(str(stage)):
                where = str(target) + exc.where[len(str(stage)) :]
                raise InputError(exc.message, where=where) from None
            raise
    finally:
        os.close(fd)
        if stage.exists():
            shutil.rmtree(stage, ignore_errors=True)


def _non_empty(folder: Path) -> bool:
    try:
        return folder.is_dir() and any(folder.iterdir())
    except OSError:
        return True


def _commit_folder(stage: Path, target: Path, overwrite: bool) -> None:
    if _non_empty(target):
        if not overwrite:
            raise InputError(
                "output folder appeared while foonkit was writing it (another run?); it was "
                "left as it is: pass --overwrite to replace it",
                where=str(target),
            )
        prefix = f".{target.name}.{time.time_ns():020d}."
        old = Path(tempfile.mkdtemp(prefix=prefix, suffix=STAGE_SUFFIX, dir=_parent(target)))
        os.replace(target, old / "old")
        os.replace(stage, target)
        shutil.rmtree(old, ignore_errors=True)
        return
    os.replace(stage, target)  # replaces an empty folder, or makes target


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
        if stat.S_ISDIR(mode):
            found = "a folder"
        elif stat.S_ISREG(mode):
            found = "a file, not a folder"
        else:
            found = "not a regular file or folder (a device, FIFO or socket is never replaced)"
        raise InputError(f"expected the output to be {want}, found {found}", where=str(target))
    if folder and not any(target.iterdir()):
        return  # an empty folder is there to be filled
    if not overwrite:
        raise InputError("output exists; pass --overwrite to replace it", where=str(target))
