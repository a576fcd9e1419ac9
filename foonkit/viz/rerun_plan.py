"""A plan as a rerun recording: the directed graph, and one text line per unit in plan order
(``rerun plan.rrd`` shows it). While a motion record plays (``foonkit.viz.rerun_motion``), the
action node of the unit being executed is blue and marked ``>>``, done ones grey, a failed one
in its status colour."""

from __future__ import annotations

from pathlib import Path

from ..graph.identity import object_name
from ..schema.plan import Plan
from .rerun_common import recording_stream

OBJECT_COLOUR, GOAL_COLOUR, ACTION_COLOUR = [90, 170, 90], [230, 180, 40], [200, 70, 70]
#: Action node colours while a plan is executed, by unit status; other statuses keep theirs.
PROGRESS_COLOURS = {
    "running": [40, 110, 255],
    "success": [150, 150, 150],
    "skipped": [200, 200, 200],
    "failure": [230, 20, 20],
    "unsupported": [240, 150, 20],
}
RUNNING_MARK = ">> "


def object_text(node) -> str:
    return ("! " if node.goal else "") + object_name(node)


def action_text(action) -> str:
    text = action.label
    if action.span is not None:
        text += f" [{action.span.start}-{action.span.end}]"
    return text


def log_plan(rec, plan: Plan, entity: str = "plan", timeline: str | None = None) -> None:
    """Log ``plan``'s graph (static) to the recording stream ``rec``. With ``timeline``, the
    node labels and colours are logged at time 0 of that timeline (seconds) instead of
    statically, so that :func:`log_plan_progress` can change them as units run."""
    import rerun as rr

    ids = [n.id for n in plan.objects] + [a.id for a in plan.actions]
    edges = [(r.object, u.action) for u in plan.units for r in u.inputs]
    edges += [(u.action, r.object) for u in plan.units for r in u.outputs]
    labels, colours = plan_styles(plan, {})
    if timeline is None:
        rec.log(entity, rr.GraphNodes(node_ids=ids, labels=labels, colors=colours), static=True)
    else:
        rec.log(entity, rr.GraphNodes(node_ids=ids), static=True)
        rec.set_time(timeline, duration=0.0)
        rec.log(entity, rr.GraphNodes.from_fields(labels=labels, colors=colours))
    rec.log(entity, rr.GraphEdges(edges=edges, graph_type="directed"), static=True)


def plan_styles(plan: Plan, status: dict[str, str]) -> tuple[list[str], list]:
    """Node labels and colours in :func:`log_plan`'s node order, the action node of each unit
    in ``status`` (unit id -> status) drawn as :data:`PROGRESS_COLOURS` says."""
    by_action = {u.action: status[u.id] for u in plan.units if u.id in status}
    labels = [object_text(n) for n in plan.objects]
    colours = [GOAL_COLOUR if n.goal else OBJECT_COLOUR for n in plan.objects]
    for action in plan.actions:
        state = by_action.get(action.id)
        labels.append((RUNNING_MARK if state == "running" else "") + action_text(action))
        colours.append(PROGRESS_COLOURS.get(state, ACTION_COLOUR))
    return labels, colours


def log_plan_progress(rec, plan: Plan, status: dict[str, str], entity: str = "plan") -> None:
    """Log the node labels and colours for ``status`` (unit id -> status) at the stream's
    current time; the plan must have been logged with ``log_plan(..., timeline=...)``."""
    import rerun as rr

    labels, colours = plan_styles(plan, status)
    rec.log(entity, rr.GraphNodes.from_fields(labels=labels, colors=colours))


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
