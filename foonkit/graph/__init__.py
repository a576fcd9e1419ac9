"""The plan-graph engine: PlanGraph over networkx, order, identity, merge, retrieval, export."""

from .identity import LEVELS, object_key, plan_unit_keys
from .merge import dedupe_plan, merge_plans
from .order import unit_cycles, unit_order
from .plan_graph import PlanGraph
from .retrieve import retrieve_task_tree

__all__ = [
    "LEVELS",
    "PlanGraph",
    "dedupe_plan",
    "merge_plans",
    "object_key",
    "plan_unit_keys",
    "retrieve_task_tree",
    "unit_cycles",
    "unit_order",
]
