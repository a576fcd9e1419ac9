"""PlanGraph: a plan as a networkx DiGraph, and back.

Nodes are object node ids (``kind="object"``) and action node ids (``kind="action"``);
edges run object -> action (an input) and action -> object (an output). Each action node
belongs to exactly one functional unit, so the unit is found from its action.
"""

from __future__ import annotations

import networkx as nx

from ..schema import Plan


class PlanGraph:
    """A plan viewed as a bipartite directed graph. The Plan stays the source of data."""

    def __init__(self, plan: Plan) -> None:
        self.plan = plan
        self.objects = {node.id: node for node in plan.objects}
        self.actions = {node.id: node for node in plan.actions}
        self.units = {unit.id: unit for unit in plan.units}
        self.unit_of_action = {unit.action: unit for unit in plan.units}
        graph = nx.DiGraph()
        for node in plan.objects:
            graph.add_node(node.id, kind="object", label=node.label)
        for node in plan.actions:
            graph.add_node(node.id, kind="action", label=node.label)
        for unit in plan.units:
            for ref in unit.inputs:
                graph.add_edge(ref.object, unit.action, moving=ref.moving)
            for ref in unit.outputs:
                graph.add_edge(unit.action, ref.object, moving=ref.moving)
        self.graph = graph

    @classmethod
    def from_plan(cls, plan: Plan) -> PlanGraph:
        return cls(plan)

    def to_plan(self) -> Plan:
        """The plan this graph was built from (with any units removed from the graph left out)."""
        kept = [u for u in self.plan.units if self.graph.has_node(u.action)]
        return self.plan.model_copy(update={"units": kept})

    def producers(self, object_id: str) -> list[str]:
        """Units that output ``object_id`` (in plan order)."""
        return [
            self.unit_of_action[a].id
            for a in self.graph.predecessors(object_id)
            if a in self.unit_of_action
        ]

    def consumers(self, object_id: str) -> list[str]:
        """Units that take ``object_id`` as an input."""
        return [
            self.unit_of_action[a].id
            for a in self.graph.successors(object_id)
            if a in self.unit_of_action
        ]

    def unit_dependency_graph(self) -> nx.DiGraph:
        """Units as nodes; an edge A -> B when A outputs an object that B takes as input.

        An object that is both an input and an output of the same unit (a tool or a base that
        the action does not change) is not a dependency of that unit on itself.
        """
        deps = nx.DiGraph()
        deps.add_nodes_from(u.id for u in self.plan.units)
        produced_by: dict[str, list[str]] = {}
        for unit in self.plan.units:
            ins = {r.object for r in unit.inputs}
            for ref in unit.outputs:
                if ref.object not in ins:
                    produced_by.setdefault(ref.object, []).append(unit.id)
        for unit in self.plan.units:
            for ref in unit.inputs:
                for producer in produced_by.get(ref.object, ()):
                    if producer != unit.id:
                        deps.add_edge(producer, unit.id, object=ref.object)
        return deps
