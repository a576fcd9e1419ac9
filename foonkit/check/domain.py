"""Checks that involve a domain: a domain file itself, and a plan against a domain.

``check_domain`` checks a domain's references (every class, state, role and action it names
must be declared: FK409; a dataset label both mapped and ignored: FK410) and its size (the
decoder's state space within ``foonkit.io.limits``: FK419).
``check_plan_against_domain`` checks a plan's units against the domain's action schemas: known
actions (FK401) and classes (FK402), roles bound to allowed classes (FK403), preconditions
(FK404), instance counts (FK405), declared states (FK406), effects (FK407) and initial states
(FK408), and warns when the plan stops short of the domain's goal (FK417, ``goal``).
"""

from __future__ import annotations

import math
from pathlib import Path

from ..diagnostics import Diagnostic, diag
from ..io.limits import MAX_DECODER_STATES, MAX_INSTANCES
from ..schema.domain import Domain, effect_map, state_labels
from ..schema.plan import ObjectNode, Plan, producers
from .goal import goal_diagnostics, goal_reference_diagnostics


def check_domain(domain: Domain, *, path: str = "", folder: Path | None = None) -> list[Diagnostic]:
    """Reference problems of a domain file and whether foonkit can decode with it (the domain
    checker of the kinds table)."""
    return _size_diagnostics(domain, path) + _reference_diagnostics(domain, path)


def decoder_states_bound(domain: Domain) -> int:
    """An upper bound on the domain states the plan decoder enumerates: per object class, the
    multisets of ``count`` instances over its states (instances of a class are alike until
    the tracker names them), multiplied over the classes."""
    total = 1
    for decl in domain.objects.values():
        total *= math.comb(len(decl.states) + decl.count - 1, decl.count)
    return total


def _size_diagnostics(domain: Domain, path: str) -> list[Diagnostic]:
    """FK419: more instances of a class than ``MAX_INSTANCES``, or a state space over
    ``MAX_DECODER_STATES``: decoding with such a domain would take minutes or all memory, so it
    is refused when the domain is loaded."""
    out = []
    for cls, decl in domain.objects.items():
        if decl.count > MAX_INSTANCES:
            out.append(
                diag(
                    "FK419",
                    f"{decl.count} instances of {cls!r}; foonkit decodes at most {MAX_INSTANCES}",
                    pointer=f"/objects/{cls}/count",
                    path=path,
                )
            )
    if not out and decoder_states_bound(domain) > MAX_DECODER_STATES:
        sizes = ", ".join(
            f"{cls} {decl.count} x {len(decl.states)} states"
            for cls, decl in domain.objects.items()
        )
        out.append(
            diag(
                "FK419",
                f"the decoder's state space would have up to {decoder_states_bound(domain):,} "
                f"domain states ({sizes}); foonkit decodes at most {MAX_DECODER_STATES:,}",
                pointer="/objects",
                path=path,
            )
        )
    return out


def _reference_diagnostics(domain: Domain, path: str) -> list[Diagnostic]:
    out: list[Diagnostic] = []

    def bad(pointer: str, message: str) -> None:
        out.append(diag("FK409", message, pointer=pointer, path=path))

    for cls, decl in domain.objects.items():
        labels = [s.label for s in decl.states]
        for i, s in enumerate(decl.states):
            if s.related is not None and s.related not in domain.objects:
                bad(
                    f"/objects/{cls}/states/{i}/related",
                    f"related class {s.related!r} is not declared",
                )
        for i, init in enumerate(decl.initial):
            if init not in labels:
                bad(
                    f"/objects/{cls}/initial/{i}",
                    f"initial state {init!r} is not a state of {cls!r}; states: {labels}",
                )
    if domain.anchor is not None and domain.anchor not in domain.objects:
        bad("/anchor", f"anchor class {domain.anchor!r} is not declared")
    for name, schema in domain.actions.items():
        at = f"/actions/{name}"
        for role, classes in schema.roles.items():
            for cls in classes:
                if cls not in domain.objects:
                    bad(
                        f"{at}/roles/{role}",
                        f"class {cls!r} is not declared; classes: {sorted(domain.objects)}",
                    )
        for role in [*schema.moving, *schema.requires, *schema.effects]:
            if role not in schema.roles:
                bad(at, f"role {role!r} is used but not declared in roles {sorted(schema.roles)}")
        for role, states in schema.requires.items():
            for cls in schema.roles.get(role, []):
                if cls in domain.objects:
                    for st in states:
                        if st not in state_labels(domain, cls) and len(schema.roles[role]) == 1:
                            bad(f"{at}/requires/{role}", f"state {st!r} is not a state of {cls!r}")
        for cls in schema.class_effects:
            if cls not in domain.objects:
                bad(f"{at}/class_effects/{cls}", f"class {cls!r} is not declared")
        for role in schema.roles:
            for cls in schema.roles[role]:
                if cls not in domain.objects:
                    continue
                emap = effect_map(schema, role, cls)
                if emap is None:
                    continue
                states = state_labels(domain, cls)
                usable = [pre for pre in emap if pre in states]
                if not usable:
                    bad(
                        f"{at}/effects/{role}",
                        f"no pre-state of the effect applies to class {cls!r} (states: {states})",
                    )
                for pre in usable:
                    if emap[pre] not in states:
                        bad(
                            f"{at}/effects/{role}",
                            f"post-state {emap[pre]!r} is not a state of {cls!r}",
                        )
    for label, mapping in domain.labels.items():
        at = f"/labels/{label}"
        schema = domain.actions.get(mapping.action)
        if schema is None:
            bad(at, f"action {mapping.action!r} is not declared; actions: {sorted(domain.actions)}")
            continue
        if set(mapping.roles) != set(schema.roles):
            bad(
                at,
                f"roles {sorted(mapping.roles)} differ from the action's roles "
                f"{sorted(schema.roles)}",
            )
        for role, cls in mapping.roles.items():
            if role in schema.roles and cls not in schema.roles[role]:
                bad(at, f"role {role!r} may bind {schema.roles[role]}, not {cls!r}")
        if label in domain.background or label in domain.foreign:
            out.append(
                diag(
                    "FK410",
                    f"label {label!r} is mapped and also listed as background or foreign",
                    pointer=at,
                    path=path,
                )
            )
    for label in set(domain.background) & set(domain.foreign):
        out.append(
            diag(
                "FK410",
                f"label {label!r} is both background and foreign",
                pointer="/foreign",
                path=path,
            )
        )
    out += goal_reference_diagnostics(domain, path)
    return out


