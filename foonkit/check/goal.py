"""A domain's goal (the assembled furniture) and whether a plan reaches it.

A domain declares, per object class, the states its instances end in when the furniture is
assembled (``goal: {leg: {states: [inserted, attached]}, table_top: {states: [upright]}}``);
``count`` asks only that many instances to get there (three pins of which the video uses any
one). A plan's *final state* follows each instance through the plan's units: the state of its
last node, or its default initial state when the plan never touches it. The plan reaches the
goal when, for every goal class, enough instances end in an accepted state.

``goal_diagnostics`` is the plan check (FK417, a warning: the plan is valid but stops short);
``goal_reference_diagnostics`` checks the goal declaration of a domain file (FK409);
``goal_shortfall`` counts the missing instances of any per-class state multiset (the decoder's
goal prior uses it on its own domain states).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..diagnostics import Diagnostic, diag
from ..schema.domain import Domain
from ..schema.plan import Plan


@dataclass(frozen=True)
class Shortfall:
    """One goal class the final state falls short in."""

    cls: str
    have: int  #: instances in an accepted state
    need: int  #: instances the goal asks for
    accepted: tuple[str, ...]
    final: tuple[str, ...]  #: every instance's final state, instance order

    def describe(self) -> str:
        """``3 of 4 leg 'inserted' or 'attached' (leg#4 is 'in hand')``."""
        states = " or ".join(repr(s) for s in self.accepted)
        multi = len(self.final) > 1
        off = [
            f"{self.cls}#{k} is {s!r}" if multi else f"{self.cls} is {s!r}"
            for k, s in enumerate(self.final, start=1)
            if s not in self.accepted
        ]
        return f"{self.have} of {self.need} {self.cls} {states} ({', '.join(off)})"


def goal_shortfall(domain: Domain, final: dict[str, list[str]]) -> list[Shortfall]:
    """The goal classes that ``final`` (class -> each instance's state) falls short in."""
    out = []
    for cls, want in domain.goal.items():
        states = list(final.get(cls, []))
        decl = domain.objects.get(cls)
        if decl is not None and len(states) < decl.count:
            states += [decl.initial[0]] * (decl.count - len(states))
        if want.count is not None:
            need = want.count
        else:
            need = decl.count if decl is not None else len(states)
        have = sum(s in want.states for s in states)
        if have < need:
            out.append(Shortfall(cls, have, need, tuple(want.states), tuple(states)))
    return out


def missing_instances(domain: Domain, final: dict[str, list[str]]) -> int:
    """How many instances are short of the goal (0: the goal is reached)."""
    return sum(s.need - s.have for s in goal_shortfall(domain, final))


def plan_final_states(plan: Plan, domain: Domain) -> dict[str, list[str]]:
    """Each instance's final state (class -> states by instance number), following the units.

    An instance's final node is its node that no unit replaces by another node of the same
    instance; a plan that branches keeps the last such node in file order. Instances the plan
    never names are in the class's default initial state.
    """
    objects = {o.id: o for o in plan.objects}
    replaced: set[str] = set()
    for unit in plan.units:
        outs = [objects[r.object] for r in unit.outputs if r.object in objects]
        for ref in unit.inputs:
            node = objects.get(ref.object)
            if node is None:
                continue
            if any(
                o.id != node.id and (o.label, o.instance) == (node.label, node.instance)
                for o in outs
            ):
                replaced.add(node.id)
    last: dict[tuple[str, int], str] = {}
    for node in plan.objects:
        if node.id in replaced or not node.states:
            continue
        last[(node.label, node.instance or 1)] = node.states[0].label
    final: dict[str, list[str]] = {}
    for cls, decl in domain.objects.items():
        n = max([decl.count] + [k for (c, k) in last if c == cls])
        final[cls] = [last.get((cls, k), decl.initial[0]) for k in range(1, n + 1)]
    return final


def reaches_goal(plan: Plan, domain: Domain) -> bool | None:
    """True when the plan ends in the domain's goal; None when the domain declares none."""
    if not domain.goal:
        return None
    return not goal_shortfall(domain, plan_final_states(plan, domain))


def goal_diagnostics(plan: Plan, domain: Domain, path: str = "") -> list[Diagnostic]:
    """FK417 (warning) when the plan's final state is not the domain's goal."""
    if not domain.goal:
        return []
    short = goal_shortfall(domain, plan_final_states(plan, domain))
    if not short:
        return []
    what = "; ".join(s.describe() for s in short)
    return [
        diag(
            "FK417",
            f"the plan does not reach the goal of domain {domain.name!r}: {what}",
            path=path,
        )
    ]


def goal_reference_diagnostics(domain: Domain, path: str = "") -> list[Diagnostic]:
    """FK409 for a goal naming an undeclared class or state, or more instances than exist."""
    out = []
    for cls, want in domain.goal.items():
        at = f"/goal/{cls}"
        decl = domain.objects.get(cls)
        if decl is None:
            out.append(
                diag(
                    "FK409",
                    f"goal class {cls!r} is not declared; classes: {sorted(domain.objects)}",
                    pointer=at,
                    path=path,
                )
            )
            continue
        labels = [s.label for s in decl.states]
        for i, state in enumerate(want.states):
            if state not in labels:
                out.append(
                    diag(
                        "FK409",
                        f"goal state {state!r} is not a state of {cls!r}; states: {labels}",
                        pointer=f"{at}/states/{i}",
                        path=path,
                    )
                )
        if want.count is not None and want.count > decl.count:
            out.append(
                diag(
                    "FK409",
                    f"goal asks for {want.count} {cls} but the domain has {decl.count}",
                    pointer=f"{at}/count",
                    path=path,
                )
            )
    return out
