"""Task-tree retrieval: the units that make a goal object from what is available.

FOON's greedy retrieval (Paulius et al. 2016, ``_taskTreeRetrieval_greedy`` in foon_api)
searches backwards from the goal: for each needed object it picks one unit that produces it,
and the unit's inputs become needed in turn, until everything needed is in the "kitchen" (the
available items). The weighted variant prefers units whose motion has the higher success rate.

Plain greedy can walk into dead ends (a producer whose inputs cannot be made) and cycles (a
merged FOON holds units that undo each other). foonkit first chains forwards from the kitchen to
find, for every object, the earliest round at which it can exist, and lets the backward search
choose only producers whose inputs all exist in earlier rounds. Among those the choice is
FOON's greedy one (inputs already at hand first; then the higher success rate; then plan order),
and the search always succeeds when a tree exists.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterable

from ..errors import NotFound, UnknownName
from ..schema import Metadata, Plan
from .order import unit_order

Goal = tuple[str, tuple[str, ...]]


def parse_goal(text: str) -> Goal:
    """``"label[:state,state]"`` -> (label, states)."""
    label, _, states = text.partition(":")
    label = label.strip()
    if not label:
        raise NotFound(f"expected a goal 'label[:state,...]', found {text!r}")
    return label, tuple(s.strip() for s in states.split(",") if s.strip())


def goal_nodes(plan: Plan, goal: Goal) -> list[str]:
    """Object ids matching the goal: same label, and every named state among the node's."""
    label, states = goal
    labelled = [n for n in plan.objects if n.label == label]
    if not labelled:
        raise UnknownName("goal object", label, {n.label for n in plan.objects})
    matches = [n for n in labelled if set(states) <= {s.label for s in n.states}]
    if not matches:
        known = sorted({"; ".join(s.label for s in n.states) or "(no states)" for n in labelled})
        raise NotFound(
            f"no {label!r} node has the states {list(states)}; its nodes have: "
            + " | ".join(known[:10])
        )
    # goal-marked nodes first, then the fewest extra states, then plan order
    order = {n.id: i for i, n in enumerate(plan.objects)}
    matches.sort(key=lambda n: (not n.goal, len(n.states) - len(states), order[n.id]))
    return [n.id for n in matches]


def kitchen_from_items(plan: Plan, items: Iterable[dict]) -> set[str]:
    """Object ids available, from items ``{label, states?, ingredients?, container?}``.

    An item with neither states nor a container stands for every node of that label; otherwise
    a node matches when it has the item's state labels, and a state related to the container.
    """
    by_label: dict[str, list] = {}
    for node in plan.objects:
        by_label.setdefault(node.label, []).append(node)
    available = set()
    for item in items:
        states = set(item.get("states") or ())
        container = item.get("container")
        for node in by_label.get(item.get("label", ""), ()):
            node_states = {s.label for s in node.states}
            related = {s.related for s in node.states if s.related}
            if states <= node_states and (not container or container in related):
                available.add(node.id)
    return available


def default_kitchen(plan: Plan) -> set[str]:
    """Every object node that no unit produces (tools and bases kept by a unit do not count)."""
    produced = set()
    for unit in plan.units:
        ins = {r.object for r in unit.inputs}
        produced.update(r.object for r in unit.outputs if r.object not in ins)
    return {n.id for n in plan.objects} - produced


