"""The main job on the bundled examples, end to end (``foonkit demo``, ``scripts/demo.sh``).

1. IKEA: the bundled synthetic side-table demonstration (``examples/ikea/demo``, rendered by
   ``foonkit synth``): build its plan from the per-frame action annotations with the domain
   grammar, validate it against the side-table domain, and compare it with the true plan the
   simulator wrote (unit F1, edit score, diff). The recognizer step (video -> detections) is
   not in foonkit yet: the demo starts from the recording's annotations.
2. FOON: the bundled FOON example (``examples/foon/subgraphs``, 111 recipe subgraphs, MIT):
   read every file, merge them into one network, validate it, then retrieve from the network
   the task tree that makes a recipe's goal from what that recipe's video starts with (its
   kitchen), and render it as Mermaid, DOT and a rerun recording.
"""

from __future__ import annotations

import time
from pathlib import Path

from rich.console import Console
from rich.progress import Progress

from .check.domain import check_plan_against_domain
from .check.load import load_document, load_tracks
from .check.plan import check_plan
from .decode.build import build_plan
from .diagnostics import Severity
from .domains import load_domain
from .errors import InputError, UnknownName
from .graph.diff import diff_plans
from .graph.export import to_dot, to_mermaid
from .graph.identity import object_key, plan_counts
from .graph.merge import merge_plans
from .graph.retrieve import goal_nodes, retrieve_task_tree, starting_items
from .io.atomic import write_text_atomic
from .io.foon_text import read_foon_text
from .io.kitchen import parse_item
from .io.plan_json import plan_to_json
from .metrics.plans import compare_plans
from .resources import examples_dir
from .viz.plan_files import write_plan_file


def run_ikea_demo(out: Path, console: Console | None = None) -> dict:
    """Build, validate and score the plan of the bundled synthetic side-table demonstration."""
    console = console or Console(stderr=True)
    demo = examples_dir() / "ikea" / "demo"
    if not (demo / "annotations.json").is_file():
        raise InputError(
            "expected the bundled IKEA demonstration here, found no annotations.json",
            where=str(demo),
        )
    out.mkdir(parents=True, exist_ok=True)
    truth = load_document(demo / "plan.json", "plan")
    domain = load_domain(truth.metadata.domain)
    ((video, track),) = load_tracks(demo / "annotations.json").items()
    start = time.perf_counter()
    built = build_plan(track, domain, recognizer="annotations (ground truth)").plan
    elapsed = time.perf_counter() - start
    where = str(out / "plan.json")
    problems = check_plan(built, path=where) + check_plan_against_domain(built, domain, where)
    errors = sum(d.is_error for d in problems)
    scores = compare_plans(truth, built)
    changes = diff_plans(truth, built)
    write_text_atomic(out / "plan.json", plan_to_json(built))
    write_text_atomic(out / "plan.mmd", to_mermaid(built))
    write_plan_file(built, out / "plan.rrd")
    console.print(
        f"[bold]IKEA[/] {video}: {track.frame_count} frames -> plan of {len(built.units)} units "
        f"in {elapsed * 1000:.0f} ms; {errors} error(s) against {domain.name}; against the true "
        f"plan: unit F1 {scores['unit_f1']:.3f}, edit score {scores['edit_score']:.3f}; "
        f"diff: {changes.summary()}"
    )
    actions = {a.id: a for a in built.actions}
    names = {n.id: n.name for n in built.objects}
    for i, unit in enumerate(built.units, 1):
        action = actions[unit.action]
        roles = ", ".join(f"{r}={names[o]}" for r, o in action.roles.items())
        console.print(
            f"  {i:2d}. {action.label}({roles}) frames {action.span.start}-{action.span.end}"
        )
    console.print(f"[bold]wrote[/] {out}/plan.(json|mmd|rrd)")
    return {
        "units": len(built.units),
        "errors": errors,
        "f1": scores["unit_f1"],
        "edit_score": scores["edit_score"],
        "same": changes.same,
    }


def run_foon_demo(
    out: Path,
    goal: str = "whipped cream",
    recipe: str = "0001-whipped_cream",
    console: Console | None = None,
) -> dict:
    """Load, merge, validate and search the bundled FOON example; write results under ``out``."""
    console = console or Console(stderr=True)
    folder = examples_dir() / "foon" / "subgraphs"
    files = sorted(folder.glob("*.txt"))
    if not files:
        raise InputError(
            "expected the bundled FOON example here, found no .txt files", where=str(folder)
        )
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
    diagnostics = check_plan(network)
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
    own = by_name[recipe]
    starts_with = {object_key(n) for n in own.objects if n.id in starting_items(own)}
    kitchen = {n.id for n in network.objects if object_key(n) in starts_with}
    tree = retrieve_task_tree(network, goal_nodes(network, parse_item(goal)), kitchen=kitchen)
    stem = goal.split(":")[0].replace(" ", "_")
    write_text_atomic(out / f"{stem}_tree.json", plan_to_json(tree))
    write_text_atomic(out / f"{stem}_tree.mmd", to_mermaid(tree))
    write_text_atomic(out / f"{stem}_tree.dot", to_dot(tree))
    write_plan_file(tree, out / f"{stem}_tree.rrd")
    console.print(
        f"[bold]task tree[/] for {goal!r} from the {len(kitchen)} items {recipe} "
        f"starts with: {len(tree.units)} units:"
    )
    actions = {a.id: a.label for a in tree.actions}
    for i, unit in enumerate(tree.units, 1):
        console.print(f"  {i:2d}. {actions[unit.action]}")
    console.print(f"[bold]wrote[/] {out}/network.json and {stem}_tree.(json|mmd|dot|rrd)")
    return {
        "files": len(files),
        "units": counts["units"],
        "distinct": len(network.units),
        "tree_units": len(tree.units),
        "errors": errors,
    }