def _state(node: ObjectNode) -> str | None:
    return node.states[0].label if node.states else None


def check_plan_against_domain(plan: Plan, domain: Domain, path: str = "") -> list[Diagnostic]:
    """Diagnostics for ``plan`` checked against ``domain`` (FK401-FK408, FK417)."""
    out: list[Diagnostic] = []
    objects = {o.id: o for o in plan.objects}
    actions = {a.id: a for a in plan.actions}
    made = producers(plan)  # an object a unit only holds (a base) is not made by it

    for i, node in enumerate(plan.objects):
        at = f"/objects/{i}"
        decl = domain.objects.get(node.label)
        if decl is None:
            out.append(
                diag(
                    "FK402",
                    f"object class {node.label!r} is not in domain {domain.name!r}; classes: "
                    f"{sorted(domain.objects)}",
                    pointer=at,
                    path=path,
                )
            )
            continue
        if node.instance is not None and node.instance > decl.count:
            out.append(
                diag(
                    "FK405",
                    f"{node.name}: domain {domain.name!r} has {decl.count} {node.label} "
                    "instance(s)",
                    pointer=f"{at}/instance",
                    path=path,
                )
            )
        state = _state(node)
        if state is not None and state not in state_labels(domain, node.label):
            out.append(
                diag(
                    "FK406",
                    f"{node.name}: state {state!r} is not declared for {node.label!r}; "
                    f"states: {state_labels(domain, node.label)}",
                    pointer=f"{at}/states/0",
                    path=path,
                )
            )

    for ui, unit in enumerate(plan.units):
        at = f"/units/{ui}"
        action = actions.get(unit.action)
        if action is None:
            continue  # dangling ids are the structural validator's business
        schema = domain.actions.get(action.label)
        if schema is None:
            out.append(
                diag(
                    "FK401",
                    f"action {action.label!r} is not in domain {domain.name!r}; actions: "
                    f"{sorted(domain.actions)}",
                    pointer=f"{at}/action",
                    path=path,
                )
            )
            continue
        outputs = [objects[r.object] for r in unit.outputs if r.object in objects]
        for role in schema.roles:
            if role not in action.roles:
                out.append(
                    diag(
                        "FK403",
                        f"action {action.label!r} has no {role!r} role (roles: "
                        f"{sorted(schema.roles)})",
                        pointer=f"{at}/action",
                        path=path,
                    )
                )
        for role, object_id in action.roles.items():
            rat = f"{at}/action/roles/{role}"
            if role not in schema.roles:
                out.append(
                    diag(
                        "FK403",
                        f"action {action.label!r} has no role {role!r}; roles: "
                        f"{sorted(schema.roles)}",
                        pointer=rat,
                        path=path,
                    )
                )
                continue
            node = objects.get(object_id)
            if node is None or node.label not in domain.objects:
                continue
            if node.label not in schema.roles[role]:
                out.append(
                    diag(
                        "FK403",
                        f"role {role!r} of {action.label!r} binds {node.name}, expected one of "
                        f"{schema.roles[role]}",
                        pointer=rat,
                        path=path,
                    )
                )
                continue
            pre = _state(node)
            emap = effect_map(schema, role, node.label)
            if object_id not in made:
                if pre not in domain.objects[node.label].initial:
                    out.append(
                        diag(
                            "FK408",
                            f"{node.name} starts {pre!r}; domain {domain.name!r} allows "
                            f"{domain.objects[node.label].initial}",
                            pointer=rat,
                            path=path,
                        )
                    )
            if emap is None:
                allowed = schema.requires.get(role)
                if allowed is not None and pre not in allowed:
                    out.append(
                        diag(
                            "FK404",
                            f"{action.label!r} needs {role} {node.name} in {allowed}, found "
                            f"{pre!r}",
                            pointer=rat,
                            path=path,
                        )
                    )
                continue
            if pre not in emap:
                applicable = [k for k in emap if k in state_labels(domain, node.label)]
                out.append(
                    diag(
                        "FK404",
                        f"{action.label!r} needs {role} {node.name} in {applicable}, found {pre!r}",
                        pointer=rat,
                        path=path,
                    )
                )
                continue
            want = emap[pre]
            if want == pre:
                continue
            post = [o for o in outputs if o.label == node.label and o.instance == node.instance]
            if not post:
                out.append(
                    diag(
                        "FK407",
                        f"{action.label!r} should turn {node.name} {pre!r} into {want!r}; "
                        f"no output of {node.name} found",
                        pointer=f"{at}/outputs",
                        path=path,
                    )
                )
            elif _state(post[0]) != want:
                out.append(
                    diag(
                        "FK407",
                        f"{action.label!r} should turn {node.name} {pre!r} into {want!r}, found "
                        f"{_state(post[0])!r}",
                        pointer=f"{at}/outputs",
                        path=path,
                    )
                )
    out += goal_diagnostics(plan, domain, path)
    return out
