"""Dedupe and merge plans at a FOON identity level, in linear time.

Every object node and unit is reduced to its identity key (``identity.py``); one dict lookup
per node and per unit finds its twin, so merging n units costs O(n) hashing (plus one sort for
canonical ids), not the pairwise scans of the reference FOON tools. Of nodes or units that are
the same at the level, one keeps its attributes (pose, times, confidence, the order its states
are listed in): the one whose attributes read first in canonical JSON, so the choice does not
depend on the order of the inputs; the others only add provenance. Motion flags and goal marks
are combined with "or" (moved, or a goal, in any of the duplicates). Merged ids are given in
the sorted order of the keys and provenance is sorted, so merging the same plans in any order
gives the same bytes, at every level.

A merge keeps what each source started with: every object a source plan used before making it
(its starting items, ``retrieve.starting_items``) lists that source in
``attrs["starting_item_of"]``, so task-tree retrieval on the network can start from each
recipe's own kitchen.
"""

from __future__ import annotations

from collections.abc import Sequence

from pydantic import TypeAdapter

from ..schema import ActionNode, FunctionalUnit, Metadata, ObjectNode, Plan, UnitObject
from .identity import check_level, object_key
from .retrieve import STARTING_ITEM_OF, starting_items

_UNITS = TypeAdapter(list[FunctionalUnit])


def merge_plans(plans: Sequence[Plan], level: int = 3, name: str | None = None) -> Plan:
    """One network holding every distinct unit (at ``level``) of ``plans``.

    The result is always a ``network``: units are listed by identity, not in execution order,
    and a state that a plan revisits (a table top upright at the start and at the end) becomes
    one node, which is a cycle.
    """
    check_level(level)
    objects: dict[tuple, ObjectNode] = {}
    object_text: dict[tuple, str] = {}  # canonical attributes of the kept node, when compared
    units: dict[tuple, tuple[ActionNode, dict[str, tuple], list, list]] = {}
    unit_text: dict[tuple, str] = {}
    provenance: list[str] = []
    starts: dict[tuple, set[str]] = {}
    for plan in plans:
        provenance.extend(
            plan.metadata.provenance or [plan.metadata.source or plan.metadata.name or ""]
        )
        source = plan.metadata.name or plan.metadata.source or "(unnamed)"
        marked = {
            n.id: n.attrs[STARTING_ITEM_OF] for n in plan.objects if n.attrs.get(STARTING_ITEM_OF)
        }
        first_used = set() if marked else starting_items(plan)
        key_of = {}
        for node in plan.objects:
            key = object_key(node, level)
            key_of[node.id] = key
            if node.id in marked:
                starts.setdefault(key, set()).update(marked[node.id])
            elif node.id in first_used:
                starts.setdefault(key, set()).add(source)
            if key not in objects:
                objects[key] = node
                continue
            kept = objects[key]
            if key not in object_text:
                object_text[key] = _attributes(kept)
            text = _attributes(node)
            if text < object_text[key]:
                objects[key], object_text[key] = node, text
                if kept.goal and not node.goal:
                    objects[key] = node.model_copy(update={"goal": True})
            elif node.goal and not kept.goal:
                objects[key] = kept.model_copy(update={"goal": True})
        action_of = {a.id: a for a in plan.actions}
        for unit in plan.units:
            action = action_of.get(unit.action)
            if action is None:
                continue  # dangling action id: validation reports it; nothing to merge
            ins = _side(unit.inputs, key_of)
            outs = _side(unit.outputs, key_of)
            if ins is None or outs is None:
                continue
            key = (tuple(sorted(ins)), action.label, tuple(sorted(outs)))
            role_keys = {r: key_of[o] for r, o in action.roles.items() if o in key_of}
            if key not in units:
                units[key] = (action, role_keys, ins, outs)
                continue
            kept, kept_roles, known_ins, known_outs = units[key]
            for side, known in ((ins, known_ins), (outs, known_outs)):
                for k, moving in side.items():
                    known[k] = known[k] or moving
            if key not in unit_text:
                unit_text[key] = _action_attributes(kept, kept_roles)
            text = _action_attributes(action, role_keys)
            if text < unit_text[key]:
                units[key], unit_text[key] = (action, role_keys, known_ins, known_outs), text
    object_keys = sorted(objects)
    new_object_id = {key: f"o{i}" for i, key in enumerate(object_keys, 1)}
    merged_objects = [
        _with_starts(objects[key].model_copy(update={"id": new_object_id[key]}), starts.get(key))
        for key in object_keys
    ]
    merged_actions, unit_data = [], []
    for i, key in enumerate(sorted(units), 1):
        action, role_keys, ins, outs = units[key]
        roles = {role: new_object_id[k] for role, k in role_keys.items()}
        merged_actions.append(action.model_copy(update={"id": f"a{i}", "roles": roles}))
        unit_data.append(
            {
                "id": f"u{i}",
                "inputs": [{"object": new_object_id[k], "moving": ins[k]} for k in sorted(ins)],
                "action": f"a{i}",
                "outputs": [{"object": new_object_id[k], "moving": outs[k]} for k in sorted(outs)],
            }
        )
    # one validation pass over plain data is much faster than constructing each model
    merged_units = _UNITS.validate_python(unit_data)
    first = plans[0].metadata if plans else Metadata()
    metadata = Metadata(
        name=name or (first.name if len(plans) == 1 else "merged"),
        source=first.source if len(plans) == 1 else None,
        domain=_common(p.metadata.domain for p in plans),
        recognizer=_common(p.metadata.recognizer for p in plans),
        provenance=sorted({p for p in provenance if p}),
        extra={"merge_level": level},
    )
    return Plan(kind="network", metadata=metadata).model_copy(
        update={"objects": merged_objects, "actions": merged_actions, "units": merged_units}
    )


def _attributes(node: ObjectNode) -> str:
    """What a node holds besides its id and goal mark, as canonical JSON (compared to choose
    one of several nodes that are the same at the merge level)."""
    return node.model_dump_json(exclude={"id", "goal"})


def _action_attributes(action: ActionNode, role_keys: dict[str, tuple]) -> str:
    """An action's attributes besides its id, with roles by the identity of what they bind."""
    roles = repr(sorted(role_keys.items()))
    return action.model_dump_json(exclude={"id", "roles"}) + roles


def _with_starts(node: ObjectNode, sources: set[str] | None) -> ObjectNode:
    if not sources:
        return node
    return node.model_copy(update={"attrs": {**node.attrs, STARTING_ITEM_OF: sorted(sources)}})


def _side(refs: list[UnitObject], key_of: dict[str, tuple]) -> dict[tuple, bool] | None:
    """Key -> moving for one side of a unit; objects that are the same at this level count once
    (moving if any of them moves)."""
    side: dict[tuple, bool] = {}
    for ref in refs:
        key = key_of.get(ref.object)
        if key is None:
            return None
        side[key] = side.get(key, False) or ref.moving
    return side


def _common(values) -> str | None:
    distinct = {v for v in values if v}
    return distinct.pop() if len(distinct) == 1 else None


def dedupe_plan(plan: Plan, level: int = 3) -> Plan:
    """``plan``'s distinct units (at ``level``), as a network."""
    return merge_plans([plan], level=level)
