"""Task-tree retrieval: the units that make a goal object from what is available.

FOON's greedy retrieval (Paulius et al. 2016, ``_taskTreeRetrieval_greedy`` in foon_api)
searches backwards from the goal: for each needed object it picks one unit that produces it,
and the unit's inputs become needed in turn, until everything needed is in the "kitchen" (the
available items). The weighted variant prefers units whose motion has the higher success rate.

Plain greedy can walk into dead ends (a producer whose inputs cannot be made) and cycles (a
merged FOON holds units that undo each other). foonkit first computes, forwards from the
kitchen, the cheapest way to make every object (Knuth's generalisation of Dijkstra to AND/OR
graphs: a unit costs one step plus its inputs; in the weighted variant a step costs
-log(success rate), so the likelier path wins), then walks back from the goal along those
choices. Each choice uses only cheaper objects, so the walk never loops, never dead-ends, and
finds a tree whenever one exists; units whose inputs are all at hand cost least, as in FOON's
greedy rule.

The tree is a ``plan`` in execution order (found by running it forwards from the kitchen). A
network merges revisited states into one node (a cup empty before and after a pour), which in a
plan would be a cycle; the tree gives each later occurrence its own node (``o7.2``), so it
validates as a plan.
"""

from __future__ import annotations

import heapq
import math
from collections import deque
from collections.abc import Iterable

from ..errors import NotFound, UnknownName
from ..schema import Plan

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

    weighted = bool(weights) or any(a.success_rate is not None for a in plan.actions)

    def step_cost(unit_id: str) -> float:
        if not weighted:
            return 1.0
        r = rate(unit_id)
        return STEP + (-math.log(r) if r > 0 else IMPOSSIBLE)

    cost, best = _best_producers(plan, kitchen, inputs, step_cost, position)
    # a goal that is already available gives an empty tree: try the ones to be made first
    for goal in sorted(goals, key=lambda g: (g in kitchen, cost.get(g, math.inf))):
        if goal not in cost:
            continue
        chosen: list[str] = []
        needed = deque([goal])
        requested = {goal}
        while needed:
            item = needed.popleft()
            if item in kitchen:
                continue
            unit = best[item]
            chosen.append(unit)
            for i in sorted(inputs[unit], key=lambda o: (cost[o], o)):
                if i not in requested:
                    requested.add(i)
                    needed.append(i)
        return _sub_plan(plan, list(dict.fromkeys(chosen)), goal, kitchen, rate)
    labels = {n.id: n.label for n in plan.objects}
    names = ", ".join(sorted({labels.get(g, g) for g in goals}))
    raise NotFound(
        f"no task tree makes {names} from the {len(kitchen)} available item(s): "
        "some input on every path is neither available nor made by any unit"
    )


#: Cost of a unit beyond its motion's -log(success rate), so every step costs something.
STEP = 1e-6
#: Cost of a unit whose success rate is 0: used only when nothing else makes the object.
IMPOSSIBLE = 1e6


def _best_producers(
    plan: Plan, kitchen: set[str], inputs: dict[str, set[str]], step_cost, position: dict[str, int]
) -> tuple[dict[str, float], dict[str, str]]:
    """Cheapest cost of making each object and the unit that makes it so (Knuth's 1977
    generalisation of Dijkstra to AND/OR graphs): a unit costs its step cost plus the costs of
    all its inputs; an object costs its cheapest producer; kitchen items cost 0. Every step
    costs more than 0, so an object's chosen producer only uses cheaper objects: following the
    choices backwards from a goal can never loop."""
    cost = {o: 0.0 for o in kitchen}
    best: dict[str, str] = {}
    done: set[str] = set()
    missing = {u.id: len(inputs[u.id]) for u in plan.units}
    total = {u.id: 0.0 for u in plan.units}
    consumers: dict[str, list[str]] = {}
    for u in plan.units:
        for i in inputs[u.id]:
            consumers.setdefault(i, []).append(u.id)
    outputs = {
        u.id: [r.object for r in u.outputs if r.object not in inputs[u.id]] for u in plan.units
    }
    heap = [(0.0, o) for o in sorted(kitchen)]
    heapq.heapify(heap)

    def offer(uid: str) -> None:
        c = total[uid] + step_cost(uid)
        for o in outputs[uid]:
            if o in done:
                continue
            old = cost.get(o)
            if old is None or c < old or (c == old and position[uid] < position[best[o]]):
                cost[o], best[o] = c, uid
                heapq.heappush(heap, (c, o))

    for u in plan.units:
        if missing[u.id] == 0:
            offer(u.id)
    while heap:
        c, o = heapq.heappop(heap)
        if o in done or c != cost[o]:
            continue
        done.add(o)
        for uid in consumers.get(o, ()):
            missing[uid] -= 1
            total[uid] += c
            if missing[uid] == 0:
                offer(uid)
    return cost, best


