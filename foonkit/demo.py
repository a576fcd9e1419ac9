"""The main job on the bundled example, end to end (``foonkit demo``, ``scripts/demo.sh``).

For now it runs the FOON part of the pipeline on the bundled FOON example
(``examples/foon/subgraphs``, 111 recipe subgraphs, MIT): read every file, merge them into one
network, validate it, then retrieve from the network the task tree that makes a recipe's goal
from what that recipe's video starts with (its kitchen), and render it as Mermaid and DOT.
"""

from __future__ import annotations

import time
from pathlib import Path

from rich.console import Console
from rich.progress import Progress

from .commands.info import plan_counts
from .diagnostics import Severity
from .errors import InputError, UnknownName
from .graph.export import to_dot, to_mermaid
from .graph.identity import object_key
from .graph.merge import merge_plans
from .graph.retrieve import default_kitchen, goal_nodes, parse_goal, retrieve_task_tree
from .io.atomic import write_text_atomic
from .io.formats import write_plan
from .io.foon_text import read_foon_text
from .io.plan_json import plan_to_json
from .validate import validate_plan

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def run_foon_demo(
    out: Path,
    goal: str = "whipped cream",
    recipe: str = "0001-whipped_cream",
    console: Console | None = None,
) -> dict:
    """Load, merge, validate and search the bundled FOON example; write results under ``out``."""
    console = console or Console(stderr=True)
    folder = EXAMPLES / "foon" / "subgraphs"
    files = sorted(folder.glob("*.txt"))
    if not files:
        raise InputError("expected the bundled FOON example here, found no .txt files",
                         where=str(folder))
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    plans, read_problems = [], 0
    with Progress(console=console, transient=True) as progress:
        task = progress.add_task("reading FOON subgraphs", total=len(files))
        for path in files:
            plan, problems = read_foon_text(path)
            plans.append(plan)
            read_problems += sum(d.severity is Severity.ERROR for d in problems)
            progress.advance(task)
    network = merge_plans(plans, level=3, name="bundled FOON network")
    elapsed = time.perf_counter() - start
    diagnostics = validate_plan(network)
    errors = sum(d.is_error for d in diagnostics)
    write_text_atomic(out / "network.json", plan_to_json(network))
    counts = plan_counts(plans)
    console.print(
        f"[bold]read[/] {len(files)} files, {counts['units']} units ({read_problems} malformed "
        f"lines reported) and merged them into {len(network.units)} distinct units in "
        f"{elapsed:.2f} s; the network has {errors} validation error(s)"
    )
    by_name = {p.metadata.name: p for p in plans}
    if recipe not in by_name:
        raise UnknownName("recipe", recipe, by_name)
    starts_with = {object_key(n) for n in by_name[recipe].objects
                   if n.id in default_kitchen(by_name[recipe])}
    kitchen = {n.id for n in network.objects if object_key(n) in starts_with}
    tree = retrieve_task_tree(network, goal_nodes(network, parse_goal(goal)), kitchen=kitchen)
    stem = goal.split(":")[0].replace(" ", "_")
    write_text_atomic(out / f"{stem}_tree.json", plan_to_json(tree))
    write_text_atomic(out / f"{stem}_tree.mmd", to_mermaid(tree))
    write_text_atomic(out / f"{stem}_tree.dot", to_dot(tree))
    write_plan(tree, out / f"{stem}_tree.rrd")
    console.print(f"[bold]task tree[/] for {goal!r} from the {len(kitchen)} items {recipe} "
                  f"starts with: {len(tree.units)} units:")
    actions = {a.id: a.label for a in tree.actions}
    for i, unit in enumerate(tree.units, 1):
        console.print(f"  {i:2d}. {actions[unit.action]}")
    console.print(f"[bold]wrote[/] {out}/network.json and {stem}_tree.(json|mmd|dot|rrd)")
    return {"files": len(files), "units": counts["units"], "distinct": len(network.units),
            "tree_units": len(tree.units), "errors": errors}


if __name__ == "__main__":  # python -m foonkit.demo
    from .cli import main

    raise SystemExit(main(["demo"]))
