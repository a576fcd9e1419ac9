"""The detections model: what a recognizer saw in a recording.

Two forms, one ``kind: detections``:

* frame form (``frames``): per frame its index, time, action scores (a full distribution is
  allowed) and objects (id, label, score, bbox, RLE mask, pose);
* segment form (``segments``): runs of frames ``[start, end]`` (inclusive) with the mean
  class probabilities over the run (``probs``, in ``classes.actions`` order) or just a label,
  since real datasets ship that (IKEA ASM's released predictions).

A file holds one recording (``video``) or several (``recordings``: each a detections body).
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from .common import Pose, StrictModel

DETECTIONS_SCHEMA_VERSION = "1.0"


class Classes(StrictModel):
    """The class lists; ``probs`` vectors follow ``actions`` order."""

    actions: list[str] = Field(default_factory=list)
    objects: list[str] = Field(default_factory=list)


class ActionScore(StrictModel):
    label: str = Field(min_length=1)
    score: float


class RLEMask(StrictModel):
    """COCO-style run-length mask: ``counts`` of alternating 0/1 runs, column-major."""

    size: tuple[int, int] = Field(description="[height, width]")
    counts: list[int] | str


class ObjectDetection(StrictModel):
    id: str | None = Field(default=None, description="track id, when the recognizer tracks")
    label: str = Field(min_length=1)
    instance: int | None = Field(default=None, ge=1)
    score: float = 1.0
    bbox: tuple[float, float, float, float] | None = Field(
        default=None, description="[x, y, width, height] in pixels"
    )
    mask: RLEMask | None = None
    pose: Pose | None = None


class Frame(StrictModel):
    index: int = Field(ge=0)
    t: float | None = Field(default=None, description="seconds from the start")
    actions: list[ActionScore] = Field(default_factory=list)
    objects: list[ObjectDetection] = Field(default_factory=list)


class Segment(StrictModel):
    """A run of frames with one label and, optionally, the mean class probabilities."""

    start: int = Field(ge=0)
    end: int = Field(ge=0, description="last frame (inclusive)")
    label: str | None = None
    probs: list[float] | None = Field(default=None, description="mean probabilities per class")


class Recording(StrictModel):
    """One recording's detections (frame form or segment form)."""

    video: str | None = None
    domain: str | None = Field(
        default=None, description="domain the recording shows (e.g. ikea_lack_side_table), if known"
    )
    fps: float | None = Field(default=None, gt=0)
    n_frames: int | None = Field(default=None, ge=0)
    classes: Classes = Field(default_factory=Classes)
    frames: list[Frame] | None = None
    segments: list[Segment] | None = None


class Detections(Recording):
    """A detections file: one recording, or several under ``recordings``."""

    schema_version: Literal["1.0"] = DETECTIONS_SCHEMA_VERSION
    kind: Literal["detections"] = "detections"
    source: str | None = Field(default=None, description="recognizer or dataset it came from")
    recordings: list[Recording] | None = None
