"""Opening a rerun recording stream that writes to a file (the ``viz`` extra)."""

from __future__ import annotations

from pathlib import Path

from ..errors import InputError


def import_rerun():
    """``import rerun``; an ImportError becomes an error that names the extra."""
    try:
        import rerun
    except ImportError:  # pragma: no cover - the viz extra is part of the default install
        raise InputError("writing .rrd needs rerun-sdk: pip install 'foonkit[viz]'") from None
    return rerun


def recording_stream(application: str, name: str, path: Path | None):
    """A recording stream saving to ``path`` (or, for None, one to spawn a viewer with)."""
    rr = import_rerun()
    rec = rr.RecordingStream(application, recording_id=name)
    if path is not None:
        rec.save(str(path))
    return rec
