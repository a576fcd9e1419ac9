"""Semantic checks of plans: the rules JSON Schema cannot express.

Structure (JSON Schema and the pydantic model) is checked first (``foonkit.check.structure``);
this checks a ``Plan`` that was read:

- ids: unique across objects, actions and units (FK101); references resolve (FK102) to a node
  of the right kind, so edges run object -> action -> object (FK103);
- units: at least one input (FK105) and one output (FK104), one action node per unit (FK106);
  roles bind objects of the unit (FK110);
- values: poses finite (FK201) with unit quaternions (FK202 normalised within
  ``QUATERNION_TOLERANCE``, FK203 beyond), frame spans ordered (FK204), confidences and
  success rates in [0, 1] (FK205);
- state continuity in a ``plan`` (FK301): every input of a unit is initial (made by no unit)
  or made by an earlier unit in the plan's order;
- cycles: an error in a ``plan`` (FK108), a warning in a ``network`` (FK109), where merged FOONs
  hold legitimate state cycles (a mixer turned on and off).

Checks against a domain are ``foonkit.check.domain.check_plan_against_domain``.
"""

from __future__ import annotations

import math
from collections import Counter
from pathlib import Path

from ..diagnostics import Diagnostic, diag
from ..graph.identity import object_name
from ..graph.retrieve import STARTING_ITEM_OF
from ..schema import Plan, Pose
from ..schema.plan import producers

#: |norm - 1| up to this is normalised with a warning; beyond it the quaternion is an error.
QUATERNION_TOLERANCE = 1e-2
#: |norm - 1| below this is treated as exactly unit length.
QUATERNION_EXACT = 1e-6


def check_plan(
    plan: Plan, *, path: str = "", folder: Path | None = None, cycles: bool = True
) -> list[Diagnostic]:
    """Every semantic problem of ``plan`` (the plan checker of the kinds table); without
    ``cycles`` dependency cycles are not looked for (FOON files, whose revisited states are
    expected: ``foonkit.check.load.foon_checks``)."""
    out: list[Diagnostic] = []
    where = {"path": path}
    out += _check_ids(plan, where)
    out += _check_units(plan, where)
    out += _check_values(plan, where)
    if not any(d.code in ("FK101", "FK102", "FK103") for d in out):
        if cycles or plan.kind == "plan":
            out += cycle_diagnostics(plan, path)
        if plan.kind == "plan":
            out += _check_continuity(plan, where)
    return out


def _check_ids(plan: Plan, where) -> list[Diagnostic]:
    ids = [n.id for n in plan.objects] + [a.id for a in plan.actions] + [u.id for u in plan.units]
    if len(set(ids)) == len(ids):
        return []  # the usual case, found without building a pointer per node
    out = []
    seen: dict[str, str] = {}
    for section in ("objects", "actions", "units"):
        for i, item in enumerate(getattr(plan, section)):
            pointer = f"/{section}/{i}/id"
            if item.id in seen:
                out.append(
                    diag(
                        "FK101",
                        f"id {item.id!r} is used again (first at {seen[item.id]})",
                        pointer=pointer,
                        **where,
                    )
                )
            else:
                seen[item.id] = pointer
    return out


def distinct_sides(plan: Plan) -> dict[int, list]:
    """Every distinct side list of the plan's units by its ``id`` (readers let units with the
    same inputs or outputs share one list, so checks look at each once)."""
    sides: dict[int, list] = {}
    for unit in plan.units:
        sides[id(unit.inputs)] = unit.inputs
        sides[id(unit.outputs)] = unit.outputs
    return sides


def _suspect_units(plan: Plan, objects, actions, sides: dict[int, list]) -> list[int]:
    """Positions of the units that may have a finding of ``_check_units``: a side that is
    empty, names an id that is not an object node or names one object twice, or an action
    that is not an action node. Found with set operations over all units; the per-reference
    checks (which build messages) then run on these units only."""
    suspects = []
    repeats = {key for key, side in sides.items() if len({r.object for r in side}) < len(side)}
    for i, unit in enumerate(plan.units):
        ins, outs = unit.inputs, unit.outputs
        if (
            not ins
            or not outs
            or id(ins) in repeats
            or id(outs) in repeats
            or unit.action not in actions
        ):
            suspects.append(i)
    named = {r.object for side in sides.values() for r in side}
    unknown = named - objects.keys()
    if unknown:
        suspects += [
            i
            for i, unit in enumerate(plan.units)
            if any(r.object in unknown for r in (*unit.inputs, *unit.outputs))
        ]
    return sorted(set(suspects))


