"""Execution order of functional units."""

from __future__ import annotations

import networkx as nx

from ..errors import ValidationFailed
from ..schema import Plan
from .plan_graph import PlanGraph


def unit_cycles(plan: Plan, limit: int = 1) -> list[list[str]]:
    """Up to ``limit`` cycles of units (each a list of unit ids); empty when acyclic."""
    deps = PlanGraph(plan).unit_dependency_graph()
    cycles = []
    if nx.is_directed_acyclic_graph(deps):
        return cycles
    for cycle in nx.simple_cycles(deps):
        cycles.append(cycle)
        if len(cycles) >= limit:
            break
    return cycles


def unit_order(plan: Plan, strict: bool = True) -> list[str]:
    """Unit ids in an execution order: every unit after the units whose outputs it uses.

    Ties keep the plan's own order (lexicographic topological sort on the unit position), so
    the result is deterministic. With ``strict`` a cycle raises ``ValidationFailed``; without,
    units on cycles are appended in plan order (a network may have cycles).
    """
    deps = PlanGraph(plan).unit_dependency_graph()
    position = {unit.id: i for i, unit in enumerate(plan.units)}
    try:
        return list(nx.lexicographical_topological_sort(deps, key=position.__getitem__))
    except nx.NetworkXUnfeasible:
        if strict:
            cycle = next(iter(nx.simple_cycles(deps)))
            raise ValidationFailed(
                "the plan has a cycle of units, so it has no execution order: "
                + " -> ".join(cycle + cycle[:1])
            ) from None
    # Condense strongly connected components, order them, expand in plan order.
    condensed = nx.condensation(deps)
    members = condensed.graph["mapping"]
    component_units: dict[int, list[str]] = {}
    for unit_id, comp in members.items():
        component_units.setdefault(comp, []).append(unit_id)
    first = {c: min(position[u] for u in us) for c, us in component_units.items()}
    order = []
    for comp in nx.lexicographical_topological_sort(condensed, key=first.__getitem__):
        order.extend(sorted(component_units[comp], key=position.__getitem__))
    return order
