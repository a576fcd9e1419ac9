"""The decoder's choices and parameters (a light module: the command line reads its defaults).

See ``foonkit.decode.viterbi`` for what each parameter does, ``foonkit.decode.priors`` and
``foonkit.decode.evidence`` for the robust-decoding options.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from typing import TYPE_CHECKING

from ..errors import InputError, UnknownName

if TYPE_CHECKING:
    from .durations import DurationModel

#: ``foonkit build --decode``: the grammar-constrained decoder, or the paper's plain build.
DECODERS = ("viterbi", "none")
#: goal prior modes (``foonkit build --goal``)
GOAL_MODES = ("off", "soft", "hard")


@dataclass(frozen=True)
class DecodeParams:
    """The decoder's parameters. The defaults are the decoder without priors (penalties chosen
    on the released C3D predictions of IKEA ASM); ``robust()`` adds the goal prior and the
    calibrated background with the values chosen on the same predictions for weak recognizers
    (bench/README.md)."""

    switch_penalty: float = 3.0  #: nats per segment boundary
    irregular_penalty: float = 100.0  #: nats per irregular (non-canonical) step
    emission_weight: float = 1.0  #: multiplies the summed log-probabilities
    max_entry_runs: int = 4  #: runs a new unit's first piece may span
    min_frames_scale: float = 1.0  #: multiplies every action's min_frames
    initial_penalty: float = 0.0  #: nats per non-default initial state
    beam: float | None = None  #: prune states this many nats behind the best (None = exact)
    goal: str = "off"  #: goal prior: "off", "soft" (goal_weight) or "hard" (see ``priors``)
    goal_weight: float = 300.0  #: soft goal: nats per instance short of the goal at the end
    background_weight: float = 1.0  #: multiplies the background probability (``evidence``)
    hide_rate: float = 0.0  #: share of the background probability each action may take
    split_frames: int | None = None  #: cut runs longer than this into pieces (``evidence``)
    durations: DurationModel | None = None  #: per-action duration model (replaces min_frames)
    duration_weight: float = 1.0  #: multiplies the duration model's scores

    def __post_init__(self) -> None:
        if self.goal not in GOAL_MODES:
            raise UnknownName("goal mode", self.goal, GOAL_MODES)
        for name, ok, want in (
            ("background_weight", self.background_weight > 0, "positive"),
            ("hide_rate", self.hide_rate >= 0, "non-negative"),
            ("goal_weight", self.goal_weight >= 0, "non-negative"),
            ("duration_weight", self.duration_weight >= 0, "non-negative"),
            ("split_frames", self.split_frames is None or self.split_frames >= 1, "at least 1"),
        ):
            if not ok:
                raise InputError(
                    f"decoder parameter {name} must be {want}, found {getattr(self, name)}"
                )

    def record(self) -> dict:
        """The parameters as a plan's metadata records them. The robust-decoding options
        (``PRIORS_OFF``) appear only when they are on, so a plan decoded without them has the
        same bytes as before they existed."""
        out = asdict(self)
        for name, off in PRIORS_OFF.items():
            if getattr(self, name) == off:
                del out[name]
        if self.goal != "soft":
            del out["goal_weight"]
        if self.durations is None:
            del out["duration_weight"]
        else:
            out["durations"] = self.durations.to_json()
        return out

    @property
    def priors_on(self) -> bool:
        """Whether any robust-decoding option is on (then inferred steps are marked)."""
        return any(getattr(self, name) != off for name, off in PRIORS_OFF.items())

    def priors_off(self) -> DecodeParams:
        """The same parameters with every robust-decoding option off."""
        return replace(self, **PRIORS_OFF)

    @classmethod
    def robust(cls, **changes) -> DecodeParams:
        """The decoder for weak recognizers (``foonkit build --robust``): a soft goal prior and
        calibrated background, with the penalties chosen for them (``ROBUST``)."""
        return cls(**{**ROBUST, **changes})


#: The robust-decoding options and the values that turn them off (``goal_weight`` and
#: ``duration_weight`` only count with a soft goal and a duration model).
PRIORS_OFF = {
    "goal": "off",
    "background_weight": 1.0,
    "hide_rate": 0.0,
    "split_frames": None,
    "durations": None,
}
#: ``DecodeParams.robust()``: chosen on the C3D predictions of the 117 IKEA ASM test videos
#: (unit F1 + edit score; P3D held out; bench/README.md "build_ikea").
ROBUST = {
    "switch_penalty": 40.0,
    "irregular_penalty": 1000.0,
    "goal": "soft",
    "goal_weight": 1000.0,
    "background_weight": 0.01,
    "hide_rate": 0.01,
}
