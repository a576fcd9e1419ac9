"""The pose estimator backend (``foonkit recognize ... --pose``, ``foonkit train pose``).

The paper's network (section 3.2, Figure 5): a PointNet++ MSG geometry embedding, a CNN
encoder-decoder pixel embedding, pixel-to-point and point-to-pixel fusion over K nearest
neighbours, a global feature, and per point a pose and a confidence, trained with
DenseFusion's confidence-weighted point-matching loss; the original DenseFusion as an
ablation config. Modules: ``config``, ``pointnet2``, ``network``, ``loss``, ``objects``
(part models and symmetries), ``samples`` / ``data`` (inputs), ``train``, ``weights``,
``estimate``, ``refine`` (ICP), ``instances`` (class masks into pieces), ``verify`` (a pose
against depth and mask), ``frame`` (the verified instances of one frame), ``tracker``
(identical parts over frames), ``smooth`` (symmetric representatives, smoothing, holding),
``pipeline`` (a whole recording), ``evaluate``, ``score`` (a recording's poses against its
truth); masks are COCO RLE through ``foonkit.masks``. Importing this package does not import
torch.
"""

from .recognizer import PoseRecognizer

__all__ = ["PoseRecognizer"]
