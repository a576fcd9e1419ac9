"""One trained pose network with its object models, estimating the poses of object masks."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from foonkit.errors import InputError

from .network import best_pose, quaternion_to_matrix
from .objects import all_models
from .refine import icp
from .samples import collate, make_sample
from .weights import load_model


@dataclass
class Result:
    T: np.ndarray  #: T_camera_part (4x4)
    confidence: float
    pixels: int
    box: tuple[int, int, int]


class Estimator:
    """``estimate(rgb, depth, K, masks)``: a pose per (mask, object key), None where the mask
    has too few depth pixels. ``refine`` ICP iterations (None: the config's)."""

    def __init__(self, weights: Path, device: str = "cpu", refine: int | None = None) -> None:
        import os

        from scipy.spatial import cKDTree

        self.weights = Path(weights)
        self.device = device
        if device == "cpu" and "OMP_NUM_THREADS" not in os.environ:
            torch.set_num_threads(1)  # see foonkit.recognizers.pose.train: faster when shared
        self.model, self.objects, self.summary = load_model(self.weights, device)
        self.config = self.model.config
        self.refine = self.config.refine if refine is None else int(refine)
        models = all_models()
        missing = [k for k in self.objects if k not in models]
        if missing:
            raise InputError(
                f"the model knows parts that are not bundled: {', '.join(missing)}",
                where=str(weights),
            )
        self.models = {k: models[k] for k in self.objects}
        self.index = {k: i for i, k in enumerate(self.objects)}
        self.trees = {k: cKDTree(m.points) for k, m in self.models.items()}

    def knows(self, key: str) -> bool:
        return key in self.index

    @torch.no_grad()
    def estimate(
        self,
        rgb: np.ndarray,
        depth: np.ndarray,
        K: np.ndarray,
        masks: list[tuple[np.ndarray, str]],
        seed: int = 0,
    ) -> list[Result | None]:
        rng = np.random.default_rng(seed)
        samples = []
        for mask, key in masks:
            s = make_sample(rgb, depth, mask, K, self.config, rng)
            if s is not None:
                s.obj = self.index[key]
            samples.append(s)
        ready = [s for s in samples if s is not None]
        results: list[Result | None] = [None] * len(samples)
        if not ready:
            return results
        batch = collate(ready, self.config, rng, self.device)
        q, t, c = best_pose(self.model(batch))
        R = quaternion_to_matrix(q).cpu().numpy().astype(float)
        t, c = t.cpu().numpy().astype(float), c.cpu().numpy().astype(float)
        k = 0
        for i, s in enumerate(samples):
            if s is None:
                continue
            T = np.eye(4)
            T[:3, :3], T[:3, 3] = R[k], t[k]
            key = masks[i][1]
            if self.refine > 0:
                model = self.models[key]
                T = icp(
                    T,
                    s.cloud.astype(float),
                    self.trees[key],
                    model.points,
                    self.refine,
                    normals=model.normals,
                )
            results[i] = Result(T, float(c[k]), s.pixels, s.box)
            k += 1
        return results
