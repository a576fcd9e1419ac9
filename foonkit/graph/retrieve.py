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

import difflib
import heapq
import math
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass

from ..errors import NotFound, UnknownName
from ..schema import ObjectNode, Plan, State
from .identity import object_name

#: FOON's base states (foon_api ``_isBaseState``): an object used in one of these is at hand in
#: any kitchen (an empty bowl, a stove that is off, a whole onion).
BASE_STATES = frozenset({"empty", "off", "off (ready)", "clean", "whole", "unpeeled", "clove"})
#: Object attribute a merge sets: the sources (recipes) the object is a starting item of.
STARTING_ITEM_OF = "starting_item_of"


@dataclass(frozen=True)
class Item:
    """An object a kitchen holds, or a goal to make: a label (and instance) in some states.

    In a kitchen, an item is exact: a node matches when it has exactly these states (label,
    related object and contents each). As a goal, an item names what the object must have: a
    node matches when each of the goal's states is among its states (a goal state without a
    related object or contents matches any). ``sadman3`` items (``{label, states, ingredients,
    container}``) compare in that form: plain state labels, the contents of every ``contains``
    state, and the first related object as the container.
    """

    label: str
    instance: int | None = None
    states: tuple[State, ...] = ()
    sadman3: tuple[tuple[str, ...], tuple[str, ...], str | None] | None = None
    where: str = ""

    def text(self) -> str:
        """The item as a ``label[#k][:state, ...]`` line."""
        name = self.label if self.instance is None else f"{self.label}#{self.instance}"
        if self.sadman3 is not None:
            states, ingredients, container = self.sadman3
            parts = list(states) + (
                [f"contains {{{', '.join(ingredients)}}}"] if ingredients else []
            )
            parts += [f"in [{container}]"] if container else []
        else:
            parts = [_state_text(st) for st in self.states]
        return name + (":" + ", ".join(parts) if parts else "")


def _state_text(state: State) -> str:
    text = state.label
    if state.related:
        text += f" [{state.related}]"
    if state.contents is not None:
        text += " {" + ", ".join(state.contents) + "}"
    return text


def _state_key(state: State) -> tuple:
    return (state.label, state.related or "", tuple(sorted(state.contents or ())))


def sadman3_view(node: ObjectNode) -> tuple[tuple[str, ...], tuple[str, ...], str | None]:
    """A node as sadman3's JSON writes an object: (sorted plain state labels, sorted
    ingredients, container)."""
    plain, ingredients, container = set(), set(), None
    for st in node.states:
        if st.contents is not None:
            ingredients.update(st.contents)
        elif st.related:
            container = container or st.related
        else:
            plain.add(st.label)
    return tuple(sorted(plain)), tuple(sorted(ingredients)), container


def holds(node: ObjectNode, item: Item) -> bool:
    """Whether ``node`` is exactly the kitchen item ``item``."""
    if node.label != item.label or (item.instance is not None and node.instance != item.instance):
        return False
    if item.sadman3 is not None:
        states, ingredients, container = item.sadman3
        return sadman3_view(node) == (tuple(sorted(states)), tuple(sorted(ingredients)), container)
    return sorted(map(_state_key, node.states)) == sorted(map(_state_key, item.states))


def fulfils(node: ObjectNode, goal: Item) -> bool:
    """Whether ``node`` has everything the goal ``goal`` names."""
    if node.label != goal.label or (goal.instance is not None and node.instance != goal.instance):
        return False
    for want in goal.states:
        if not any(
            st.label == want.label
            and (want.related is None or st.related == want.related)
            and (want.contents is None or sorted(st.contents or ()) == sorted(want.contents))
            for st in node.states
        ):
            return False
    return True


def goal_nodes(plan: Plan, goal: Item) -> list[str]:
    """Object ids matching the goal: goal-marked nodes first, then the fewest extra states,
    then plan order."""
    labelled = [n for n in plan.objects if n.label == goal.label]
    if not labelled:
        raise UnknownName("goal object", goal.label, {n.label for n in plan.objects})
    matches = [n for n in labelled if fulfils(n, goal)]
    if not matches:
        known = sorted({object_name(n) for n in labelled})
        raise NotFound(
            f"no {goal.label!r} node has {goal.text()!r}; its nodes are: " + " | ".join(known[:10])
        )
    order = {n.id: i for i, n in enumerate(plan.objects)}
    matches.sort(key=lambda n: (not n.goal, len(n.states) - len(goal.states), order[n.id]))
    return [n.id for n in matches]


def kitchen_from_items(plan: Plan, items: Iterable[Item]) -> tuple[set[str], list[Item]]:
    """The object ids the kitchen items are, and the items that match no node."""
    by_label: dict[str, list[ObjectNode]] = {}
    for node in plan.objects:
        by_label.setdefault(node.label, []).append(node)
    available, unmatched = set(), []
    for item in items:
        found = [n.id for n in by_label.get(item.label, ()) if holds(n, item)]
        available.update(found)
        if not found:
            unmatched.append(item)
    return available, unmatched


