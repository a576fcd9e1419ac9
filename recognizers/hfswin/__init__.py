"""The ``hfswin`` recognizer: Hierarchical Fusion Swin-T (RoMaViD §3.1) for part
segmentation and per-frame IKEA ASM actions.

Registered as ``hfswin = "foonkit.recognizers.hfswin:HFSwinRecognizer"``. Recognition runs
the network on every frame (or ``fps`` frames a second), resized to the model's input size:
part-class masks at the recording's resolution, the single-frame action scores and, over the
sequence of per-frame features, the temporal head's. ``foonkit train hfswin`` trains it on
``foonkit synth --count`` datasets. Without ``weights`` it uses the bundled model
(``examples/ikea/models/hfswin.safetensors``). Modules: ``config`` (named configurations),
``swin`` (the backbone, Microsoft's names), ``model`` (fusion and heads), ``weights``
(safetensors files), ``data`` and ``train`` (training), ``temporal``, ``infer``.
"""

from __future__ import annotations

from pathlib import Path
from typing import ClassVar

from foonkit.errors import InputError, UnknownName
from foonkit.plugins import Progress, Recognizer, Trainable, TrainProgress
from foonkit.schema.detections import Detections

from .config import CONFIGS

BUNDLED = "hfswin.safetensors"


class HFSwinRecognizer(Recognizer, Trainable):
    name = "hfswin"
    summary = "Hierarchical Fusion Swin-T: part masks and per-frame actions (RGB)"
    requires = ("torch", "safetensors")
    extra = "vision"
    options: ClassVar[dict[str, str]] = {
        "weights": "weights file (.safetensors); default: the bundled model",
        "fps": "recognize this many frames a second (frames skipped); default: every frame",
        "device": "cpu (default) or cuda[:N]",
        "head": "temporal (default) or frame: the action head to report",
        "threads": "CPU threads for the network (default 1: see below)",
    }
    configs: ClassVar[tuple[str, ...]] = tuple(CONFIGS)

    def __init__(self, **options) -> None:
        super().__init__(**options)
        head = self.config.get("head") or "temporal"
        from .infer import HEADS

        if head not in HEADS:
            raise UnknownName("hfswin head", head, HEADS)
        self.config["head"] = head
        fps = self.config.get("fps")
        if fps is not None and not float(fps) > 0:
            raise InputError(f"expected a positive --fps, found {fps}")
        threads = self.config.get("threads")
        if threads is not None and not (isinstance(threads, int) and threads >= 1):
            raise InputError(f"expected threads to be a positive whole number, found {threads!r}")
        self._model = None
        self._metadata: dict = {}

    def weights_path(self) -> Path:
        if self.config.get("weights") is not None:
            return Path(self.config["weights"])
        from foonkit.resources import model_file

        return model_file(BUNDLED)

    def device(self) -> str:
        device = self.config.get("device") or "cpu"
        if device != "cpu" and not str(device).startswith("cuda"):
            raise InputError(f"expected --device cpu or cuda[:N], found {device!r}")
        if str(device).startswith("cuda"):
            import torch

            if not torch.cuda.is_available():
                raise InputError(f"--device {device}: CUDA is not available here")
        return str(device)

    def model(self):
        """The network (loaded on first use, then kept)."""
        if self._model is None:
            from .weights import load_model

            self._model, self._metadata = load_model(self.weights_path(), device=self.device())
        return self._model

    def recognize(
        self,
        recording: Path,
        *,
        detections: Detections | None = None,
        progress: Progress | None = None,
    ) -> Detections:
        import torch

        from .infer import FrameSource, domains_of, run, to_detections

        self.require()
        model = self.model()
        source = FrameSource(Path(recording))
        fps = self.config.get("fps")
        # One intra-op thread by default: the network's tensors are small, and on a shared
        # 2-core machine two OpenMP threads spin-waiting for each other made recognition of
        # the demo 6x slower (39 s against 7 s) while burning 6x the CPU time.
        threads = int(self.config.get("threads") or 1)
        previous = torch.get_num_threads()
        torch.set_num_threads(threads)
        try:
            result = run(
                model,
                source,
                device=self.device(),
                fps=float(fps) if fps is not None else None,
                progress=progress,
            )
        finally:
            torch.set_num_threads(previous)
        self.last_run = result
        return to_detections(
            result,
            source,
            parts=list(model.config.parts),
            domains=domains_of(self._metadata),
            head=self.config["head"],
            source_name=f"hfswin ({model.config.name}, {self.config['head']} head, "
            f"{self.weights_path().name})",
        )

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
        from .train import train

        return train(
            data,
            out,
            config=config,
            epochs=epochs,
            seed=seed,
            resume=resume,
            device=device,
            progress=progress,
        )
