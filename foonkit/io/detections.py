"""Detections files (``kind: detections``): canonical writing.

Reading and checking them is ``foonkit.check`` (``load_document``, ``load_tracks``).
"""

from __future__ import annotations

import json
from pathlib import Path

from ..schema.detections import Detections
from .atomic import write_text_atomic


def detections_to_json(doc: Detections) -> str:
    """Canonical JSON text of a detections document (keys sorted, unset fields left out;
    NaN and infinities are refused: JSON has none)."""
    data = doc.model_dump(mode="json", exclude_none=True)
    data = {"schema_version": doc.schema_version, "kind": doc.kind, **data}
    return json.dumps(data, indent=1, sort_keys=True, ensure_ascii=False, allow_nan=False) + "\n"


def write_detections(doc: Detections, path: str | Path) -> None:
    """Write ``doc`` atomically (check it first with ``foonkit.check.check_detections``)."""
    write_text_atomic(path, detections_to_json(doc))
