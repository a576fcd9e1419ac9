"""Segmentation metrics from a dataset-level confusion matrix (paper Table 2).

mean accuracy = nan-mean over classes of TP / (TP + FN); mIoU = nan-mean of TP / (TP + FP + FN).
A class that occurs neither in the truth nor in the prediction is left out (nan).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError


def confusion_matrix(truth: np.ndarray, pred: np.ndarray, n_classes: int) -> np.ndarray:
    """Rows = true class, columns = predicted class; labels outside [0, n) are ignored."""
    truth = np.asarray(truth).ravel()
    pred = np.asarray(pred).ravel()
    if truth.shape != pred.shape:
        raise InputError(f"truth has {truth.size} labels, prediction {pred.size}")
    ok = (truth >= 0) & (truth < n_classes) & (pred >= 0) & (pred < n_classes)
    return np.bincount(truth[ok] * n_classes + pred[ok], minlength=n_classes * n_classes).reshape(
        n_classes, n_classes
    )


def segmentation_scores(cm: np.ndarray) -> dict:
    """mean_accuracy, mIoU (fractions) and per-class values from a confusion matrix."""
    cm = np.asarray(cm, dtype=float)
    tp = np.diag(cm)
    fn = cm.sum(axis=1) - tp
    fp = cm.sum(axis=0) - tp
    with np.errstate(invalid="ignore", divide="ignore"):
        acc = tp / (tp + fn)
        iou = tp / (tp + fp + fn)
    return {
        "mean_accuracy": float(np.nanmean(acc)) if np.isfinite(acc).any() else float("nan"),
        "mIoU": float(np.nanmean(iou)) if np.isfinite(iou).any() else float("nan"),
        "accuracy_per_class": acc.tolist(),
        "iou_per_class": iou.tolist(),
    }
