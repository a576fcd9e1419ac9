"""``foonkit retrieve``: the task tree that makes a goal from the available items."""

from __future__ import annotations

from pathlib import Path

import typer

from ..graph.merge import merge_plans
from ..graph.retrieve import goal_nodes, kitchen_from_items, parse_goal, retrieve_task_tree
from ..io.formats import write_plan
from ..io.kitchen import read_kitchen, read_weights
from .convert import OUT_HELP
from .plans import load_input_plans


def retrieve(
    plan_path: list[Path] = typer.Argument(
        ..., metavar="PLAN", help="Plan, FOON file or folder (folders are merged)."
    ),
    goal: str = typer.Option(..., "--goal", help="Goal object: 'label[:state,...]'."),
    kitchen: Path = typer.Option(
        None,
        "--kitchen",
        help="Available items (JSON list or "
        "'label[:states]' lines); default: every node no unit makes.",
    ),
    weights: Path = typer.Option(
        None, "--weights", help="Motion success rates (TSV or JSON): prefer the likelier units."
    ),
    out: Path = typer.Option(..., "--out", "-o", help=OUT_HELP),
) -> None:
    """Find a task tree for GOAL (FOON greedy retrieval); exit 1 when none exists."""
    plans = load_input_plans(plan_path)
    plan = plans[0] if len(plans) == 1 else merge_plans(plans, level=3)
    goals = goal_nodes(plan, parse_goal(goal))
    available = kitchen_from_items(plan, read_kitchen(kitchen)) if kitchen else None
    rates = read_weights(weights) if weights else None
    tree = retrieve_task_tree(plan, goals, kitchen=available, weights=rates)
    write_plan(tree, out)
    if not tree.units:
        typer.echo(
            f"note: {goal!r} is already available in the kitchen: the tree is empty", err=True
        )
    typer.echo(f"wrote {out}: task tree of {len(tree.units)} units for {goal!r}")


def register(app: typer.Typer) -> set[str]:
    app.command("retrieve")(retrieve)
    return {"retrieve"}
