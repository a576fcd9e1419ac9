"""Plan text formats: Graphviz DOT, Mermaid flowcharts and GraphML (pictures and rerun
recordings are ``foonkit.viz``).

Object nodes are drawn as ellipses, action nodes as boxes (FOON's own drawing style), so a
plan reads left to right: inputs -> action -> outputs. Output is deterministic.
"""

from __future__ import annotations

import io

import networkx as nx

from ..schema import Plan
from .identity import object_name, states_text


def _object_text(node) -> str:
    text = object_name(node)
    return ("! " if node.goal else "") + text


def _action_text(action) -> str:
    text = action.label
    if action.span is not None:
        text += f" [{action.span.start}-{action.span.end}]"
    return text


def to_dot(plan: Plan) -> str:
    """Graphviz DOT text of the plan (``dot -Tsvg plan.dot``)."""

    def q(text: str) -> str:
        return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'

    name = plan.metadata.name or "plan"
    lines = [f"digraph {q(name)} {{", "  rankdir=LR;", '  node [fontname="Helvetica"];']
    for node in plan.objects:
        colour = "#d9f2d9" if not node.goal else "#ffe599"
        lines.append(
            f"  {q(node.id)} [label={q(_object_text(node))}, shape=ellipse, style=filled, "
            f'fillcolor="{colour}"];'
        )
    for action in plan.actions:
        lines.append(
            f"  {q(action.id)} [label={q(_action_text(action))}, shape=box, style=filled, "
            'fillcolor="#f4cccc"];'
        )
    for unit in plan.units:
        for ref in unit.inputs:
            style = ", style=bold" if ref.moving else ""
            lines.append(f"  {q(ref.object)} -> {q(unit.action)} [label={q(unit.id)}{style}];")
        for ref in unit.outputs:
            style = ", style=bold" if ref.moving else ""
            lines.append(f"  {q(unit.action)} -> {q(ref.object)} [label={q(unit.id)}{style}];")
    lines.append("}")
    return "\n".join(lines) + "\n"


def to_mermaid(plan: Plan) -> str:
    """Mermaid flowchart text (renders on GitHub and in most Markdown viewers)."""

    def q(text: str) -> str:
        return '"' + text.replace('"', "#quot;") + '"'

    # Mermaid ids allow few characters: number the nodes (o1 -> n0, ...) so no two collide
    numbered = {
        node_id: f"n{i}"
        for i, node_id in enumerate([n.id for n in plan.objects] + [a.id for a in plan.actions])
    }

    def mid(node_id: str) -> str:
        return numbered.get(node_id) or f"n_missing_{len(numbered)}"

    lines = ["flowchart LR"]
    for node in plan.objects:
        lines.append(f"  {mid(node.id)}([{q(_object_text(node))}])")
    for action in plan.actions:
        lines.append(f"  {mid(action.id)}[{q(_action_text(action))}]")
    for unit in plan.units:
        for ref in unit.inputs:
            arrow = "==>" if ref.moving else "-->"
            lines.append(f"  {mid(ref.object)} {arrow} {mid(unit.action)}")
        for ref in unit.outputs:
            arrow = "==>" if ref.moving else "-->"
            lines.append(f"  {mid(unit.action)} {arrow} {mid(ref.object)}")
    lines.append("  classDef action fill:#f4cccc,stroke:#990000")
    lines.append("  classDef object fill:#d9f2d9,stroke:#38761d")
    if plan.actions:
        lines.append("  class " + ",".join(mid(a.id) for a in plan.actions) + " action")
    if plan.objects:
        lines.append("  class " + ",".join(mid(n.id) for n in plan.objects) + " object")
    return "\n".join(lines) + "\n"


def to_graphml(plan: Plan) -> str:
    """GraphML text (for Gephi, yEd, Cytoscape) with kind, label and states as attributes."""

    def clean(text: str) -> str:  # XML 1.0 forbids most control characters
        return "".join(c if c in "\t\n\r" or ord(c) >= 0x20 else f"\\x{ord(c):02x}" for c in text)

    graph = nx.DiGraph(name=clean(plan.metadata.name or "plan"))
    for node in plan.objects:
        graph.add_node(
            node.id,
            kind="object",
            label=clean(node.name),
            states=clean(states_text(node)),
            goal=node.goal,
        )
    for action in plan.actions:
        graph.add_node(action.id, kind="action", label=clean(action.label))
    for unit in plan.units:
        for ref in unit.inputs:
            graph.add_edge(ref.object, unit.action, unit=unit.id, moving=ref.moving)
        for ref in unit.outputs:
            graph.add_edge(unit.action, ref.object, unit=unit.id, moving=ref.moving)
    buffer = io.BytesIO()
    nx.write_graphml(graph, buffer, encoding="utf-8", prettyprint=True)
    return buffer.getvalue().decode("utf-8")