def _check_units(plan: Plan, where) -> list[Diagnostic]:
    out = []
    objects = {n.id: n for n in plan.objects}
    actions = {a.id for a in plan.actions}
    units = {u.id for u in plan.units}
    sides = distinct_sides(plan)
    for i in _suspect_units(plan, objects, actions, sides):
        unit = plan.units[i]
        base = f"/units/{i}"
        for side in ("inputs", "outputs"):
            refs = getattr(unit, side)
            if not refs:
                code = "FK105" if side == "inputs" else "FK104"
                out.append(
                    diag(
                        code,
                        f"unit {unit.id!r} has no {side}; a functional unit needs "
                        f"at least one input and one output",
                        pointer=f"{base}/{side}",
                        **where,
                    )
                )
            seen_here: set[str] = set()
            for j, ref in enumerate(refs):
                pointer = f"{base}/{side}/{j}"
                if ref.object not in objects:
                    if ref.object in actions or ref.object in units:
                        out.append(
                            diag(
                                "FK103",
                                f"{side[:-1]} {ref.object!r} is not an object "
                                "node; edges must run object -> action -> object",
                                pointer=pointer,
                                **where,
                            )
                        )
                    else:
                        out.append(
                            diag(
                                "FK102",
                                f"{side[:-1]} {ref.object!r} names no object node",
                                pointer=pointer,
                                **where,
                            )
                        )
                elif ref.object in seen_here:
                    out.append(
                        diag(
                            "FK111",
                            f"object {object_name(objects[ref.object])!r} is listed twice "
                            f"in {side}",
                            pointer=pointer,
                            **where,
                        )
                    )
                seen_here.add(ref.object)
        if unit.action not in actions:
            code = "FK103" if unit.action in objects else "FK102"
            out.append(
                diag(
                    code,
                    f"action {unit.action!r} names no action node",
                    pointer=f"{base}/action",
                    **where,
                )
            )
    users = Counter(unit.action for unit in plan.units)
    once = len(users) == len(plan.units) == len(plan.actions) and users.keys() == actions
    misused = set() if once else {a.id for a in plan.actions if users[a.id] != 1}
    positions: dict[str, list[int]] = {}
    for i, unit in enumerate(plan.units if misused else ()):
        if unit.action in misused:
            positions.setdefault(unit.action, []).append(i)
    for j, action in enumerate(plan.actions):
        if action.id in misused:
            used_by = positions.get(action.id, [])
            what = (
                "no unit"
                if not used_by
                else f"{len(used_by)} units ({', '.join(map(str, used_by))})"
            )
            out.append(
                diag(
                    "FK106",
                    f"action {action.id!r} is used by {what}; each action node "
                    "belongs to exactly one unit",
                    pointer=f"/actions/{j}",
                    **where,
                )
            )
    with_roles = {a.id for a in plan.actions if a.roles}
    unit_objects = {
        u.action: {r.object for r in (*u.inputs, *u.outputs)}
        for u in plan.units
        if u.action in with_roles
    }
    for j, action in enumerate(plan.actions):
        members = unit_objects.get(action.id)
        if members is None:
            continue
        for role, oid in action.roles.items():
            if oid not in members:
                out.append(
                    diag(
                        "FK110",
                        f"role {role!r} binds {oid!r}, which is not an input or output of its unit",
                        pointer=f"/actions/{j}/roles/{role}",
                        **where,
                    )
                )
    used_objects = {r.object for side in sides.values() for r in side}
    for i, node in enumerate(plan.objects):
        if node.id not in used_objects:
            out.append(
                diag(
                    "FK107",
                    f"object {object_name(node)!r} ({node.id}) is in no unit",
                    pointer=f"/objects/{i}",
                    **where,
                )
            )
    return out