def retrieve_task_tree(
    plan: Plan,
    goals: list[str],
    kitchen: set[str] | None = None,
    weights: dict[str, float] | None = None,
) -> Plan:
    """The sub-plan, in execution order, that makes one of ``goals`` (object ids, tried in order).

    ``weights`` maps a motion label to its success rate; a unit's own ``success_rate`` wins.
    Raises ``NotFound`` when no goal can be made from the kitchen.
    """
    kitchen = default_kitchen(plan) if kitchen is None else set(kitchen)
    units = {u.id: u for u in plan.units}
    action_of = {a.id: a for a in plan.actions}
    position = {u.id: i for i, u in enumerate(plan.units)}
    inputs = {u.id: {r.object for r in u.inputs} for u in plan.units}
    producers: dict[str, list[str]] = {}
    for u in plan.units:
        for r in u.outputs:
            if r.object not in inputs[u.id]:
                producers.setdefault(r.object, []).append(u.id)

    def rate(unit_id: str) -> float:
        action = action_of.get(units[unit_id].action)
        if action is None:
            return 1.0
        if action.success_rate is not None:
            return action.success_rate
        return (weights or {}).get(action.label, 1.0 if not weights else 0.0)

    level = _forward_levels(plan, kitchen, inputs)
    # a goal that is already available gives an empty tree: try the ones to be made first
    for goal in sorted(goals, key=lambda g: g in kitchen):
        if goal not in level:
            continue
        chosen: list[str] = []
        needed = deque([goal])
        requested = {goal}
        while needed:
            item = needed.popleft()
            if level[item] == 0:
                continue
            candidates = [
                u for u in producers.get(item, ())
                if all(i in level and level[i] < level[item] for i in inputs[u])
            ]
            best = min(
                candidates,
                key=lambda u: (
                    sum(level[i] > 0 for i in inputs[u]),
                    -rate(u),
                    max((level[i] for i in inputs[u]), default=0),
                    position[u],
                ),
            )
            chosen.append(best)
            for i in sorted(inputs[best], key=lambda o: level[o]):
                if i not in requested:
                    requested.add(i)
                    needed.append(i)
        return _sub_plan(plan, chosen, goal, kitchen, rate)
    labels = {n.id: n.label for n in plan.objects}
    names = ", ".join(sorted({labels.get(g, g) for g in goals}))
    raise NotFound(
        f"no task tree makes {names} from the {len(kitchen)} available item(s): "
        "some input on every path is neither available nor made by any unit"
    )


def _forward_levels(plan: Plan, kitchen: set[str], inputs: dict[str, set[str]]) -> dict[str, int]:
    """Earliest round at which each object can exist (kitchen = round 0), by forward chaining."""
    level = {o: 0 for o in kitchen}
    missing = {u.id: len(inputs[u.id] - kitchen) for u in plan.units}
    waiting: dict[str, list[str]] = {}
    for u in plan.units:
        for i in inputs[u.id] - kitchen:
            waiting.setdefault(i, []).append(u.id)
    ready = deque(u.id for u in plan.units if missing[u.id] == 0)
    units = {u.id: u for u in plan.units}
    while ready:
        uid = ready.popleft()
        at = 1 + max((level[i] for i in inputs[uid]), default=0)
        for ref in units[uid].outputs:
            if ref.object not in level:
                level[ref.object] = at
                for waiter in waiting.get(ref.object, ()):
                    missing[waiter] -= 1
                    if missing[waiter] == 0:
                        ready.append(waiter)
    return level


def _sub_plan(plan: Plan, unit_ids: list[str], goal: str, kitchen: set[str], rate) -> Plan:
    keep = set(unit_ids)
    units = [u for u in plan.units if u.id in keep]
    object_ids = {r.object for u in units for r in (*u.inputs, *u.outputs)}
    action_ids = {u.action for u in units}
    sub = Plan(kind="plan", metadata=Metadata()).model_copy(
        update={
            "objects": [n for n in plan.objects if n.id in object_ids],
            "actions": [a for a in plan.actions if a.id in action_ids],
            "units": units,
        }
    )
    order = unit_order(sub, strict=False)
    by_id = {u.id: u for u in units}
    goal_node = next(n for n in plan.objects if n.id == goal)
    metadata = plan.metadata.model_copy(
        update={
            "name": f"task tree: {goal_node.label}",
            "extra": {
                **plan.metadata.extra,
                "goal": goal,
                "kitchen_size": len(kitchen),
                "success_probability": math.prod(rate(u) for u in order),
            },
        }
    )
    return sub.model_copy(update={"metadata": metadata, "units": [by_id[u] for u in order]})
