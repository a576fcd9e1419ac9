"""Writing a plan in any format foonkit has, by the output's extension: the text formats of
``foonkit.io.formats`` and the pictures and recordings here (SVG, HTML, PNG, rerun)."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import InputError, UnknownName
from ..io.atomic import atomic_path, write_text_atomic
from ..io.formats import FORMATS as TEXT_FORMATS
from ..io.formats import write_plan

if TYPE_CHECKING:
    from ..schema.plan import Plan

PICTURES = {
    ".svg": "SVG picture (foonkit's layered layout)",
    ".html": "self-contained HTML page (picture, details on hover, unit table)",
    ".png": "PNG picture (needs Graphviz's dot program)",
    ".rrd": "rerun recording of the plan graph",
}
FORMATS = {**TEXT_FORMATS, **PICTURES}


def check_plan_format(out: Path) -> None:
    """An error naming the known formats when ``out``'s extension is not one, before any work;
    also when ``.png`` is asked for and Graphviz is not installed."""
    suffix = out.suffix.lower()
    if suffix not in FORMATS:
        raise UnknownName("output format", suffix or "(no extension)", FORMATS, where=str(out))
    if suffix == ".png" and shutil.which("dot") is None:
        raise InputError(
            "writing .png needs Graphviz's 'dot' program (apt-get install graphviz); .svg and "
            ".html need nothing installed",
            where=str(out),
        )


def write_plan_file(plan: Plan, out: Path, highlight: set[str] | None = None) -> None:
    """Write ``plan`` to ``out`` atomically in the format its extension names."""
    check_plan_format(out)
    suffix = out.suffix.lower()
    if suffix in TEXT_FORMATS:
        write_plan(plan, out)
    elif suffix == ".svg":
        from .svg import plan_svg

        write_text_atomic(out, plan_svg(plan, highlight))
    elif suffix == ".html":
        from .html import plan_html

        write_text_atomic(out, plan_html(plan, highlight))
    elif suffix == ".png":
        from ..graph.export import to_dot

        with atomic_path(out) as tmp:
            done = subprocess.run(
                ["dot", "-Tpng", "-o", str(tmp)], input=to_dot(plan), text=True,
                capture_output=True, timeout=300,
            )  # fmt: skip
            if done.returncode != 0:
                raise InputError(f"Graphviz failed: {done.stderr.strip()[:200]}", where=str(out))
    else:
        from .rerun_plan import write_plan_rrd

        with atomic_path(out) as tmp:
            write_plan_rrd(plan, tmp)