def quaternion_problem(pose: Pose, pointer: str, where) -> Diagnostic | None:
    """FK201/FK202/FK203 for one pose, or None when it is fine."""
    if not pose.is_finite():
        return diag(
            "FK201",
            f"pose has non-finite values: position {list(pose.position)}, "
            f"quaternion {list(pose.quaternion)}",
            pointer=pointer,
            **where,
        )
    norm = math.sqrt(sum(q * q for q in pose.quaternion))
    if abs(norm - 1.0) <= QUATERNION_EXACT:
        return None
    if abs(norm - 1.0) <= QUATERNION_TOLERANCE:
        return diag(
            "FK202",
            f"quaternion norm is {norm:.6f}, expected 1; normalised",
            pointer=pointer + "/quaternion",
            **where,
        )
    return diag(
        "FK203",
        f"quaternion norm is {norm:.6g}, expected 1 (within "
        f"{QUATERNION_TOLERANCE}); quaternions are [x, y, z, w]",
        pointer=pointer + "/quaternion",
        **where,
    )


def _poses_in(value, pointer: str):
    """Poses held in an action's params (dicts with position and quaternion), with pointers."""
    if isinstance(value, dict):
        if "position" in value and "quaternion" in value:
            try:
                yield Pose.model_validate(value), pointer
            except Exception:  # noqa: BLE001 - malformed params pose: reported as such below
                yield None, pointer
            return
        for key, item in value.items():
            yield from _poses_in(item, f"{pointer}/{key}")
    elif isinstance(value, list):
        for k, item in enumerate(value):
            yield from _poses_in(item, f"{pointer}/{k}")


def _check_values(plan: Plan, where) -> list[Diagnostic]:
    out = []
    for i, node in enumerate(plan.objects):
        if node.pose is not None:
            problem = quaternion_problem(node.pose, f"/objects/{i}/pose", where)
            if problem:
                out.append(problem)
    for j, action in enumerate(plan.actions):
        if not action.params and action.span is None:
            if action.confidence is None and action.success_rate is None:
                continue  # nothing to check (most FOON actions)
        base = f"/actions/{j}"
        for pose, pointer in _poses_in(action.params, f"{base}/params"):
            if pose is None:
                out.append(
                    diag(
                        "FK201",
                        "expected a pose {position: [x, y, z], quaternion: [x, y, z, w], frame}",
                        pointer=pointer,
                        **where,
                    )
                )
            else:
                problem = quaternion_problem(pose, pointer, where)
                if problem:
                    out.append(problem)
        if action.span is not None:
            s, e = action.span.start, action.span.end
            if s < 0 or e < s:
                out.append(
                    diag(
                        "FK204",
                        f"frame span [{s}, {e}] must have 0 <= start <= end",
                        pointer=f"{base}/span",
                        **where,
                    )
                )
        for field in ("confidence", "success_rate"):
            value = getattr(action, field)
            if value is not None and not (math.isfinite(value) and 0.0 <= value <= 1.0):
                out.append(
                    diag(
                        "FK205",
                        f"{field} is {value}, expected a number in [0, 1]",
                        pointer=f"{base}/{field}",
                        **where,
                    )
                )
    return out


def unit_cycle(plan: Plan, at_hand: frozenset[str] = frozenset()) -> list[int] | None:
    """Positions of units that form a dependency cycle (the first closing unit repeated at
    the end), or None. A unit depends on every other unit that makes one of its inputs, except
    inputs ``at_hand``.

    The search runs on the plan's own graph (unit -> the objects it makes -> the units that use
    them), not on unit-to-unit dependencies: a state made by n units and used by n others has
    2n edges there but n^2 dependencies, so the search stays linear in units and edges. An
    iterative depth-first search (no recursion limit)."""
    consumers: dict[str, list[int]] = {}
    for i, unit in enumerate(plan.units):
        for ref in unit.inputs:
            if ref.object not in at_hand:
                consumers.setdefault(ref.object, []).append(i)
    made = [unit.produced() for unit in plan.units]
    unit_state = [0] * len(plan.units)  # 0 new, 1 on the path, 2 done
    object_done: set[str] = set()  # objects whose consumers were all searched
    for root in range(len(plan.units)):
        if unit_state[root]:
            continue
        unit_state[root] = 1
        path = [root]  # units on the current path
        stack = [_unit_children(root, made, consumers, object_done)]
        while stack:
            child = next(stack[-1], None)
            if child is None:
                stack.pop()
                done = path.pop()
                unit_state[done] = 2
                continue
            obj, consumer = child
            if consumer is None:  # every consumer of ``obj`` has been searched
                object_done.add(obj)
            elif unit_state[consumer] == 1:
                return path[path.index(consumer) :] + [consumer]
            elif unit_state[consumer] == 0:
                unit_state[consumer] = 1
                path.append(consumer)
                stack.append(_unit_children(consumer, made, consumers, object_done))
    return None


