"""Writing a plan in the text format its output file's extension names (JSON, FOON text, DOT,
Mermaid, GraphML); ``foonkit.viz.plan_files`` adds the pictures and recordings."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import InputError, UnknownName
from .atomic import write_text_atomic

if TYPE_CHECKING:  # this module is imported by --help: the models load when a plan is written
    from ..schema import Plan


def _json(plan: Plan) -> str:
    from .plan_json import plan_to_json

    return plan_to_json(plan)


def _foon(plan: Plan) -> str:
    from .foon_text import write_foon_text

    return write_foon_text(plan)


def _dot(plan: Plan) -> str:
    from ..graph.export import to_dot

    return to_dot(plan)


def _mermaid(plan: Plan) -> str:
    from ..graph.export import to_mermaid

    return to_mermaid(plan)


def _graphml(plan: Plan) -> str:
    from ..graph.export import to_graphml

    return to_graphml(plan)


#: Output extension -> (renderer, description).
WRITERS = {
    ".json": (_json, "foonkit plan JSON"),
    ".txt": (_foon, "FOON text"),
    ".foon": (_foon, "FOON text"),
    ".dot": (_dot, "Graphviz DOT"),
    ".gv": (_dot, "Graphviz DOT"),
    ".mmd": (_mermaid, "Mermaid flowchart"),
    ".graphml": (_graphml, "GraphML"),
}


#: The text formats this module writes (pictures and recordings are ``foonkit.viz.plan_files``).
FORMATS = {ext: desc for ext, (_, desc) in WRITERS.items()}


#: Formats foonkit writes but does not read back (pictures and graph exchange formats).
WRITE_ONLY = {".dot", ".gv", ".mmd", ".graphml", ".rrd", ".svg", ".html", ".png"}


def check_format(out: Path) -> None:
    """An error naming the known formats when ``out``'s extension is not one, before any work."""
    suffix = out.suffix.lower()
    if suffix not in FORMATS:
        raise UnknownName("output format", suffix or "(no extension)", FORMATS, where=str(out))


def render_plan(plan: Plan, out: Path) -> str:
    """The text of ``plan`` in the (text) format ``out``'s extension names."""
    suffix = out.suffix.lower()
    if suffix not in WRITERS:
        raise UnknownName("output format", suffix or "(no extension)", FORMATS, where=str(out))
    return WRITERS[suffix][0](plan)


def write_plan(plan: Plan, out: Path, replace: bool = True) -> None:
    """Write ``plan`` to ``out`` atomically, in the format its extension names; without
    ``replace`` an ``out`` that exists by then is an error and stays as it is."""
    try:
        text = render_plan(plan, out)  # an unknown extension fails before anything is written
    except InputError as exc:
        if exc.where and exc.where.startswith("/"):  # a pointer into the plan being written
            raise InputError(f"{exc.message} (writing {out})", where=f"plan:{exc.where}") from None
        raise
    write_text_atomic(out, text, replace)


def dropped_by(plan: Plan, out: Path) -> list[str]:
    """What the output format cannot hold that ``plan`` has (FOON text: poses, roles, spans,
    confidences and params)."""
    if out.suffix.lower() not in (".txt", ".foon"):
        return []
    checks = {
        "poses": any(n.pose for n in plan.objects),
        "roles": any(a.roles for a in plan.actions),
        "frame spans": any(a.span for a in plan.actions),
        "confidences": any(a.confidence is not None for a in plan.actions),
        "params": any(a.params for a in plan.actions),
    }
    return [name for name, present in checks.items() if present]
