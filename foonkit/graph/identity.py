"""FOON identity levels: when two object nodes or two units are "the same".

Level 1: object label (and instance). Level 2: + states (label and related object).
Level 3: + contents / ingredients. A unit's key is the set of its input keys, the action label
and the set of its output keys (motion flags and times are not identity; two inputs that are
the same object at a level count once, since an object cannot take part twice).
Keys are plain tuples, so dedupe and merge are hash lookups, linear in the input size.
"""

from __future__ import annotations

import gc
from typing import TYPE_CHECKING

from ..errors import UnknownName

if TYPE_CHECKING:
    from ..schema import ObjectNode, Plan, State

LEVELS = (1, 2, 3)


def check_level(level: int) -> int:
    if level not in LEVELS:
        raise UnknownName("identity level", str(level), [str(v) for v in LEVELS])
    return level


def state_key(state: State, level: int) -> tuple:
    if level >= 3:
        return (state.label, state.related or "", tuple(sorted(state.contents or ())))
    return (state.label, state.related or "")


def object_key(node: ObjectNode, level: int = 3) -> tuple:
    """Hashable identity of an object node at ``level``."""
    base = (node.label, node.instance or 0)
    if level == 1:
        return base
    return (*base, tuple(sorted(state_key(s, level) for s in node.states)))


def plan_unit_keys(plan: Plan, level: int = 3) -> list[tuple]:
    """The key of every unit of ``plan`` at ``level``, in unit order.

    Units that reference unknown ids are keyed with the raw id, so a malformed plan still
    gets keys (validation reports the dangling ids).
    """
    keys = {node.id: object_key(node, level) for node in plan.objects}
    labels = {action.id: action.label for action in plan.actions}

    def key_of(object_id: str) -> tuple:
        return keys.get(object_id, ("?", object_id))

    return [
        (
            tuple(sorted({key_of(r.object) for r in unit.inputs})),
            labels.get(unit.action, "?" + unit.action),
            tuple(sorted({key_of(r.object) for r in unit.outputs})),
        )
        for unit in plan.units
    ]


def states_text(node: ObjectNode) -> str:
    """``in [bowl]; contains {salt, pepper}``-style text of a node's states."""
    parts = []
    for s in node.states:
        text = s.label
        if s.related:
            text += f" [{s.related}]"
        if s.contents:
            text += " {" + ", ".join(s.contents) + "}"
        parts.append(text)
    return "; ".join(parts)


def object_name(node: ObjectNode) -> str:
    """``leg#2 (in hand)``-style readable name of an object node."""
    states = states_text(node)
    return node.name + (f" ({states})" if states else "")


def plan_counts(plans) -> dict:
    """Raw counts, and the distinct units and objects at each identity level.

    Object nodes are numbered by their level-3 key and units deduplicated at level 3 first, in
    those numbers; units (and nodes) that are the same at level 3 are the same at levels 2 and
    1, so those levels only map the distinct ones. A unit's key is (side number, label, side
    number), each distinct side numbered once: hashing it does not walk object keys again."""
    counts = {
        "files": len(plans),
        "units": sum(len(p.units) for p in plans),
        "objects": sum(len(p.objects) for p in plans),
        "actions": sum(len(p.actions) for p in plans),
        "levels": {},
    }
    collecting = gc.isenabled()
    gc.disable()  # millions of tuples and no cycles: see foonkit.io.collector
    try:
        number: dict[tuple, int] = {}  # level-3 key -> node number
        first: list = []  # node number -> a node with that key
        dangling: dict[str, int] = {}  # an id no node has -> a negative number
        side_number: dict[tuple, int] = {}  # a side's sorted node numbers -> a side number
        units: set[tuple] = set()  # (side number, label, side number)
        for plan in plans:
            ids = {}
            for node in plan.objects:
                key = object_key(node, 3)
                if key not in number:
                    number[key] = len(first)
                    first.append(node)
                ids[node.id] = number[key]
            labels = {a.id: a.label for a in plan.actions}
            sides: dict[int, int] = {}  # a side list's id -> its number (readers share sides)
            for unit in plan.units:
                ins = sides.get(id(unit.inputs))
                if ins is None:
                    numbers = _numbered(unit.inputs, ids, dangling)
                    ins = sides[id(unit.inputs)] = side_number.setdefault(numbers, len(side_number))
                outs = sides.get(id(unit.outputs))
                if outs is None:
                    numbers = _numbered(unit.outputs, ids, dangling)
                    outs = side_number.setdefault(numbers, len(side_number))
                    sides[id(unit.outputs)] = outs
                units.add((ins, labels.get(unit.action, "?" + unit.action), outs))
        counts["levels"]["3"] = {"units": len(units), "objects": len(number)}
        for level in (2, 1):
            numbers: dict[tuple, int] = {}
            at_level = [numbers.setdefault(object_key(n, level), len(numbers)) for n in first]
            lowered: dict[tuple, int] = {}
            side_at_level = [
                lowered.setdefault(_lowered(side, at_level), len(lowered)) for side in side_number
            ]
            distinct = {(side_at_level[i], label, side_at_level[o]) for i, label, o in units}
            counts["levels"][str(level)] = {"units": len(distinct), "objects": len(numbers)}
    finally:
        if collecting:
            gc.enable()
    counts["levels"] = {k: counts["levels"][k] for k in ("1", "2", "3")}
    return counts


def _numbered(refs, ids: dict[str, int], dangling: dict[str, int]) -> tuple[int, ...]:
    """The sorted distinct node numbers of one side of a unit; an id no node has gets a
    negative number of its own."""
    out = set()
    for ref in refs:
        found = ids.get(ref.object)
        out.add(found if found is not None else dangling.setdefault(ref.object, -1 - len(dangling)))
    return tuple(sorted(out))


def _lowered(numbers: tuple[int, ...], at_level: list[int]) -> tuple[int, ...]:
    """Level-3 node numbers mapped to a lower level's numbers (dangling ones kept)."""
    return tuple(sorted({at_level[i] if i >= 0 else i for i in numbers}))
