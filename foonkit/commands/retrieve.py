"""``foonkit retrieve``: the task tree that makes a goal from the available items."""

from __future__ import annotations

from pathlib import Path

import typer

from .convert import OUT_HELP
from .plans import load_input_plans


def retrieve(
    plan_path: list[Path] = typer.Argument(
        ..., metavar="PLAN...", help="Plans, FOON files or folders (several are merged)."
    ),
    goal: str = typer.Option(
        ...,
        "--goal",
        help="Goal object: 'label[#instance][:state, ...]', a state being 'word', "
        "'word [related]' or 'word {contents}' (e.g. 'whipped cream:in [bowl]').",
    ),
    kitchen: Path = typer.Option(
        None,
        "--kitchen",
        help="Available items: foonkit 'label[:states]' lines, FOON text, or sadman3 / "
        "foon_api JSON; default: each recipe's starting items and FOON's base states.",
    ),
    weights: Path = typer.Option(
        None, "--weights", help="Motion success rates (TSV or JSON): prefer the likelier units."
    ),
    out: Path = typer.Option(..., "--out", "-o", help=OUT_HELP),
) -> None:
    """Find a task tree for the goal (FOON retrieval); exit 1 when none exists."""
    from ..graph.merge import merge_plans
    from ..graph.retrieve import goal_nodes, kitchen_from_items, retrieve_task_tree
    from ..io.formats import write_plan
    from ..io.kitchen import parse_item, read_kitchen, read_weights

    wanted = parse_item(goal, "--goal")
    plans = load_input_plans(plan_path)
    plan = plans[0] if len(plans) == 1 else merge_plans(plans, level=3)
    goals = goal_nodes(plan, wanted)
    available = None
    if kitchen is not None:
        items = read_kitchen(kitchen)
        available, unmatched = kitchen_from_items(plan, items)
        for item in unmatched:
            typer.echo(
                f"{item.where}: note: kitchen item {item.text()!r} matches no object", err=True
            )
        typer.echo(
            f"note: the kitchen's {len(items)} item(s) are {len(available)} object(s) "
            f"({len(unmatched)} item(s) matched none)",
            err=True,
        )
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
