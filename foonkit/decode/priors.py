"""The decoder's optional priors over whole demonstrations: where they end (the domain's goal).

``goal_scores(cd, mode, weight)`` gives every domain state of the compiled domain its end
score: 0 for a state in the domain's goal, ``-weight`` per instance short of it (``soft``), or
``-HARD_GOAL_WEIGHT`` per instance (``hard``: a path that reaches the goal always beats one
that does not; among paths that cannot reach it, the one missing fewest instances wins, so a
hard goal never makes a video undecodable). ``off`` (and a domain without a goal) gives zeros,
which leaves every score, and so the decoded path, exactly as without the prior.
"""

from __future__ import annotations

import numpy as np

from ..check.goal import missing_instances
from ..errors import UnknownName
from .compiled import CompiledDomain
from .params import GOAL_MODES

HARD_GOAL_WEIGHT = 1e6  #: nats per missing instance in the hard mode


def state_names(cd: CompiledDomain, state: tuple) -> dict[str, list[str]]:
    """A compiled domain state as class -> its instances' state labels."""
    out = {}
    for pos, cls in enumerate(cd.classes):
        names = [s.label for s in cd.domain.objects[cls].states]
        out[cls] = [names[v] for v in state[pos]]
    return out


def missing_per_state(cd: CompiledDomain) -> np.ndarray:
    """(S,) instances short of the domain's goal in each domain state (cached)."""
    cache = cd.__dict__.setdefault("_decoder_tables", {})
    if "goal_missing" not in cache:
        cache["goal_missing"] = np.array(
            [missing_instances(cd.domain, state_names(cd, st)) for st in cd.states],
            dtype=np.float64,
        )
    return cache["goal_missing"]


def goal_scores(cd: CompiledDomain, mode: str, weight: float) -> np.ndarray:
    """(S,) end score of each domain state under the goal prior (see module doc)."""
    if mode not in GOAL_MODES:
        raise UnknownName("goal mode", mode, GOAL_MODES)
    if mode == "off" or not cd.domain.goal:
        return np.zeros(len(cd.states))
    per = HARD_GOAL_WEIGHT if mode == "hard" else float(weight)
    return -per * missing_per_state(cd)


def duration_terms(cd: CompiledDomain, durations, weight: float, min_frames_scale: float):
    """The duration model's terms per label class (see ``durations``): the shortest first
    piece (C,), the score per frame inside a unit (C,) and the score of a new unit (C-tuple),
    each scaled by ``weight``; class 0 (background) gets none. Labels the model lacks keep the
    domain's ``min_frames`` and no duration score."""
    C = cd.n_label_classes
    dmin = np.maximum(1, np.round(cd.min_frames() * min_frames_scale)).astype(np.int64)
    per_frame = np.zeros(C)
    entry = np.zeros(C)
    for c, lc in enumerate(cd.labels, start=1):
        d = durations.get(lc.label)
        if d is None:
            continue
        lo = max(1, int(round(d.min_frames * min_frames_scale)))
        dmin[c] = lo
        q = 1.0 / (max(d.mean_frames, lo) - lo + 1.0)
        if q >= 1.0:  # mean = minimum: the model says nothing about longer steps
            continue
        log_stay, log_q = float(np.log1p(-q)), float(np.log(q))
        per_frame[c] = weight * log_stay
        entry[c] = weight * (log_q - lo * log_stay)
    return dmin, per_frame, tuple(entry.tolist())