def _execution_order(plan: Plan, unit_ids: set[str], kitchen: set[str]) -> list:
    """The chosen units in the order they can run from the kitchen (plan order among ties)."""
    remaining = [u for u in plan.units if u.id in unit_ids]
    available = set(kitchen)
    order = []
    while remaining:
        ready = next((u for u in remaining if {r.object for r in u.inputs} <= available), None)
        if ready is None:  # cannot happen for a tree from retrieve_task_tree; keep the rest
            order.extend(remaining)
            break
        remaining.remove(ready)
        order.append(ready)
        available.update(r.object for r in ready.outputs)
    return order


def linearise(plan: Plan) -> Plan:
    """``plan`` with every state occurrence its own node: an output object that already exists
    (it was available before the unit ran) becomes a copy with a fresh id (``o7.2``), and later
    units use the copy. Objects a unit keeps unchanged (input and output) keep their id."""
    nodes = {n.id: n for n in plan.objects}
    current: dict[str, str] = {}
    existing: set[str] = set()
    copies: dict[str, int] = {}
    objects = {}
    units, actions = [], {a.id: a for a in plan.actions}
    new_actions = []
    for unit in plan.units:
        in_map = {r.object: current.get(r.object, r.object) for r in unit.inputs}
        existing.update(in_map.values())
        out_map = {}
        for ref in unit.outputs:
            if ref.object in in_map:
                out_map[ref.object] = in_map[ref.object]
                continue
            now = current.get(ref.object, ref.object)
            if now in existing:
                copies[ref.object] = copies.get(ref.object, 1) + 1
                now = f"{ref.object}.{copies[ref.object]}"
                current[ref.object] = now
            existing.add(now)
            out_map[ref.object] = now
        for old, new in (*in_map.items(), *out_map.items()):
            objects.setdefault(new, nodes[old].model_copy(update={"id": new}))
        units.append(
            unit.model_copy(
                update={
                    "inputs": [
                        r.model_copy(update={"object": in_map[r.object]}) for r in unit.inputs
                    ],
                    "outputs": [
                        r.model_copy(update={"object": out_map[r.object]}) for r in unit.outputs
                    ],
                }
            )
        )
        action = actions.get(unit.action)
        if action is not None:
            roles = {
                role: in_map.get(oid, out_map.get(oid, oid)) for role, oid in action.roles.items()
            }
            new_actions.append(action.model_copy(update={"roles": roles}))
    return plan.model_copy(
        update={"objects": list(objects.values()), "actions": new_actions, "units": units}
    )


def _sub_plan(plan: Plan, unit_ids: list[str], goal: str, kitchen: set[str], rate) -> Plan:
    order = _execution_order(plan, set(unit_ids), kitchen)
    action_ids = {u.action for u in order}
    object_ids = {r.object for u in order for r in (*u.inputs, *u.outputs)}
    sub = plan.model_copy(
        update={
            "kind": "plan",
            "objects": [n for n in plan.objects if n.id in object_ids],
            "actions": [a for a in plan.actions if a.id in action_ids],
            "units": order,
        }
    )
    goal_node = next(n for n in plan.objects if n.id == goal)
    metadata = plan.metadata.model_copy(
        update={
            "name": f"task tree: {goal_node.label}",
            "extra": {
                **plan.metadata.extra,
                "goal": goal,
                "kitchen_size": len(kitchen),
                "success_probability": math.prod(rate(u.id) for u in order),
            },
        }
    )
    return linearise(sub.model_copy(update={"metadata": metadata}))
