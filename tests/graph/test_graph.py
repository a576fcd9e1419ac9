"""PlanGraph, unit order, merge/dedupe, retrieval and export."""

import networkx as nx
import pytest

from foonkit.errors import NotFound, UnknownName, ValidationFailed
from foonkit.graph.export import to_dot, to_graphml, to_mermaid
from foonkit.graph.identity import object_key, plan_unit_keys
from foonkit.graph.merge import merge_plans
from foonkit.graph.order import unit_order
from foonkit.graph.plan_graph import PlanGraph
from foonkit.graph.retrieve import (
    default_kitchen,
    goal_nodes,
    kitchen_from_items,
    retrieve_task_tree,
)
from foonkit.io.kitchen import parse_item
from tests.plans import make_plan, obj, salad


def test_plan_graph_is_bipartite_and_round_trips():
    plan = salad()
    g = PlanGraph(plan)
    assert nx.is_bipartite(g.graph.to_undirected())
    kinds = nx.get_node_attributes(g.graph, "kind")
    for a, b in g.graph.edges:
        assert {kinds[a], kinds[b]} == {"object", "action"}
    assert g.to_plan() == plan
    assert g.producers("o7") == ["u3"] and g.consumers("o2") == ["u1", "u2"]


def test_unit_order_follows_dependencies_and_keeps_ties_in_plan_order():
    plan = salad()
    reordered = plan.model_copy(update={"units": [plan.units[2], plan.units[1], plan.units[0]]})
    assert unit_order(reordered) == ["u2", "u1", "u3"]


def test_unit_order_rejects_a_cycle_unless_lenient():
    objects = [obj("o1", "mixer", "off"), obj("o2", "mixer", "on")]
    plan = make_plan(objects, [(["o1"], "turn on", ["o2"]), (["o2"], "turn off", ["o1"])])
    with pytest.raises(ValidationFailed, match="cycle"):
        unit_order(plan)
    assert unit_order(plan, strict=False) == ["u1", "u2"]


def test_identity_levels():
    a = obj("x", "bowl", "empty")
    b = obj("y", "bowl", "full")
    c = obj("z", "bowl", contents=["salt"])
    d = obj("w", "bowl", contents=["pepper"])
    assert object_key(a, 1) == object_key(b, 1)
    assert object_key(a, 2) != object_key(b, 2)
    assert object_key(c, 2) == object_key(d, 2)
    assert object_key(c, 3) != object_key(d, 3)
    assert object_key(obj("l1", "leg", instance=1), 1) != object_key(
        obj("l2", "leg", instance=2), 1
    )


def test_merge_dedupes_across_plans_and_is_order_independent():
    one, two = salad(), salad()
    merged = merge_plans([one, two])
    assert len(merged.units) == 3 and len(merged.objects) == 7
    assert merged.kind == "network"
    third = make_plan(
        [obj("o1", "onion", "whole"), obj("o2", "onion", "peeled")], [(["o1"], "peel", ["o2"])]
    )
    ab = merge_plans([salad(), third])
    ba = merge_plans([third, salad()])
    assert ab.units == ba.units and ab.objects == ba.objects and len(ab.units) == 4


def test_merge_level_changes_what_counts_as_a_duplicate():
    p = make_plan(
        [obj("o1", "bowl", contents=["salt"]), obj("o2", "bowl", "stirred")],
        [(["o1"], "stir", ["o2"])],
    )
    q = make_plan(
        [obj("o1", "bowl", contents=["sugar"]), obj("o2", "bowl", "stirred")],
        [(["o1"], "stir", ["o2"])],
    )
    assert len(merge_plans([p, q], level=3).units) == 2
    assert len(merge_plans([p, q], level=2).units) == 1


def test_merge_keeps_roles_pointing_at_merged_ids():
    plan = salad()
    plan.actions[2].roles = {"container": "o6"}
    merged = merge_plans([plan])
    mix = next(a for a in merged.actions if a.label == "mix")
    bowl = next(n for n in merged.objects if n.id == mix.roles["container"])
    assert bowl.label == "bowl" and bowl.states[0].label == "empty"


