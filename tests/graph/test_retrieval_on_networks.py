"""Task-tree retrieval on merged networks, kitchens in every format, and goals with instances,
related objects and contents."""

from __future__ import annotations

import json
from functools import cache

import pytest

from foonkit.check.plan import check_plan
from foonkit.errors import InputError, NotFound
from foonkit.graph.identity import object_key
from foonkit.graph.merge import merge_plans
from foonkit.graph.retrieve import (
    STARTING_ITEM_OF,
    default_kitchen,
    goal_nodes,
    kitchen_from_items,
    retrieve_task_tree,
    starting_items,
)
from foonkit.io.foon_text import read_foon_text
from foonkit.io.kitchen import parse_item, read_kitchen
from foonkit.resources import example
from tests.plans import make_plan, obj

SUBGRAPHS = example("foon/subgraphs")

#: goal -> (its exact label in the recipes, the recipe that makes it)
GOALS = {
    "whipped cream": ("whipped cream", "0001-whipped_cream"),
    "orange juice": ("orange juice", "0073-orange_juice"),
    "bloody mary": ("bloody mary", "0076-bloody_mary"),
    "greek dressing": ("greek salad dressing", "ACT-0085-greek_salad_dressing"),
    "dalgona": ("dalgona coffee", "0079-dalgona_coffee"),
    "tomato soup": ("tomato soup", "0011-easy_tomato_soup"),
    "protein shake": ("protein shake", "0043-protein_shake"),
    "sandwich": ("sandwich", "0049-turkey_sandwich"),
    "mac and cheese": ("macaroni and cheese", "0002-bacon_macaroni_and_cheese"),
    "scrambled eggs": ("scrambled eggs", "0056-scrambled_eggs-martha_stewart"),
    "peanut brittle": ("peanut brittle", "0029-5_easy_microwave_desserts-peanut_brittle"),
    "roux": ("roux", "0081-roux_recipe-X"),
    "omelette": ("omelette", "0042-perfect_omelette"),
    "pancake batter": ("pancake batter", "0004-pancake_batter"),
}


@cache
def recipes():
    files = sorted(SUBGRAPHS.glob("*.txt"))
    assert len(files) == 111
    return {p.stem: read_foon_text(p)[0] for p in files}


@cache
def network():
    return merge_plans(list(recipes().values()))


def own_tree(recipe_name: str, goal: str):
    recipe = recipes()[recipe_name]
    try:
        return retrieve_task_tree(
            recipe, goal_nodes(recipe, parse_item(goal)), kitchen=starting_items(recipe)
        )
    except NotFound:
        return None


@pytest.mark.parametrize("goal", sorted(GOALS))
def test_merged_examples_give_a_valid_tree_whenever_the_recipe_does(goal):
    label, recipe_name = GOALS[goal]
    own = own_tree(recipe_name, label)
    net = network()
    if own is None:
        with pytest.raises(NotFound, match="nothing makes"):
            retrieve_task_tree(net, goal_nodes(net, parse_item(label)))
        return
    tree = retrieve_task_tree(net, goal_nodes(net, parse_item(label)))
    assert tree.units, f"{goal}: the merged network gave an empty tree"
    assert [d for d in check_plan(tree) if d.is_error] == []
    labels = {n.id: n.label for n in tree.objects}
    assert label in {labels[r.object] for u in tree.units for r in u.outputs}


def test_the_merge_marks_each_recipe_s_starting_items():
    net = network()
    board = [n for n in net.objects if n.label == "cutting board" and n.attrs.get(STARTING_ITEM_OF)]
    assert board, "a cutting board every recipe starts with"
    made = {o for u in net.units for o in u.produced()}
    # a starting item that some recipe also makes stays in the default kitchen
    assert any(n.id in made for n in board)
    assert {n.id for n in board} <= default_kitchen(net)
    whipped = recipes()["0001-whipped_cream"]
    keys = {object_key(n) for n in whipped.objects if n.id in starting_items(whipped)}
    marked = {
        object_key(n)
        for n in net.objects
        if "0001-whipped_cream" in n.attrs.get(STARTING_ITEM_OF, [])
    }
    assert keys == marked


def test_no_tree_names_the_missing_input_nearest_the_goal_and_the_closest_one_at_hand():
    net = network()
    own = recipes()["0004-pancake_batter"]
    keys = {object_key(n) for n in own.objects if n.id in starting_items(own)}
    kitchen = {n.id for n in net.objects if object_key(n) in keys and n.label != "flour"}
    with pytest.raises(NotFound) as err:
        retrieve_task_tree(net, goal_nodes(net, parse_item("pancake batter")), kitchen=kitchen)
    text = str(err.value)
    assert "no task tree makes 'pancake batter" in text and "--kitchen" in text
    assert "nothing makes 'bowl (contains {flour mixture" in text
    assert ".txt:" in text  # the unit that needs it is named by file and line


