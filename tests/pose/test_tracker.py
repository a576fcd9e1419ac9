"""The tracker of identical parts: numbers by distance to the anchor, numbers kept through
crossings and losses, detections out of reach and tentative tracks that were never parts."""

from __future__ import annotations

import numpy as np
from foonkit.recognizers.pose.tracker import CONFIRM, InstanceTracker

FPS = 8.0


def _numbers(tracker: InstanceTracker, ids) -> list[int | None]:
    return [None if i is None else tracker.number(i) for i in ids]


def test_first_numbers_go_by_distance_to_the_anchor_and_stay_with_their_parts():
    tr = InstanceTracker(count=3)
    anchor = np.zeros(3)
    first = tr.assign(0.0, [[0.3, 0, 1], [0.1, 0, 1], [0.2, 0, 1]], anchor)
    assert _numbers(tr, first) == [3, 1, 2]
    # they move a little and come in another order: each keeps its number
    ids = tr.assign(1 / FPS, [[0.21, 0, 1], [0.31, 0, 1], [0.11, 0, 1]], anchor)
    assert _numbers(tr, ids) == [2, 3, 1]
    assert ids == [first[2], first[0], first[1]]


def test_two_identical_parts_that_cross_keep_their_numbers():
    """Leg a moves right through where leg b moves left; at the crossing they are 5 mm
    apart, nearer each other than either moved in a frame. The velocity each track keeps
    tells them apart where nearest-neighbour matching swaps them."""
    tr = InstanceTracker(count=2)
    ids_a, ids_b = [], []
    for k in range(12):
        t = k / FPS
        a = [-0.15 + 0.03 * k, 0.0, 1.0]
        b = [0.155 - 0.03 * k, 0.0, 1.0]
        ids = tr.assign(t, [a, b] if k % 2 else [b, a])
        ia, ib = (ids[0], ids[1]) if k % 2 else (ids[1], ids[0])
        ids_a.append(ia)
        ids_b.append(ib)
    assert len(set(ids_a)) == 1 and len(set(ids_b)) == 1 and ids_a[0] != ids_b[0]


def test_a_part_hidden_for_a_while_comes_back_to_its_track():
    tr = InstanceTracker(count=2)
    first = tr.assign(0.0, [[0.0, 0, 1], [0.3, 0, 1]])
    for k in range(1, CONFIRM + 1):
        tr.assign(k / FPS, [[0.0, 0, 1], [0.3, 0, 1]])
    # the second is carried away, hidden for 0.5 s, and seen again 20 cm from where it was
    for k in range(CONFIRM + 1, CONFIRM + 5):
        assert tr.assign(k / FPS, [[0.0, 0, 1]]) == [first[0]]
    back = tr.assign((CONFIRM + 5) / FPS, [[0.0, 0, 1], [0.3, 0.2, 1]])
    assert back == first


def test_a_detection_no_hand_could_have_carried_there_is_nobodys():
    tr = InstanceTracker(count=2)
    ids = None
    for k in range(CONFIRM):
        ids = tr.assign(k / FPS, [[0.0, 0, 1], [0.3, 0, 1]])
    # all instances have tracks: a detection 2 m away a frame later joins none of them
    out = tr.assign(CONFIRM / FPS, [[0.0, 0, 1], [0.3, 0, 1], [2.0, 0.5, 3.0]])
    assert out == [*ids, None]


def test_a_tentative_track_that_is_lost_is_deleted_and_frees_its_place():
    tr = InstanceTracker(count=2)
    # frame 0: one real part and a piece of mask spilled onto the floor
    real, spill = tr.assign(0.0, [[0.0, 0, 1], [1.5, 0.4, 3.0]])
    for k in range(1, 12):  # the spill is never seen again
        assert tr.assign(k / FPS, [[0.0, 0, 1]]) == [real]
    assert spill not in tr.confirmed and real in tr.confirmed
    # the second real part, first seen now, takes the free number 2
    ids = tr.assign(12 / FPS, [[0.0, 0, 1], [0.4, 0, 1]])
    assert ids[0] == real and ids[1] not in (real, spill)
    assert tr.number(ids[1]) == 2


def test_in_a_recording_shorter_than_the_confirmation_every_track_seen_throughout_counts():
    """One image (the robot's cell estimates its parts from one): the parts seen in it are
    parts; in a recording of CONFIRM frames or more, one frame is not enough."""
    one = InstanceTracker(count=2, frames=1)
    ids = one.assign(0.0, [[0.0, 0, 1], [0.3, 0, 1]])
    assert one.confirmed == set(ids)
    two = InstanceTracker(count=2, frames=2)
    a, b = two.assign(0.0, [[0.0, 0, 1], [0.3, 0, 1]])
    assert two.assign(1 / FPS, [[0.0, 0, 1]]) == [a]
    assert two.confirmed == {a}
    long = InstanceTracker(count=2, frames=100)
    assert long.confirmed == set() and not (set(long.assign(0.0, [[0.0, 0, 1]])) & long.confirmed)


def test_match_takes_tracks_without_moving_them():
    tr = InstanceTracker(count=2)
    ids = tr.assign(0.0, [[0.0, 0, 1], [0.3, 0, 1]])
    weak = tr.match(1 / FPS, [[0.02, 0, 1], [5.0, 0, 1]], skip=set())
    assert weak == [ids[0], None]
    assert tr.match(1 / FPS, [[0.02, 0, 1]], skip={ids[0]}) == [None]
    # the first track was not moved to 2 cm away: a detection at its old place still fits
    # it with the gate of a track seen just now
    assert tr.assign(1 / FPS, [[0.0, 0, 1], [0.3, 0, 1]]) == ids
