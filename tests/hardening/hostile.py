"""What the hardening tests share: bundled valid inputs, and running foonkit in a separate
process (for faults that a test process cannot take: kill -9, a full disk, two runs at once)."""

from __future__ import annotations

import json
import resource
import subprocess
import sys
from pathlib import Path

from tests.support import REPO

DEMO = REPO / "examples" / "ikea" / "demo"
SIDE_TABLE = REPO / "examples" / "ikea" / "side_table"
PLAN = REPO / "tests" / "fixtures" / "valid" / "pour_water.json"
DOMAIN = REPO / "foonkit" / "domains" / "ikea_lack_side_table.yaml"
#: text that must never show in foonkit's messages: it stands for a file's secret content
SECRET = "s3cr3t-content-never-shown"


def annotations() -> dict:
    """The bundled demo's detections (its ground truth), as data."""
    return json.loads((DEMO / "annotations.json").read_text())


def write_json(path: Path, data) -> Path:
    path.write_text(json.dumps(data))
    return path


def gt_segments(videos: dict[str, list[tuple[str, int, int]]]) -> dict:
    """IKEA ASM ground truth (ActivityNet form) for ``{video: [(label, start, end)]}``."""
    return {
        "database": {
            video: {"annotation": [{"label": lab, "segment": [s, e]} for lab, s, e in segs]}
            for video, segs in videos.items()
        }
    }


SIDE_TABLE_RUN = [
    ("flip table top", 0, 20),
    ("pick up leg", 21, 40),
    ("align leg screw with table thread", 41, 60),
    ("spin leg", 61, 80),
    ("tighten leg", 81, 100),
]


def _limited(file_bytes: int | None):
    def apply() -> None:
        if file_bytes is not None:  # writes beyond it fail as on a full disk (EFBIG)
            resource.setrlimit(resource.RLIMIT_FSIZE, (file_bytes, file_bytes))

    return apply


def command(*args) -> list[str]:
    return [sys.executable, "-m", "foonkit", *map(str, args)]


def foonkit(*args, file_bytes: int | None = None, timeout: float = 120, **kwargs):
    """Run ``foonkit ARGS`` in a new process; ``file_bytes`` bounds what it may write to a
    file (a full disk: the write fails with EFBIG). Returns the completed process."""
    return subprocess.run(
        command(*args),
        capture_output=True,
        text=True,
        timeout=timeout,
        preexec_fn=_limited(file_bytes),
        **kwargs,
    )


def hidden(folder: Path) -> list[str]:
    """Hidden files and folders in ``folder`` (what a crashed writer could leave)."""
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


def one_line_error(err: str) -> bool:
    """stderr is one ``error: ...`` line (notes before it allowed), without a traceback."""
    lines = [line for line in err.splitlines() if line.strip()]
    errors = [line for line in lines if line.startswith("error:")]
    return (
        len(errors) == 1
        and lines[-1].startswith("error:")
        and "Traceback" not in err
        and "internal error" not in err
    )