def test_goals_name_instances_related_objects_and_contents():
    objects = [
        obj("o1", "leg", "free", instance=1),
        obj("o2", "leg", "attached", instance=1, related="table_top"),
        obj("o3", "leg", "free", instance=2),
        obj("o4", "leg", "attached", instance=2, related="table_top"),
        obj("o5", "cream", "in", related="bowl"),
        obj("o6", "cream", "in", related="cup"),
        obj("o7", "bowl", contents=["salt", "pepper"]),
    ]
    plan = make_plan(
        objects,
        [(["o1"], "attach", ["o2"]), (["o3"], "attach", ["o4"]), (["o5"], "pour", ["o6", "o7"])],
    )
    assert goal_nodes(plan, parse_item("leg#2:attached")) == ["o4"]
    assert goal_nodes(plan, parse_item("leg#1:attached [table_top]")) == ["o2"]
    assert goal_nodes(plan, parse_item("cream:in [cup]")) == ["o6"]
    assert goal_nodes(plan, parse_item("bowl:contains {pepper, salt}")) == ["o7"]
    with pytest.raises(NotFound):
        goal_nodes(plan, parse_item("bowl:contains {salt}"))
    tree = retrieve_task_tree(plan, goal_nodes(plan, parse_item("leg#2:attached")))
    assert [u.id for u in tree.units] == ["u2"]


@pytest.mark.parametrize("goal", ["", ":", " :whole", "cream:in [cup"])
def test_bad_goals_are_usage_errors(goal):
    with pytest.raises(InputError):
        parse_item(goal)


def kitchen_files(tmp_path):
    """The same two items (a whole onion; water in a pot) in every kitchen format."""
    sadman3 = tmp_path / "kitchen.json"
    sadman3.write_text(
        json.dumps(
            [
                {"label": "onion", "states": ["whole"], "ingredients": [], "container": None},
                {"label": "water", "states": [], "ingredients": [], "container": "pot"},
                {"label": "unicorn", "states": [], "ingredients": [], "container": None},
            ]
        )
    )
    foon_api = tmp_path / "foon_api.json"
    foon_api.write_text(
        json.dumps(
            {
                "kitchen": [
                    {"object_label": "onion", "object_states": [{"state_label": "whole"}]},
                    {
                        "object_label": "water",
                        "object_states": [{"state_label": "in", "relative_object": "pot"}],
                    },
                ]
            }
        )
    )
    foon_text = tmp_path / "kitchen.txt"
    foon_text.write_text("O1\tonion\t0\nS1\twhole\nO2\twater\t0\nS2\tin\t[pot]\n")
    lines = tmp_path / "kitchen.list"
    lines.write_text("# what is at hand\nonion:whole\nwater:in [pot]\n")
    return {"sadman3": sadman3, "foon_api": foon_api, "foon text": foon_text, "lines": lines}


def soup():
    objects = [
        obj("o1", "onion", "whole"),
        obj("o2", "onion", "chopped"),
        obj("o3", "water", "in", related="pot"),
        obj("o4", "soup", "in", related="pot"),
        obj("o5", "onion"),
    ]
    return make_plan(objects, [(["o1"], "chop", ["o2"]), (["o2", "o3"], "boil", ["o4"])])


@pytest.mark.parametrize("form", ["sadman3", "foon_api", "foon text", "lines"])
def test_kitchens_in_every_format_match_exactly(tmp_path, form):
    items = read_kitchen(kitchen_files(tmp_path)[form])
    available, unmatched = kitchen_from_items(soup(), items)
    assert available == {"o1", "o3"}  # not the state-less onion o5: states match exactly
    assert [i.label for i in unmatched] == (["unicorn"] if form == "sadman3" else [])
    tree = retrieve_task_tree(soup(), ["o4"], kitchen=available)
    assert [u.id for u in tree.units] == ["u1", "u2"]


def test_sadman3_ingredients_must_match_exactly():
    plan = make_plan([obj("o1", "bowl", contents=["salt", "oil"])], [(["o1"], "stir", ["o1"])])
    exact = {"label": "bowl", "states": [], "ingredients": ["oil", "salt"], "container": None}
    fewer = {**exact, "ingredients": ["salt"]}
    from foonkit.io.kitchen import _json_items

    available, _ = kitchen_from_items(plan, _json_items([exact], "k.json"))
    assert available == {"o1"}
    available, unmatched = kitchen_from_items(plan, _json_items([fewer], "k.json"))
    assert available == set() and len(unmatched) == 1


def test_cli_reports_kitchen_items_that_match_nothing(cli, tmp_path):
    plan = tmp_path / "soup.json"
    from foonkit.io.plan_json import write_plan_json

    write_plan_json(soup(), plan)
    kitchen = kitchen_files(tmp_path)["sadman3"]
    res = cli("retrieve", plan, "--goal", "soup", "--kitchen", kitchen, "-o", tmp_path / "t.json")
    assert res.code == 0, res
    assert "kitchen item 'unicorn' matches no object" in res.err and f"{kitchen}:/2" in res.err
    res = cli("retrieve", plan, "--goal", "", "-o", tmp_path / "t2.json")
    assert res.code == 2 and not (tmp_path / "t2.json").exists()
