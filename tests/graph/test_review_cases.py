"""Cases found in review: each one failed before its fix."""

import json

from foonkit.check.load import load_document
from foonkit.check.plan import check_plan, normalised
from foonkit.graph.diff import diff_plans
from foonkit.graph.export import to_graphml, to_mermaid
from foonkit.graph.merge import merge_plans
from foonkit.graph.retrieve import retrieve_task_tree
from foonkit.io.plan_json import write_plan_json
from foonkit.schema import Pose
from tests.plans import make_plan, obj
from tests.support import REPO

DEMO = REPO / "examples" / "ikea" / "demo" / "plan.json"


def test_merging_one_plan_gives_a_network_that_validates():
    merged = merge_plans([load_document(DEMO, "plan")])
    assert merged.kind == "network"
    assert [d for d in check_plan(merged) if d.is_error] == []


def test_retrieved_tree_with_a_side_output_validates_as_a_plan():
    # C: k2 -> q; B: q -> p; A: p, k1 -> y, q  (A makes q again: a revisit in the network)
    objects = [obj("k1", "k1"), obj("k2", "k2"), obj("q", "q"), obj("p", "p"), obj("y", "y")]
    plan = make_plan(
        objects,
        [(["k2"], "C", ["q"]), (["q"], "B", ["p"]), (["p", "k1"], "A", ["y", "q"])],
        kind="network",
    )
    tree = retrieve_task_tree(plan, ["y"])
    assert [u.id for u in tree.units] == ["u1", "u2", "u3"]
    assert tree.kind == "plan" and check_plan(tree) == []
    assert {n.id for n in tree.objects} == {"k1", "k2", "q", "p", "y", "q.2"}


def test_weights_choose_the_likelier_path():
    objects = [obj("e", "egg", "whole"), obj("c", "egg", "cracked"), obj("o", "omelette")]
    plan = make_plan(
        objects,
        [(["e"], "smash", ["o"]), (["e"], "crack", ["c"]), (["c"], "fry", ["o"])],
        kind="network",
    )
    assert [u.id for u in retrieve_task_tree(plan, ["o"]).units] == ["u1"]
    tree = retrieve_task_tree(plan, ["o"], weights={"smash": 0.1, "crack": 0.99, "fry": 0.99})
    assert [u.id for u in tree.units] == ["u2", "u3"]


def test_diff_sees_input_poses_goal_marks_and_categories():
    base = make_plan(
        [obj("o1", "leg", "in hand"), obj("o2", "leg", "attached")], [(["o1"], "tighten", ["o2"])]
    )
    moved = base.model_copy(deep=True)
    moved.objects[0].pose = Pose(position=(0, 0, 0.1), quaternion=(0, 0, 0, 1))
    other = base.model_copy(deep=True)
    other.objects[0].pose = Pose(position=(0, 0, 0.2), quaternion=(0, 0, 0, 1))
    assert not diff_plans(moved, other).same
    goal = base.model_copy(deep=True)
    goal.objects[1].goal = True
    assert not diff_plans(base, goal).same
    category = base.model_copy(deep=True)
    category.objects[1].category = "furniture"
    assert not diff_plans(base, category).same


def test_diff_pairs_reordered_repeated_units_by_id():
    objects = [obj("o1", "cup", "empty"), obj("o2", "cup", "full")]
    a = make_plan(objects, [(["o1"], "fill", ["o2"]), (["o1"], "fill", ["o2"])], kind="network")
    a.actions[0].confidence, a.actions[1].confidence = 0.9, 0.5
    b = a.model_copy(update={"units": [a.units[1], a.units[0]]})
    assert diff_plans(a, b).same


def test_level_1_merge_lists_an_object_once_per_side():
    plan = make_plan(
        [obj("o1", "bowl", "empty"), obj("o2", "bowl", "full"), obj("o3", "soup")],
        [(["o1", "o2"], "mix", ["o3"])],
    )
    merged = merge_plans([plan], level=1)
    assert len(merged.units[0].inputs) == 1
    assert not any(d.code == "FK111" for d in check_plan(merged))


def test_mermaid_ids_never_collide():
    plan = make_plan([obj("o-1", "a"), obj("o_2d_1", "b")], [(["o-1"], "x", ["o_2d_1"])])
    text = to_mermaid(plan)
    assert text.count('(["a"])') == 1 and text.count('(["b"])') == 1
    assert "n0 --> n2" in text and "n2 --> n1" in text


def test_graphml_escapes_control_characters():
    import networkx as nx

    plan = make_plan([obj("o1", "a\x01b"), obj("o2", "c")], [(["o1"], "x", ["o2"])])
    assert nx.parse_graphml(to_graphml(plan)).nodes["o1"]["label"] == "a\\x01b"


def test_normalising_reaches_poses_in_action_params(tmp_path):
    data = json.loads((REPO / "tests" / "fixtures" / "valid" / "leg_attach.json").read_text())
    data["actions"][0]["params"]["target_pose"]["quaternion"] = [1.005, 0, 0, 0]
    path = tmp_path / "p.json"
    path.write_text(json.dumps(data))
    plan = normalised(load_document(path, "plan"))
    assert plan.actions[0].params["target_pose"]["quaternion"] == [1.0, 0.0, 0.0, 0.0]


def test_foonkit_times_read_back_from_foon_text(cli, tmp_path):
    plan = load_document(DEMO, "plan")
    out = tmp_path / "demo.txt"
    assert cli("convert", DEMO, "-o", out).code == 0
    res = cli("validate", out)
    assert "FK011" not in res.out, res
    assert plan.actions[0].start_time in out.read_text()


def test_folder_scans_skip_files_that_are_not_plans(cli, tmp_path):
    write_plan_json(load_document(DEMO, "plan"), tmp_path / "a.json")
    (tmp_path / "plan.schema.json").write_text((REPO / "schemas" / "plan.schema.json").read_text())
    (tmp_path / "motion.txt").write_text("chop\t0.10\npour\t0.90\n")
    res = cli("info", "--format", "json", tmp_path)
    assert res.code == 0 and json.loads(res.out)["files"] == 1, res
    assert "skipped 2 file(s)" in res.err
    res = cli("validate", tmp_path)
    assert res.code == 0 and "1 file checked" in res.err + res.out, res


def test_retrieve_says_when_the_goal_is_already_there(cli, tmp_path):
    res = cli("retrieve", DEMO, "--goal", "leg:free", "-o", tmp_path / "t.json")
    assert res.code == 0 and "already available" in res.err
