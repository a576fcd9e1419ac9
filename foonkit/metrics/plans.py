"""Comparing a built plan with a reference plan.

* unit precision / recall / F1: units are matched one to one by their key -- the action
  label and, for every role, the bound object's class and instance (``pick_up(part=leg#2)``);
  the matching is the multiset intersection of the two plans' keys;
* segmental edit score: 1 - Levenshtein distance / max length over the two sequences of unit
  labels (action and the part's class, ordered by frame span), as in action segmentation;
* normalised graph edit distance: networkx GED between the two plan graphs (nodes labelled by
  kind, label, instance and state; unit costs), divided by the sum of both graphs' node and
  edge counts, so 0 = identical and 1 = nothing in common. Exact GED is exponential: plans
  with more than ``ged_max_nodes`` nodes get ``None``, and a ``ged_timeout`` bounds each call
  (the best bound found so far is used);
* goal: whether a plan ends in its domain's goal (the assembled furniture; see
  ``foonkit.check.goal``), and what it is short of when not.
"""

from __future__ import annotations

from collections import Counter

import networkx as nx
import numpy as np

from ..check.goal import goal_shortfall, plan_final_states
from ..schema.domain import Domain
from ..schema.plan import Plan


def unit_keys(plan: Plan) -> list[tuple]:
    objects = {o.id: o for o in plan.objects}
    actions = {a.id: a for a in plan.actions}
    keys = []
    for unit in plan.units:
        action = actions.get(unit.action)
        if action is None:
            continue
        roles = tuple(
            sorted(
                (
                    role,
                    objects[oid].label if oid in objects else "?",
                    objects[oid].instance if oid in objects else None,
                )
                for role, oid in action.roles.items()
            )
        )
        keys.append((action.label, roles))
    return keys


def unit_sequence(plan: Plan) -> list[str]:
    """Unit labels ``action(part class)`` in frame order (unit order without spans)."""
    objects = {o.id: o for o in plan.objects}
    rows = []
    for i, action in enumerate(plan.actions):
        part = action.roles.get("part") or next(iter(action.roles.values()), None)
        label = action.label + (f"({objects[part].label})" if part in objects else "")
        start = action.span.start if action.span is not None else i
        rows.append((start, i, label))
    return [label for _, _, label in sorted(rows)]


def unit_prf(ref: Plan, pred: Plan) -> dict:
    a, b = Counter(unit_keys(ref)), Counter(unit_keys(pred))
    tp = sum((a & b).values())
    n_ref, n_pred = sum(a.values()), sum(b.values())
    precision = tp / n_pred if n_pred else (1.0 if not n_ref else 0.0)
    recall = tp / n_ref if n_ref else (1.0 if not n_pred else 0.0)
    f1 = 2 * precision * recall / (precision + recall) if precision + recall else 0.0
    return {
        "unit_precision": precision,
        "unit_recall": recall,
        "unit_f1": f1,
        "units_ref": n_ref,
        "units_pred": n_pred,
        "units_matched": tp,
    }


def levenshtein(a: list, b: list) -> int:
    prev = list(range(len(b) + 1))
    for i, x in enumerate(a, start=1):
        cur = [i] + [0] * len(b)
        for j, y in enumerate(b, start=1):
            cur[j] = min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (x != y))
        prev = cur
    return prev[-1]


def edit_score(a: list, b: list) -> float:
    """1 - normalised Levenshtein distance (1.0 for two empty sequences)."""
    if not a and not b:
        return 1.0
    return 1.0 - levenshtein(a, b) / max(len(a), len(b))


def plan_graph(plan: Plan) -> nx.DiGraph:
    g = nx.DiGraph()
    for o in plan.objects:
        state = o.states[0].label if o.states else ""
        g.add_node(o.id, key=("object", o.label, o.instance, state))
    for a in plan.actions:
        g.add_node(a.id, key=("action", a.label))
    for u in plan.units:
        for ref in u.inputs:
            g.add_edge(ref.object, u.action)
        for ref in u.outputs:
            if ref.object not in {r.object for r in u.inputs}:
                g.add_edge(u.action, ref.object)
    return g


def normalised_ged(
    ref: Plan, pred: Plan, *, max_nodes: int = 30, timeout: float = 2.0
) -> float | None:
    g1, g2 = plan_graph(ref), plan_graph(pred)
    if g1.number_of_nodes() > max_nodes or g2.number_of_nodes() > max_nodes:
        return None
    size = g1.number_of_nodes() + g1.number_of_edges() + g2.number_of_nodes() + g2.number_of_edges()
    if size == 0:
        return 0.0
    d = nx.graph_edit_distance(
        g1, g2, node_match=lambda x, y: x["key"] == y["key"], timeout=timeout
    )
    return None if d is None else float(d) / size


def goal_report(plan: Plan, domain: Domain | None) -> dict:
    """``reaches_goal`` (None without a domain goal) and ``goal_missing`` (what is short)."""
    if domain is None or not domain.goal:
        return {"reaches_goal": None, "goal_missing": []}
    short = goal_shortfall(domain, plan_final_states(plan, domain))
    return {"reaches_goal": not short, "goal_missing": [s.describe() for s in short]}


def compare_plans(
    ref: Plan,
    pred: Plan,
    *,
    ged_max_nodes: int = 30,
    ged_timeout: float = 2.0,
    domain: Domain | None = None,
) -> dict:
    """Unit P/R/F1, edit score, normalised GED, and whether ``pred`` reaches the goal of
    ``domain`` (``goal_report``; None without a domain)."""
    row = unit_prf(ref, pred)
    row["edit_score"] = edit_score(unit_sequence(ref), unit_sequence(pred))
    row["ged"] = normalised_ged(ref, pred, max_nodes=ged_max_nodes, timeout=ged_timeout)
    row.update(goal_report(pred, domain))
    return row


def mean_scores(rows: list[dict]) -> dict:
    """The mean of per-plan ``compare_plans`` rows: unit precision, recall and F1 and edit
    score over all plans; GED over the plans small enough to have one (``ged_plans``)."""
    geds = [r["ged"] for r in rows if r.get("ged") is not None]
    out = {
        key: float(np.mean([r[key] for r in rows])) if rows else 0.0
        for key in ("unit_precision", "unit_recall", "unit_f1", "edit_score")
    }
    out["ged"] = float(np.mean(geds)) if geds else None
    out["ged_plans"] = len(geds)
    goals = [r for r in rows if r.get("reaches_goal") is not None]
    out["reach_goal"] = sum(bool(r["reaches_goal"]) for r in goals)
    out["goal_plans"] = len(goals)
    return out
