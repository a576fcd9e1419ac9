"""Large inputs for the scale benchmark (``bench/scale.py``) and the cost tests
(``tests/hardening/test_cost.py``): every one is made from a size, deterministically.

* ``scaled_foon_text(text, k)``: ``k`` copies of a FOON text file (the MPII network), the
  object labels of copy ``c > 0`` suffixed `` c``, so copies do not merge: ``k`` times the
  units, objects and actions.
* ``hub_network(n)``: one object state made by ``n`` units and used by ``n`` others (a
  "cutting board, clean" many recipes share): 2n units, n^2 unit-to-unit dependencies.
* ``reversed_chain(n)``: a chain of ``n`` units, each using what the one before made, listed
  goal first (the order merges and hand-written files often have).
* ``shared_object_network(units)``: FOON text of ``units`` units over 200 objects, as in
  MPII (13,574 units over 199 objects): each unit moves two of them, with a time span.
* ``long_detections(frames)``: a side-table assembly as per-frame detections of ``frames``
  frames (the bundled demo's action sequence stretched), one scored label per frame.
"""

from __future__ import annotations

import json

#: the bundled demo's ground-truth action sequence (label, frames at 8 fps)
DEMO_SEQUENCE = [
    ("NA", 8),
    ("flip table top", 13),
    *[
        step
        for _ in range(4)
        for step in (
            ("NA", 9),
            ("pick up leg", 10),
            ("align leg screw with table thread", 10),
            ("spin leg", 12),
            ("tighten leg", 10),
        )
    ],
    ("NA", 10),
    ("flip table", 14),
    ("NA", 8),
]


def scaled_foon_text(text: str, copies: int) -> str:
    """``copies`` copies of FOON ``text``; copy ``c > 0`` has its object labels suffixed."""
    lines = text.splitlines()
    out = []
    for c in range(copies):
        suffix = f" {c}" if c else ""
        for line in lines:
            if suffix and line.startswith("O"):
                fields = line.split("\t")
                if len(fields) > 1:
                    fields[1] += suffix
                    line = "\t".join(fields)
            out.append(line)
        if out and out[-1].strip() != "//":
            out.append("//")
    return "\n".join(out) + "\n"


def shared_object_network(units: int, objects: int = 200) -> str:
    """FOON text: unit i takes objects i and i+1 (of ``objects``) and gives them back moved,
    with its own times; deterministic."""
    lines = []
    for i in range(units):
        a, b = i % objects, (i * 7 + 1) % objects
        block = [f"O{a}\tthing {a}\t1", "S1\tno state", f"O{b}\tthing {b}\t0", "S1\tno state"]
        lines += block + [f"M1\tmove\t{i * 0.5:.3f}\t{i * 0.5 + 0.4:.3f}"] + block + ["//"]
    return "\n".join(lines) + "\n"


def _unit(i: int, ins: list[str], outs: list[str]) -> tuple[dict, dict]:
    action = {"id": f"a{i}", "label": "step"}
    unit = {
        "id": f"u{i}",
        "inputs": [{"object": o} for o in ins],
        "action": f"a{i}",
        "outputs": [{"object": o} for o in outs],
    }
    return action, unit


def _plan(kind: str, objects: list, actions: list, units: list) -> dict:
    return dict(schema_version="1.0", kind=kind, objects=objects, actions=actions, units=units)


def hub_network(n: int) -> dict:
    """Plan JSON data: units ``make i`` (``part i`` -> ``board (clean)``) then ``use i``
    (``board (clean)`` -> ``dish i``); a valid plan in this order."""
    objects = [{"id": "hub", "label": "board", "states": [{"label": "clean"}]}]
    actions, units = [], []
    for i in range(n):
        objects.append({"id": f"p{i}", "label": f"part {i}"})
        action, unit = _unit(i, [f"p{i}"], ["hub"])
        actions.append(action)
        units.append(unit)
    for i in range(n):
        objects.append({"id": f"d{i}", "label": f"dish {i}"})
        action, unit = _unit(n + i, ["hub"], [f"d{i}"])
        actions.append(action)
        units.append(unit)
    return _plan("plan", objects, actions, units)


def reversed_chain(n: int) -> dict:
    """Network JSON data: unit i makes ``item i+1`` from ``item i``; units listed from the
    last (the goal ``item n``) to the first."""
    objects = [{"id": f"o{i}", "label": f"item {i}"} for i in range(n + 1)]
    actions, units = [], []
    for i in reversed(range(n)):
        action, unit = _unit(i, [f"o{i}"], [f"o{i + 1}"])
        actions.append(action)
        units.append(unit)
    return _plan("network", objects, actions, units)


def long_detections(frames: int, fps: float = 25.0) -> str:
    """Detections JSON text of one side-table recording of ``frames`` frames."""
    total = sum(n for _, n in DEMO_SEQUENCE)
    bounds, at = [], 0
    for label, n in DEMO_SEQUENCE:
        at += n
        bounds.append((round(at * frames / total), label))
    parts = []
    k = 0
    for i in range(frames):
        while bounds[k][0] <= i:
            k += 1
        action = json.dumps({"label": bounds[k][1], "score": 0.9})
        parts.append(f'{{"index": {i}, "t": {i / fps:.3f}, "actions": [{action}]}}')
    head = {
        "schema_version": "1.0",
        "kind": "detections",
        "video": "long_side_table",
        "domain": "ikea_lack_side_table",
        "fps": fps,
        "n_frames": frames,
    }
    return json.dumps(head)[:-1] + ', "frames": [\n' + ",\n".join(parts) + "\n]}\n"
