"""A plan as a self-contained HTML page: the SVG picture, pan and zoom, details on hover, and a
table of the units. No server, no network: the page carries its script and its data.
"""

from __future__ import annotations

import json
from xml.sax.saxutils import escape

from ..graph.identity import object_name
from ..schema.plan import Plan
from .layout import layered_layout
from .svg import plan_svg

STYLE = """
body { font-family: system-ui, sans-serif; margin: 0; color: #222; }
header { padding: 10px 16px; background: #f3f3f3; border-bottom: 1px solid #ddd; }
header h1 { font-size: 18px; margin: 0 0 4px 0; }
#frame { display: flex; height: 72vh; }
#view { flex: 1; overflow: hidden; cursor: grab; background: #fff; }
#view svg { width: 100%; height: 100%; }
#details { width: 320px; padding: 10px 14px; border-left: 1px solid #ddd; overflow: auto;
           font-size: 13px; white-space: pre-wrap; font-family: monospace; }
.node:hover rect { stroke-width: 3; }
table { border-collapse: collapse; margin: 12px 16px; font-size: 13px; }
td, th { border: 1px solid #ddd; padding: 3px 8px; text-align: left; vertical-align: top; }
"""

SCRIPT = """
const data = JSON.parse(document.getElementById("plan-data").textContent);
const svg = document.querySelector("#view svg");
const box = svg.viewBox.baseVal;
const details = document.getElementById("details");
let drag = null;
document.getElementById("view").addEventListener("wheel", (e) => {
  e.preventDefault();
  const k = e.deltaY > 0 ? 1.15 : 1 / 1.15;
  const r = svg.getBoundingClientRect();
  const px = box.x + (e.clientX - r.left) / r.width * box.width;
  const py = box.y + (e.clientY - r.top) / r.height * box.height;
  box.x = px - (px - box.x) * k; box.y = py - (py - box.y) * k;
  box.width *= k; box.height *= k;
});
svg.addEventListener("mousedown", (e) => { drag = [e.clientX, e.clientY]; });
window.addEventListener("mouseup", () => { drag = null; });
window.addEventListener("mousemove", (e) => {
  if (!drag) return;
  const r = svg.getBoundingClientRect();
  box.x -= (e.clientX - drag[0]) / r.width * box.width;
  box.y -= (e.clientY - drag[1]) / r.height * box.height;
  drag = [e.clientX, e.clientY];
});
for (const node of svg.querySelectorAll(".node")) {
  node.addEventListener("mouseenter", () => {
    details.textContent = JSON.stringify(data.nodes[node.id], null, 2);
  });
}
"""


def _node_details(plan: Plan) -> dict:
    out = {}
    for node in plan.objects:
        out[node.id] = {
            "object": object_name(node),
            **node.model_dump(mode="json", exclude_defaults=True, exclude={"id"}),
        }
    units = {u.action: u.id for u in plan.units}
    for action in plan.actions:
        out[action.id] = {
            "unit": units.get(action.id),
            **action.model_dump(mode="json", exclude_defaults=True, exclude={"id"}),
        }
    return out


def plan_html(plan: Plan, highlight: set[str] | None = None) -> str:
    """The page's text (UTF-8)."""
    layout = layered_layout(plan)
    names = {n.id: object_name(n) for n in plan.objects}
    actions = {a.id: a for a in plan.actions}
    rows = []
    for unit in plan.units:
        action = actions.get(unit.action)
        span = f"{action.span.start}-{action.span.end}" if action and action.span else ""
        rows.append(
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>".format(
                escape(unit.id),
                escape(action.label if action else unit.action),
                escape(", ".join(names.get(r.object, r.object) for r in unit.inputs)),
                escape(", ".join(names.get(r.object, r.object) for r in unit.outputs)),
                escape(span),
            )
        )
    data = json.dumps({"nodes": _node_details(plan)}, ensure_ascii=False, allow_nan=False)
    data = data.replace("</", "<\\/")  # a label cannot end the script element
    title = escape(plan.metadata.name or "plan")
    summary = (
        f"{len(plan.units)} units, {len(plan.objects)} objects"
        + (f"; domain {escape(plan.metadata.domain)}" if plan.metadata.domain else "")
        + "; scroll to zoom, drag to pan, hover a node for its details"
    )
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{title}</title>
<style>{STYLE}</style></head>
<body>
<header><h1>{title}</h1><div id="summary">{summary}</div></header>
<div id="frame"><div id="view">{plan_svg(plan, highlight, layout)}</div>
<div id="details">hover a node</div></div>
<table id="units">
<tr><th>unit</th><th>action</th><th>inputs</th><th>outputs</th><th>frames</th></tr>
{"".join(rows)}
</table>
<script type="application/json" id="plan-data">{data}</script>
<script>{SCRIPT}</script>
</body></html>
"""
