"""Detections files (``kind: detections``): canonical writing.

Reading and checking them is ``foonkit.check`` (``load_document``, ``load_tracks``).
"""

from __future__ import annotations

from pathlib import Path

from ..schema.detections import Detections
from .atomic import write_text_atomic
from .strict import strict_json


def detections_to_json(doc: Detections) -> str:
    """Canonical JSON text of a detections document (keys sorted, unset fields left out;
    NaN and infinities are refused: JSON has none)."""
    data = doc.model_dump(mode="json", exclude_none=True)
    data = {"schema_version": doc.schema_version, "kind": doc.kind, **data}
    return strict_json(data, indent=1)


def write_detections(doc: Detections, path: str | Path, replace: bool = True) -> None:
    """Write ``doc`` atomically (check it first with ``foonkit.check.check_detections``)."""
    write_text_atomic(path, detections_to_json(doc), replace)
