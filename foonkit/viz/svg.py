"""A plan as an SVG picture, from foonkit's own layered layout (``foonkit.viz.layout``).

Objects are rounded boxes (green; goals yellow), actions are red boxes; an edge is bold when
its object moves in the unit. Units can be highlighted (the one an executor is running). Every
node carries an ``id`` and a ``<title>`` (its full text), which browsers show on hover and the
HTML page uses for its details panel. Output is deterministic.
"""

from __future__ import annotations

from xml.sax.saxutils import escape

from ..schema.plan import Plan
from .layout import LINE_H, PAD_X, PAD_Y, Layout, layered_layout

OBJECT_FILL, GOAL_FILL, ACTION_FILL = "#d9f2d9", "#ffe599", "#f4cccc"
HIGHLIGHT = "#1f6fd1"


def _attr(text: str) -> str:
    return escape(text, {'"': "&quot;"})


def plan_svg(plan: Plan, highlight: set[str] | None = None, layout: Layout | None = None) -> str:
    """SVG text of ``plan``; ``highlight``: unit ids drawn in the highlight colour."""
    layout = layout or layered_layout(plan)
    highlight = highlight or set()
    lit = {n for unit in highlight for n in layout.units.get(unit, ())}
    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{layout.width:.0f}" '
        f'height="{layout.height:.0f}" viewBox="0 0 {layout.width:.0f} {layout.height:.0f}" '
        'font-family="DejaVu Sans Mono, Menlo, Consolas, monospace" font-size="12">',
        f"<title>{escape(plan.metadata.name or 'plan')}</title>",
        '<defs><marker id="arrow" viewBox="0 0 10 10" refX="10" refY="5" '
        'markerWidth="7" markerHeight="7" orient="auto-start-reverse">'
        '<path d="M 0 0 L 10 5 L 0 10 z" fill="#555"/></marker></defs>',
        '<g class="edges" fill="none" stroke="#555">',
    ]
    boxes = layout.boxes
    for a, b, moving in layout.edges:
        src, dst = boxes[a], boxes[b]
        if dst.x >= src.right:
            x1, x2 = src.right, dst.x
        else:  # an edge closing a cycle runs right to left
            x1, x2 = src.x, dst.right
        y1, y2 = src.middle, dst.middle
        bend = max(30.0, abs(x2 - x1) / 2)
        sign = 1 if x2 >= x1 else -1
        width = "2.2" if moving else "1"
        colour = f' stroke="{HIGHLIGHT}"' if a in lit and b in lit else ""
        out.append(
            f'<path d="M {x1:.1f} {y1:.1f} C {x1 + sign * bend:.1f} {y1:.1f} '
            f'{x2 - sign * bend:.1f} {y2:.1f} {x2:.1f} {y2:.1f}" stroke-width="{width}"{colour} '
            'marker-end="url(#arrow)"/>'
        )
    out.append("</g>")
    out.append('<g class="nodes">')
    for box in boxes.values():
        if box.kind == "action":
            fill, rx, css = ACTION_FILL, 2, "action"
        else:
            fill, rx, css = (GOAL_FILL if box.goal else OBJECT_FILL), 9, "object"
        stroke = HIGHLIGHT if box.id in lit else "#666"
        sw = 3 if box.id in lit else 1
        unit = f' data-unit="{_attr(box.unit)}"' if box.unit else ""
        out.append(f'<g id="{_attr(box.id)}" class="node {css}"{unit}>')
        out.append(f"<title>{escape(' '.join(box.lines))}</title>")
        out.append(
            f'<rect x="{box.x:.1f}" y="{box.y:.1f}" width="{box.w:.1f}" height="{box.h:.1f}" '
            f'rx="{rx}" fill="{fill}" stroke="{stroke}" stroke-width="{sw}"/>'
        )
        for k, line in enumerate(box.lines):
            y = box.y + PAD_Y + (k + 0.78) * LINE_H
            weight = ' font-weight="bold"' if k == 0 else ""
            out.append(f'<text x="{box.x + PAD_X:.1f}" y="{y:.1f}"{weight}>{escape(line)}</text>')
        out.append("</g>")
    out.append("</g></svg>")
    return "\n".join(out) + "\n"
