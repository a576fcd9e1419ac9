"""The ``pose`` recognizer: 6-DoF part poses from RGB-D, added to another recognizer's
detections (``foonkit recognize REC -r NAME --pose [--masks truth|hfswin]``).

Per frame, the part class masks -- the recording's ``masks/`` with ``masks="truth"``,
otherwise the RLE masks of the incoming detections -- are split into instances
(:mod:`.instances`), each instance gets a pose from the network (refined by ICP against the
depth points), each pose is verified against the depth image and the class mask and repaired
or rejected (:mod:`.verify`, :mod:`.frame`), and the instances of each class are tracked over
frames (:mod:`.tracker`). Over the recording each part gets one symmetric representative
along its motion (a box-shaped top is never turned over between its look-alike poses),
outliers are dropped, poses averaged over a short window, and frames without a verified
pose hold or interpolate the part's pose where the image does not contradict it, at a
lowered score (:mod:`.smooth`, :mod:`.pipeline`).

The output keeps the incoming detections' actions and replaces their objects with the
estimated ones (frame ``demo_camera``): per part instance ``id`` (``leg#2``), ``instance``,
``score`` = the network's confidence in the pose (lowered where the pose is held or
interpolated: those objects carry no ``mask`` or ``bbox``), ``bbox``, ``mask`` (the
instance's RLE) and ``pose``; a part whose mask is empty, has too few depth pixels or has
no model is an entry without a pose and with score 0 ("not detected"). ``source`` says where
masks and poses came from.
"""

from __future__ import annotations

from pathlib import Path
from typing import ClassVar

from foonkit.errors import InputError, UnknownName
from foonkit.plugins import Progress, Recognizer, Trainable, TrainProgress
from foonkit.schema.detections import Detections

MASK_SOURCES = ("truth", "hfswin", "detections")


def bundled_weights() -> Path:
    from foonkit.resources import model_file

    return model_file("pose.safetensors")


class PoseRecognizer(Recognizer, Trainable):
    name = "pose"
    summary = "6-DoF part poses (PointNet++ MSG + pixel embedding, bidirectional fusion)"
    requires = ("torch", "safetensors")
    extra = "vision"
    options: ClassVar[dict[str, str]] = {
        "weights": "model file (.safetensors); default: the bundled model",
        "device": "cpu or cuda",
        "masks": "where part masks come from: truth (the recording's masks/) or the "
        "incoming detections (hfswin, detections)",
        "every": "estimate every k-th frame (default 1: every frame)",
        "refine": "ICP refinement iterations (default: the model config's)",
    }
    configs = ("small", "full", "densefusion")

    def __init__(self, **options) -> None:
        super().__init__(**options)
        masks = self.config.get("masks")
        if masks is not None and masks not in MASK_SOURCES:
            raise UnknownName("mask source", masks, MASK_SOURCES)
        every = self.config.get("every")
        if every is not None and int(every) < 1:
            raise InputError(f"expected every of at least 1, found {every}")

    # ------------------------------------------------------------------ training
    @classmethod
    def train(
        cls,
        data: Path,
        out: Path,
        *,
        config: str,
        epochs: int | None = None,
        seed: int = 0,
        resume: bool = False,
        device: str = "cpu",
        progress: TrainProgress | None = None,
    ) -> dict:
        from .config import get_config
        from .train import train

        return train(
            Path(data),
            Path(out),
            get_config(config),
            epochs=epochs,
            seed=seed,
            resume=resume,
            device=device,
            progress=progress,
        )

    # ------------------------------------------------------------------ evaluation
    @classmethod
    def evaluate(
        cls,
        data: Path,
        *,
        split: str = "test",
        weights: Path | None = None,
        device: str = "cpu",
        refine: int | None = None,
        stride: int = 1,
        masks_from=None,
        masks_name: str = "truth",
        progress: Progress | None = None,
    ) -> dict:
        """ADD, ADD-S and their AUCs of the model on the true poses of ``data``, from the true
        instance masks or, with ``masks_from`` (recording -> detections), predicted ones."""
        from .evaluate import evaluate

        return evaluate(
            Path(data),
            split=split,
            weights=Path(weights) if weights else bundled_weights(),
            device=device,
            refine=refine,
            stride=stride,
            masks_from=masks_from,
            masks_name=masks_name,
            progress=progress,
        )

    # ------------------------------------------------------------------ inference
    def recognize(
        self,
        recording: Path,
        *,
        detections: Detections | None = None,
        progress: Progress | None = None,
    ) -> Detections:
        from .estimate import Estimator
        from .pipeline import estimate_recording

        weights = Path(self.config["weights"]) if self.config.get("weights") else None
        estimator = Estimator(
            weights or bundled_weights(),
            device=self.config.get("device") or "cpu",
            refine=self.config.get("refine"),
        )
        return estimate_recording(
            Path(recording),
            estimator,
            detections=detections,
            masks=self.config.get("masks") or "detections",
            every=int(self.config.get("every") or 1),
            progress=progress,
        )
