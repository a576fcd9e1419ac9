"""A plan as a rerun recording: the directed graph, and one text line per unit in plan order
(``rerun plan.rrd`` shows it)."""

from __future__ import annotations

from pathlib import Path

from ..graph.identity import object_name
from ..schema.plan import Plan
from .rerun_common import recording_stream

OBJECT_COLOUR, GOAL_COLOUR, ACTION_COLOUR = [90, 170, 90], [230, 180, 40], [200, 70, 70]


def object_text(node) -> str:
    return ("! " if node.goal else "") + object_name(node)


def action_text(action) -> str:
    text = action.label
    if action.span is not None:
        text += f" [{action.span.start}-{action.span.end}]"
    return text


def log_plan(rec, plan: Plan, entity: str = "plan") -> None:
    """Log ``plan``'s graph (static) to the recording stream ``rec``."""
    import rerun as rr

    ids, labels, colours = [], [], []
    for node in plan.objects:
        ids.append(node.id)
        labels.append(object_text(node))
        colours.append(GOAL_COLOUR if node.goal else OBJECT_COLOUR)
    for action in plan.actions:
        ids.append(action.id)
        labels.append(action_text(action))
        colours.append(ACTION_COLOUR)
    edges = [(r.object, u.action) for u in plan.units for r in u.inputs]
    edges += [(u.action, r.object) for u in plan.units for r in u.outputs]
    rec.log(entity, rr.GraphNodes(node_ids=ids, labels=labels, colors=colours), static=True)
    rec.log(entity, rr.GraphEdges(edges=edges, graph_type="directed"), static=True)


def unit_text(plan: Plan, unit) -> str:
    names = {n.id: object_name(n) for n in plan.objects}
    actions = {a.id: a for a in plan.actions}
    action = actions.get(unit.action)
    return (
        f"{unit.id}: {action.label if action else unit.action}: "
        + ", ".join(names.get(r.object, r.object) for r in unit.inputs)
        + " -> "
        + ", ".join(names.get(r.object, r.object) for r in unit.outputs)
    )


def write_plan_rrd(plan: Plan, path: Path) -> None:
    """The recording of one plan, written to ``path``."""
    import rerun as rr

    rec = recording_stream("foonkit_plan", plan.metadata.name or "plan", path)
    log_plan(rec, plan)
    for step, unit in enumerate(plan.units):
        rec.set_time("step", sequence=step)
        rec.log("units", rr.TextLog(unit_text(plan, unit)))
    rec.flush()
