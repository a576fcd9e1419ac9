"""A layered drawing of a plan graph, computed by foonkit (no Graphviz needed).

The plan is drawn left to right like FOON's own pictures: inputs -> action -> outputs. The
steps are the classic ones of a Sugiyama layout, kept simple:

1. cycles (a network may have them) are broken by turning the edges that close a cycle in a
   depth-first search around;
2. each node's layer is its longest path from a source, so every edge points rightwards;
3. nodes are ordered within their layers by the barycentre of their neighbours, sweeping left
   to right and back a few times, which removes most crossings;
4. columns are as wide as their widest node, and nodes are stacked with a fixed gap.

An object a unit holds (an input and an output, like the table top under a leg being
screwed in) is drawn with its input edge only.

Linear in the size of the graph per sweep; deterministic for a given plan.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..graph.identity import object_name
from ..schema.plan import Plan

#: character width and line height of the drawing's font, in pixels (a monospace estimate)
CHAR_W, LINE_H = 7.0, 15.0
PAD_X, PAD_Y = 10.0, 6.0
COLUMN_GAP, ROW_GAP = 60.0, 14.0
MAX_LINE = 34  #: characters per text line before a node's text wraps
SWEEPS = 4


@dataclass
class Box:
    """One node of the drawing: where it is and what it says."""

    id: str
    kind: str  #: "object" or "action"
    lines: list[str]
    x: float = 0.0  #: left edge
    y: float = 0.0  #: top edge
    w: float = 0.0
    h: float = 0.0
    layer: int = 0
    goal: bool = False
    unit: str | None = None  #: for actions: the unit they belong to

    @property
    def right(self) -> float:
        return self.x + self.w

    @property
    def middle(self) -> float:
        return self.y + self.h / 2


@dataclass
class Layout:
    boxes: dict[str, Box]
    edges: list[tuple[str, str, bool]]  #: (from, to, moving) in the plan's direction
    width: float
    height: float
    units: dict[str, list[str]] = field(default_factory=dict)  #: unit -> its node ids


def _wrap(text: str, limit: int = MAX_LINE) -> list[str]:
    words, lines, line = text.split(" "), [], ""
    for word in words:
        if line and len(line) + 1 + len(word) > limit:
            lines.append(line)
            line = word
        else:
            line = f"{line} {word}" if line else word
    return [*lines, line] if line else lines or [""]


def _texts(plan: Plan) -> dict[str, tuple[str, list[str], bool]]:
    """Node id -> (kind, text lines, goal)."""
    out = {}
    for node in plan.objects:
        name = object_name(node)
        head, _, states = name.partition(" (")
        lines = _wrap(("! " if node.goal else "") + head)
        if states:
            lines += _wrap("(" + states)
        out[node.id] = ("object", lines, node.goal)
    for action in plan.actions:
        lines = [action.label]
        if action.span is not None:
            lines.append(f"frames {action.span.start}-{action.span.end}")
        out[action.id] = ("action", lines, False)
    return out


def layered_layout(plan: Plan) -> Layout:
    """Positions for every object and action node of ``plan`` (see the module docstring)."""
    texts = _texts(plan)
    order = [n.id for n in plan.objects] + [a.id for a in plan.actions]
    edges: list[tuple[str, str, bool]] = []
    units: dict[str, list[str]] = {}
    unit_of_action: dict[str, str] = {}
    for unit in plan.units:
        if unit.action not in texts:
            continue
        unit_of_action[unit.action] = unit.id
        members = [unit.action]
        for ref in unit.inputs:
            if ref.object in texts:
                edges.append((ref.object, unit.action, ref.moving))
                members.append(ref.object)
        held = {r.object for r in unit.inputs}
        for ref in unit.outputs:
            if ref.object in texts and ref.object not in held:  # a held object: drawn once
                edges.append((unit.action, ref.object, ref.moving))
                members.append(ref.object)
        units[unit.id] = members
    succ: dict[str, list[str]] = {n: [] for n in order}
    for a, b, _ in edges:
        if a != b:
            succ[a].append(b)
    if plan.kind == "plan":
        layer = _layers_in_order(plan, order)
        forward = {n: [m for m in succ[n] if layer[m] > layer[n]] for n in order}
    else:
        forward = _acyclic(order, succ)
        layer = _layers(order, forward)
    columns = _order_layers(order, layer, forward)
    boxes = {}
    for node_id in order:
        kind, lines, goal = texts[node_id]
        w = max(len(line) for line in lines) * CHAR_W + 2 * PAD_X
        h = len(lines) * LINE_H + 2 * PAD_Y
        box = Box(node_id, kind, lines, w=w, h=h, layer=layer[node_id], goal=goal)
        box.unit = unit_of_action.get(node_id)
        boxes[node_id] = box
    x, height = 20.0, 0.0
    for column in columns:
        width = max((boxes[n].w for n in column), default=0.0)
        y = 20.0
        for node_id in column:
            box = boxes[node_id]
            box.x, box.y = x + (width - box.w) / 2, y
            y += box.h + ROW_GAP
        height = max(height, y)
        x += width + COLUMN_GAP
    return Layout(boxes, edges, width=x - COLUMN_GAP + 20.0, height=height + 6.0, units=units)


def _layers_in_order(plan: Plan, order: list[str]) -> dict[str, int]:
    """Columns for a plan, following its execution order: a unit comes after whatever last
    made or held each of its inputs (a table top held under every leg that is screwed in
    orders those units one after another), and what it makes comes right after it."""
    layer = dict.fromkeys(order, 0)
    ready_after: dict[str, int] = {}  # object -> the column its next user must come after
    for unit in plan.units:
        if unit.action not in layer:
            continue
        inputs = [r.object for r in unit.inputs if r.object in layer]
        column = 1 + max((ready_after.get(o, layer[o]) for o in inputs), default=0)
        layer[unit.action] = column
        held = set(inputs)
        for ref in unit.outputs:
            if ref.object not in layer:
                continue
            if ref.object in held:
                ready_after[ref.object] = column
            else:
                layer[ref.object] = max(layer[ref.object], column + 1)
                ready_after[ref.object] = column + 1
    return layer


def _acyclic(order: list[str], succ: dict[str, list[str]]) -> dict[str, list[str]]:
    """The successor lists with every edge that closes a cycle (a back edge of an iterative
    depth-first search in node order) turned around."""
    state = dict.fromkeys(order, 0)  # 0 new, 1 on the stack, 2 done
    forward: dict[str, list[str]] = {n: [] for n in order}
    for root in order:
        if state[root]:
            continue
        state[root] = 1
        stack = [(root, iter(succ[root]))]
        while stack:
            node, children = stack[-1]
            child = next(children, None)
            if child is None:
                state[node] = 2
                stack.pop()
            elif state[child] == 1:
                forward[child].append(node)  # a back edge: drawn right to left
            else:
                forward[node].append(child)
                if state[child] == 0:
                    state[child] = 1
                    stack.append((child, iter(succ[child])))
    return forward


def _layers(order: list[str], forward: dict[str, list[str]]) -> dict[str, int]:
    """Longest path from a source, by a topological sweep (Kahn)."""
    indegree = dict.fromkeys(order, 0)
    for node in order:
        for child in forward[node]:
            indegree[child] += 1
    layer = dict.fromkeys(order, 0)
    ready = [n for n in order if indegree[n] == 0]
    while ready:
        node = ready.pop()
        for child in forward[node]:
            layer[child] = max(layer[child], layer[node] + 1)
            indegree[child] -= 1
            if indegree[child] == 0:
                ready.append(child)
    return layer


def _order_layers(
    order: list[str], layer: dict[str, int], forward: dict[str, list[str]]
) -> list[list[str]]:
    """Node ids per layer, ordered by barycentre sweeps (first appearance to start)."""
    columns: list[list[str]] = [[] for _ in range(max(layer.values(), default=-1) + 1)]
    for node in order:
        columns[layer[node]].append(node)
    back: dict[str, list[str]] = {n: [] for n in order}
    for node in order:
        for child in forward[node]:
            back[child].append(node)
    for _ in range(SWEEPS):
        for i in range(1, len(columns)):  # left to right: by the predecessors' positions
            _sort_by_barycentre(columns[i], columns[i - 1], back)
        for i in range(len(columns) - 2, -1, -1):  # right to left: by the successors'
            _sort_by_barycentre(columns[i], columns[i + 1], forward)
    return columns


def _sort_by_barycentre(
    column: list[str], beside: list[str], neighbours: dict[str, list[str]]
) -> None:
    """Sort ``column`` in place by the mean position of each node's neighbours in the column
    ``beside`` (a node without any keeps its place)."""
    position = {n: k for k, n in enumerate(beside)}
    here = {n: k for k, n in enumerate(column)}

    def centre(node: str) -> float:
        ks = [position[m] for m in neighbours[node] if m in position]
        return sum(ks) / len(ks) if ks else here[node]

    column.sort(key=lambda n: (centre(n), here[n]))
