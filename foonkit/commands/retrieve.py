"""``foonkit retrieve``: the task tree that makes a goal from the available items."""

from __future__ import annotations

from pathlib import Path

import typer

from ._common import check_out, examples, overwrite_option
from .convert import OUT_HELP


def retrieve(
    plan_path: list[Path] = typer.Argument(
        ..., metavar="PLAN", help="Plans, FOON files or folders (several are merged)."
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
    out: Path = typer.Option(..., "--out", "-o", metavar="FILE", help=OUT_HELP),
    overwrite: bool = overwrite_option(),
) -> None:
    """Find a task tree for the goal (FOON retrieval); exit 1 when none exists."""
    from ..graph.merge import merge_plans
    from ..graph.retrieve import goal_nodes, kitchen_from_items, retrieve_task_tree
    from ..io.kitchen import parse_item, read_kitchen, read_weights
    from ..viz.plan_files import check_plan_format, write_plan_file
    from .plans import load_input_plans

    wanted = parse_item(goal, "--goal")
    check_plan_format(out)
    check_out(out, overwrite)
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
    write_plan_file(tree, out)
    if not tree.units:
        typer.echo(
            f"note: {goal!r} is already available in the kitchen: the tree is empty", err=True
        )
    typer.echo(f"wrote {out}: task tree of {len(tree.units)} units for {goal!r}")


EXAMPLES = examples(
    'foonkit retrieve examples/foon/subgraphs --goal "whipped cream" -o tree.json',
    'foonkit retrieve network.json --goal "whipped cream:in [bowl]" --kitchen kitchen.json '
    "-o tree.mmd",
    'foonkit retrieve plan.json --goal "leg#2:attached" -o leg2.json',
)


def register(app: typer.Typer) -> set[str]:
    app.command("retrieve", epilog=EXAMPLES)(retrieve)
    return {"retrieve"}
