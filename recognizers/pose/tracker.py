"""Instances of one part class followed over a recording, and their numbers.

Legs look alike: which leg is which can only be told from where each one was a moment ago.
:class:`InstanceTracker` keeps a track per instance (its last centre, when it was seen, its
recent velocity). Each track predicts where its instance is now and may take a detection
within ``gate`` metres of that, plus the way a part can go at ``speed`` metres per second
since the track was last seen, at most ``reach`` metres: identical parts keep their numbers
through crossings and short losses, and a detection a hand could not have carried there is
nobody's. The assignment is one-to-one and minimises the total distance (Hungarian).

A detection no track takes starts a new track while the class has fewer live tracks than
instances. A new track is tentative until it has been seen in :data:`CONFIRM` frames (or in
every frame of a recording shorter than that: one image alone, as the robot's cell estimates
it, has nothing to confirm with); one that
is lost before that (unseen for ``patience`` seconds) was not a part (a piece of mask spilled
onto the floor) and is deleted, freeing its place. Tracks have ids (unique for the
recording) and numbers: when a class first shows its instances they are numbered by their
distance to the anchor part (the table top), nearest first -- the order in which the bundled
scenes lay the legs out, and the numbers ``foonkit build`` and parts.json use -- and a track
keeps its number; a track started later takes the lowest number no live track holds.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linear_sum_assignment

#: Frames a new track must be seen in before it is a part.
CONFIRM = 3


@dataclass
class Track:
    id: int
    number: int
    position: np.ndarray  #: last centre of the instance (camera frame, metres)
    time: float  #: when it was last seen (seconds)
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))  #: metres per second
    hits: int = 1  #: frames it was seen in


class InstanceTracker:
    """Tracks of the ``count`` instances of one class (see the module docstring).

    ``assign(time, centres, anchor)`` takes the centres (camera frame) of the instances
    detected at ``time`` (seconds) and returns the id of the track each one joins, None for
    a detection no track takes. ``match(time, centres, skip)`` is the same without moving the
    tracks (for estimates that say something of a part's rotation but not where it is).
    ``number(id)`` is a track's instance number; ``confirmed`` the ids of the tracks that are
    parts (tentative tracks still alive at the end count when seen in :data:`CONFIRM` frames).
    ``frames``: how many frames the recording has, when known (a track seen in all of fewer
    than :data:`CONFIRM` frames is confirmed).
    """

    def __init__(
        self,
        count: int,
        gate: float = 0.05,
        speed: float = 1.0,
        reach: float = 0.6,
        patience: float = 1.0,
        frames: int | None = None,
    ) -> None:
        self.count, self.gate, self.speed, self.reach = count, gate, speed, reach
        self.patience = patience
        self.confirm = CONFIRM if frames is None else max(1, min(CONFIRM, frames))
        self.tracks: list[Track] = []
        self._numbers: dict[int, int] = {}  # track id -> number, every track ever confirmed
        self._next_id = 1

    def number(self, track_id: int) -> int:
        for t in self.tracks:
            if t.id == track_id:
                return t.number
        return self._numbers[track_id]

    @property
    def confirmed(self) -> set[int]:
        return set(self._numbers) | {t.id for t in self.tracks if t.hits >= self.confirm}

    def _predict(self, track: Track, time: float) -> tuple[np.ndarray, float]:
        dt = max(time - track.time, 0.0)
        moved = track.velocity * min(dt, 0.5)
        return track.position + moved, min(self.gate + self.speed * dt, self.reach)

    def _pairs(self, time: float, centres: np.ndarray, tracks: list[Track]):
        """(detection, track) index pairs within the gates, one-to-one, least total distance."""
        if not tracks or len(centres) == 0:
            return []
        predicted = [self._predict(t, time) for t in tracks]
        cost = np.array([[np.linalg.norm(c - p) for p, _ in predicted] for c in centres])
        gates = np.array([g for _, g in predicted])
        rows, cols = linear_sum_assignment(np.where(cost <= gates, cost, 1e6))
        return [(r, c) for r, c in zip(rows, cols, strict=True) if cost[r, c] <= gates[c]]

    def assign(self, time: float, centres, anchor: np.ndarray | None = None) -> list[int | None]:
        centres = np.asarray(centres, dtype=float).reshape(-1, 3)
        ids: list[int | None] = [None] * len(centres)
        for r, c in self._pairs(time, centres, self.tracks):
            track = self.tracks[c]
            dt = time - track.time
            if 0 < dt <= 0.3:
                v = 0.5 * track.velocity + 0.5 * (centres[r] - track.position) / dt
                speed = float(np.linalg.norm(v))
                track.velocity = v if speed <= self.speed else v * (self.speed / speed)
            else:
                track.velocity = np.zeros(3)
            track.position, track.time = centres[r], time
            track.hits += 1
            if track.hits >= self.confirm:
                self._numbers[track.id] = track.number
            ids[r] = track.id
        # tentative tracks lost before they were confirmed were not parts
        self.tracks = [
            t for t in self.tracks if t.hits >= self.confirm or time - t.time <= self.patience
        ]
        free = [i for i in range(len(centres)) if ids[i] is None]
        if free and len(self.tracks) < self.count:
            if anchor is not None:
                free.sort(key=lambda i: float(np.linalg.norm(centres[i] - anchor)))
            for i in free[: self.count - len(self.tracks)]:
                taken = {t.number for t in self.tracks}
                number = next(k for k in range(1, 10_000) if k not in taken)
                self.tracks.append(Track(self._next_id, number, centres[i], time))
                ids[i] = self._next_id
                self._next_id += 1
        return ids

    def match(self, time: float, centres, skip: set[int]) -> list[int | None]:
        centres = np.asarray(centres, dtype=float).reshape(-1, 3)
        ids: list[int | None] = [None] * len(centres)
        tracks = [t for t in self.tracks if t.id not in skip]
        for r, c in self._pairs(time, centres, tracks):
            ids[r] = tracks[c].id
        return ids