def starting_items(plan: Plan) -> set[str]:
    """Objects the plan uses before any of its units makes them, in its unit order: what the
    demonstration starts with (a cutting board used empty and made empty again later is one)."""
    made: set[str] = set()
    start: set[str] = set()
    for unit in plan.units:
        start.update(r.object for r in unit.inputs if r.object not in made)
        made.update(unit.produced())
    return start


def base_state_items(plan: Plan) -> set[str]:
    """Inputs whose states are all FOON base states (``BASE_STATES``)."""
    base = set()
    nodes = {n.id: n for n in plan.objects}
    for unit in plan.units:
        for ref in unit.inputs:
            node = nodes.get(ref.object)
            if node and node.states and all(s.label.lower() in BASE_STATES for s in node.states):
                base.add(node.id)
    return base


def default_kitchen(plan: Plan) -> set[str]:
    """What retrieval may take as given when no kitchen is named:

    * the starting items of each source recipe: a merge marks every object that a source used
      before making it (``attrs["starting_item_of"]``); an unmerged plan uses its own
      ``starting_items``;
    * every object no unit makes;
    * every input in FOON's base states (``BASE_STATES``).
    """
    marked = {n.id for n in plan.objects if n.attrs.get(STARTING_ITEM_OF)}
    made = {o for unit in plan.units for o in unit.produced()}
    never_made = {n.id for n in plan.objects} - made
    return (marked or starting_items(plan)) | never_made | base_state_items(plan)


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
    raise NotFound(_why_no_tree(plan, goals, kitchen, cost, inputs, producers))


def _why_no_tree(plan, goals, kitchen, cost, inputs, producers, limit: int = 4) -> str:
    """What blocks the goal: the unavailable objects nearest to it (breadth first, backwards
    over the units that could make what is needed) that no unit makes, with what needs them and
    the closest objects that are at hand or can be made."""
    nodes = {n.id: n for n in plan.objects}
    units = {u.id: u for u in plan.units}
    actions = {a.id: a for a in plan.actions}
    needed_by: dict[str, str] = {}
    frontier, seen, missing = list(goals), set(goals), []
    while frontier and not missing:
        deeper = []
        for obj in frontier:
            makers = producers.get(obj, [])
            if not makers:
                missing.append(obj)
            for uid in makers:
                for i in sorted(inputs[uid]):
                    if i not in cost and i not in seen:
                        seen.add(i)
                        needed_by.setdefault(i, uid)
                        deeper.append(i)
        frontier = deeper
    goal_name = object_name(nodes[goals[0]])
    others = f" (nor {len(goals) - 1} other object(s) the goal names)" if len(goals) > 1 else ""
    lines = [f"no task tree makes {goal_name!r}{others} from the {len(kitchen)} available item(s)"]
    reachable = [n for n in plan.objects if n.id in cost]
    for obj in missing[:limit]:
        node = nodes[obj]
        text = f"nothing makes {object_name(node)!r}"
        if obj in needed_by:
            action = actions.get(units[needed_by[obj]].action)
            where = f" at {action.origin}" if action and action.origin else ""
            text += f", which {action.label if action else '?'!r}{where} needs"
        similar = _closest(node, reachable)
        if similar is not None:
            made = [u for u in producers.get(similar.id, []) if u in units]
            action = actions.get(units[made[0]].action) if made else None
            how = "at hand" if similar.id in kitchen else "made"
            if action is not None and similar.id not in kitchen and action.origin:
                how += f" at {action.origin}"
            text += f"; closest that is {how}: {object_name(similar)!r}"
        lines.append(text)
    if len(missing) > limit:
        lines.append(f"and {len(missing) - limit} more")
    return "; ".join(lines) + "; pass --kitchen FILE to say what is at hand"


def _closest(node: ObjectNode, candidates: list[ObjectNode]) -> ObjectNode | None:
    """The candidate with the same label whose states read most alike, if any."""
    same = [c for c in candidates if c.label == node.label]
    if not same:
        return None
    want = object_name(node)
    return max(same, key=lambda c: difflib.SequenceMatcher(None, want, object_name(c)).ratio())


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
    """The chosen units in the order they can run from the kitchen: each time, the first unit
    (in plan order) whose inputs are all available. Kahn's algorithm with a heap of plan
    positions: linear in units and edges up to the heap's log, whatever order the plan lists
    its units in."""
    chosen = [u for u in plan.units if u.id in unit_ids]
    available = set(kitchen)
    missing, waiting, ready = [], {}, []
    for i, unit in enumerate(chosen):
        needs = {r.object for r in unit.inputs} - available
        missing.append(len(needs))
        for obj in needs:
            waiting.setdefault(obj, []).append(i)
        if not needs:
            ready.append(i)
    heapq.heapify(ready)
    order, placed = [], [False] * len(chosen)
    while ready:
        i = heapq.heappop(ready)
        order.append(chosen[i])
        placed[i] = True
        for ref in chosen[i].outputs:
            if ref.object in available:
                continue
            available.add(ref.object)
            for j in waiting.pop(ref.object, ()):
                missing[j] -= 1
                if missing[j] == 0:
                    heapq.heappush(ready, j)
    if len(order) < len(chosen):  # cannot happen for a tree from retrieve_task_tree
        order.extend(u for i, u in enumerate(chosen) if not placed[i])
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
