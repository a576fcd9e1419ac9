"""The screw thread of a screw-in part: how far it turns for how far it advances.

A leg's screw lies along its connection site axis (+z of the leg frame for the side table).
At depth ``d`` (how far the part still is from its seated pose along that axis) a
right-handed thread has the part turned back by ``d / pitch`` turns, so the pose at depth
``d`` is ``T_seated @ Tz(-d) @ Rz(-2 pi d / pitch)`` in the part's own frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..geometry import compose, make_transform, rotation_transform

#: Thread pitch in metres per turn (a coarse wood-screw thread; the side table's 3 cm screw
#: goes in with about 2.5 turns, as in the demonstrations foonkit synth renders).
DEFAULT_PITCH = 0.012
#: How far the screw tip goes into the hole when a part is aligned on it (metres): enough to
#: stand in the hole once let go.
ALIGN_ENGAGEMENT = 0.004
#: Fraction of the screw length the spin action drives in; tighten does the rest.
SPIN_FRACTION = 0.75


@dataclass(frozen=True)
class Thread:
    """A part's screw: its length along the site axis and its pitch."""

    length: float
    pitch: float = DEFAULT_PITCH

    @property
    def aligned_depth(self) -> float:
        """Depth when the screw tip has just entered the hole."""
        return self.length - ALIGN_ENGAGEMENT

    @property
    def spun_depth(self) -> float:
        """Depth after the spin action."""
        return self.length * (1.0 - SPIN_FRACTION)

    def turns(self, depth_from: float, depth_to: float) -> float:
        """Turns that advance the part from ``depth_from`` to ``depth_to``."""
        return (depth_from - depth_to) / self.pitch

    def pose_at(self, T_seated, depth: float, axis=(0.0, 0.0, 1.0)) -> np.ndarray:
        """The part's pose at ``depth`` from ``T_seated`` (both in one frame)."""
        axis = np.asarray(axis, dtype=float)
        back = make_transform(-depth * axis / np.linalg.norm(axis))
        turned = rotation_transform(axis, -2.0 * math.pi * depth / self.pitch)
        return compose(T_seated, back, turned)