def _unit_children(i: int, made, consumers, object_done: set[str]):
    """(object, consumer) for each unit that uses something unit ``i`` makes, then
    (object, None) once an object's consumers are done; objects already searched are
    skipped (linear: each object's consumers are listed once)."""
    for obj in made[i]:
        if obj in object_done:
            continue
        for consumer in consumers.get(obj, ()):
            yield obj, consumer
        yield obj, None


def cycle_diagnostics(plan: Plan, path: str = "", revisits: bool = False) -> list[Diagnostic]:
    """FK108 for a cycle in a ``plan`` (a demonstration must be acyclic); FK109 for a cycle in
    a ``network`` that is more than a revisited state.

    In a network, a recipe's starting items (``attrs["starting_item_of"]``, set by a merge) are
    at hand: a bowl a recipe starts with empty and empties again later closes no cycle; a cycle
    among the states units make is reported (a mixer turned on and off). A FOON file read on
    its own is a demonstration in its order, where such revisits are expected: its reader
    leaves FK109 out (``foonkit.check.load.foon_checks``). ``revisits=True`` reports every
    cycle of the dependency graph.
    """
    where = {"path": path}
    at_hand: frozenset[str] = frozenset()
    if plan.kind == "network" and not revisits:
        at_hand = frozenset(n.id for n in plan.objects if n.attrs.get(STARTING_ITEM_OF))
    cycle = unit_cycle(plan, at_hand)
    if cycle is None:
        return []
    ids = " -> ".join(plan.units[i].id for i in cycle)
    if plan.kind == "plan":
        return [
            diag(
                "FK108",
                f"units form a cycle: {ids}; a plan must be acyclic (use kind 'network' for "
                "merged FOONs)",
                pointer=f"/units/{cycle[0]}",
                **where,
            )
        ]
    return [diag("FK109", f"units form a cycle: {ids}", pointer=f"/units/{cycle[0]}", **where)]


def _check_continuity(plan: Plan, where) -> list[Diagnostic]:
    out = []
    made_by_units = producers(plan)  # positions in plan order: the first is the earliest
    nodes = {n.id: n for n in plan.objects}
    for i, unit in enumerate(plan.units):
        for j, ref in enumerate(unit.inputs):
            made_by = made_by_units.get(ref.object)
            if made_by and made_by[0] > i:
                later = plan.units[made_by[0]].id
                node = nodes.get(ref.object)
                name = object_name(node) if node is not None else ref.object
                out.append(
                    diag(
                        "FK301",
                        f"input {name!r} of unit "
                        f"{unit.id!r} is not available yet: it is made only by "
                        f"the later unit {later!r}",
                        pointer=f"/units/{i}/inputs/{j}",
                        **where,
                    )
                )
    return out


def _unit_quaternion(pose: Pose) -> Pose:
    """``pose`` scaled to a unit quaternion when within tolerance, else unchanged."""
    if not pose.is_finite():
        return pose
    norm = math.sqrt(sum(q * q for q in pose.quaternion))
    if QUATERNION_EXACT < abs(norm - 1) <= QUATERNION_TOLERANCE:
        return pose.model_copy(update={"quaternion": tuple(q / norm for q in pose.quaternion)})
    return pose


def _normalised_params(value):
    if isinstance(value, dict):
        if "position" in value and "quaternion" in value:
            try:
                pose = Pose.model_validate(value)
            except Exception:  # noqa: BLE001 - malformed: left for validation to report
                return value
            return _unit_quaternion(pose).model_dump(mode="json")
        return {k: _normalised_params(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_normalised_params(v) for v in value]
    return value


def normalised(plan: Plan) -> Plan:
    """``plan`` with quaternions within tolerance of unit length scaled to it, in object poses
    and in action params alike (the FK202 warning says "normalised")."""
    objects = [
        n.model_copy(update={"pose": _unit_quaternion(n.pose)}) if n.pose is not None else n
        for n in plan.objects
    ]
    actions = [
        a.model_copy(update={"params": _normalised_params(a.params)}) if a.params else a
        for a in plan.actions
    ]
    return plan.model_copy(update={"objects": objects, "actions": actions})
