"""The decoder's choices and parameters (a light module: the command line reads its defaults).

See ``foonkit.decode.viterbi`` for what each parameter does.
"""

from __future__ import annotations

from dataclasses import dataclass

#: ``foonkit build --decode``: the grammar-constrained decoder, or the paper's plain build.
DECODERS = ("viterbi", "none")


@dataclass(frozen=True)
class DecodeParams:
    switch_penalty: float = 3.0  #: nats per segment boundary
    irregular_penalty: float = 100.0  #: nats per irregular (non-canonical) step
    emission_weight: float = 1.0  #: multiplies the summed log-probabilities
    max_entry_runs: int = 4  #: runs a new unit's first piece may span
    min_frames_scale: float = 1.0  #: multiplies every action's min_frames
    initial_penalty: float = 0.0  #: nats per non-default initial state
    beam: float | None = None  #: prune states this many nats behind the best (None = exact)
