"""Opening a rerun recording stream that writes to a file (the ``viz`` extra), and the colours
every recording uses for part classes and statuses."""

from __future__ import annotations

from pathlib import Path

from ..errors import InputError

#: part classes (IKEA ASM ids) and their colours in masks
PART_COLOURS = {
    0: ("background", (0, 0, 0)),
    1: ("table_top", (220, 120, 40)),
    2: ("leg", (60, 140, 220)),
    3: ("shelf", (120, 200, 90)),
    4: ("side_panel", (200, 80, 160)),
    5: ("front_panel", (240, 200, 60)),
    6: ("bottom_panel", (100, 100, 220)),
    7: ("rear_panel", (160, 160, 160)),
}
CLASS_IDS = {name: i for i, (name, _) in PART_COLOURS.items()}
STATUS_COLOURS = {
    "success": (60, 170, 60),
    "failure": (210, 50, 50),
    "unsupported": (230, 150, 30),
    "skipped": (150, 150, 150),
    "invalid": (120, 120, 120),
    "running": (80, 120, 220),
}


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
