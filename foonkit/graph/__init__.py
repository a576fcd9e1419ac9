"""The plan-graph engine: PlanGraph over networkx (``plan_graph``), order, identity levels,
merge, task-tree retrieval, diff and export; import what you use from its modules."""
