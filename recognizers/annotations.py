"""The ``annotations`` recognizer: a recording's own ground truth, as a recognizer would report it.

It reads ``annotations.json`` (written by ``foonkit synth`` or by hand) and returns it as
detections after checking it, so the rest of the pipeline can run on the oracle's output
exactly as it runs on a learned recognizer's. Useful as an upper bound and for testing the
stages after recognition.
"""

from __future__ import annotations

from pathlib import Path

from ..check.load import load_document
from ..errors import InputError
from ..plugins import Progress, Recognizer
from ..schema.detections import Detections


class AnnotationsRecognizer(Recognizer):
    name = "annotations"
    summary = "the recording's ground truth (annotations.json), as an oracle recognizer"

    def recognize(
        self,
        recording: Path,
        *,
        detections: Detections | None = None,
        progress: Progress | None = None,
    ) -> Detections:
        path = Path(recording)
        if path.is_dir():
            path = path / "annotations.json"
        if not path.is_file():
            raise InputError(
                "expected a recording with annotations.json (ground truth), found none",
                where=str(recording),
            )
        found = load_document(path, "detections")
        if progress is not None:
            n = len(found.frames or found.segments or [])
            progress(n, n)
        return found.model_copy(update={"source": "annotations (ground truth)"})