def test_merge_rejects_an_unknown_level():
    with pytest.raises(UnknownName, match="identity level"):
        merge_plans([salad()], level=4)


def test_retrieve_with_the_default_kitchen():
    plan = salad()
    assert default_kitchen(plan) == {"o1", "o2", "o4", "o6"}
    tree = retrieve_task_tree(plan, goal_nodes(plan, parse_item("bowl")))
    assert [u.id for u in tree.units] == ["u1", "u2", "u3"]
    assert tree.kind == "plan" and tree.metadata.extra["goal"] == "o7"


def test_retrieve_only_what_is_needed():
    plan = salad()
    tree = retrieve_task_tree(plan, goal_nodes(plan, parse_item("onion:chopped")))
    assert [u.id for u in tree.units] == ["u1"]


def test_retrieve_uses_the_kitchen_and_fails_without_ingredients():
    plan = salad()
    kitchen, unmatched = kitchen_from_items(
        plan,
        [parse_item("onion:chopped"), parse_item("tomato:chopped"), parse_item("bowl:empty")],
    )
    assert unmatched == []
    tree = retrieve_task_tree(plan, ["o7"], kitchen=kitchen)
    assert [u.id for u in tree.units] == ["u3"]
    with pytest.raises(NotFound, match="no task tree"):
        retrieve_task_tree(plan, ["o7"], kitchen={"o1", "o2"})


def test_retrieve_weighted_prefers_the_likelier_motion():
    objects = [obj("o1", "onion", "whole"), obj("o2", "onion", "diced")]
    plan = make_plan(objects, [(["o1"], "chop", ["o2"]), (["o1"], "dice", ["o2"])])
    plain = retrieve_task_tree(plan, ["o2"])
    weighted = retrieve_task_tree(plan, ["o2"], weights={"chop": 0.1, "dice": 0.9})
    assert [u.id for u in plain.units] == ["u1"]
    assert [u.id for u in weighted.units] == ["u2"]
    assert weighted.metadata.extra["success_probability"] == pytest.approx(0.9)


def test_retrieve_avoids_dead_ends_and_cycles():
    # o3 can be made from o2 (which nothing makes) or from o1; o3 -> o4 -> o3 is a cycle.
    objects = [obj("o1", "a"), obj("o2", "b"), obj("o3", "c"), obj("o4", "d")]
    plan = make_plan(
        objects,
        [
            (["o2"], "x", ["o3"]),
            (["o4"], "y", ["o3"]),
            (["o3"], "z", ["o4"]),
            (["o1"], "w", ["o3"]),
        ],
        kind="network",
    )
    tree = retrieve_task_tree(plan, ["o4"], kitchen={"o1"})
    assert [u.id for u in tree.units] == ["u4", "u3"]


def test_unknown_goal_names_the_closest_labels():
    with pytest.raises(UnknownName) as err:
        goal_nodes(salad(), parse_item("bowel"))
    assert "'bowl'" in str(err.value)


def test_goal_with_missing_state_lists_the_states_there_are():
    with pytest.raises(NotFound, match="whole"):
        goal_nodes(salad(), parse_item("onion:fried"))


def test_exports_are_deterministic_and_complete():
    plan = salad()
    dot = to_dot(plan)
    assert dot == to_dot(plan) and dot.startswith('digraph "test" {')
    assert '"o1" -> "a1"' in dot and "shape=box" in dot
    mmd = to_mermaid(plan)
    assert mmd.startswith("flowchart LR") and "n0 --> n7" in mmd
    graphml = to_graphml(plan)
    g = nx.parse_graphml(graphml)
    assert g.number_of_nodes() == 10 and g.number_of_edges() == 12
    assert g.nodes["o7"]["states"] == "contains {onion, tomato}"


def test_plan_unit_keys_tolerate_dangling_ids():
    plan = salad()
    plan.units[0].inputs[0].object = "nope"
    keys = plan_unit_keys(plan)
    assert ("?", "nope") in keys[0][0]
