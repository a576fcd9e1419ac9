"""FOON JSON readers (sadman3 variant, foon_api) and the foon_api writer."""

from __future__ import annotations

import json

import pytest
from test_foon_text import signature

from foonkit.errors import InputError
from foonkit.graph.identity import object_key
from foonkit.io.foon_json import is_foon_json, read_foon_json, write_foon_api_json
from foonkit.io.foon_text import read_foon_text
from foonkit.io.plan_json import plan_to_data
from foonkit.schema import Plan, State
from tests.support import TEST_DATA, foon111_files, shared_path

FOON = TEST_DATA / "foon"
SADMAN = ("foon", "sadman3-consolidating-task-trees")


def load(path):
    return json.loads(path.read_text(encoding="utf-8"))


def test_sadman3_json_all_111_load_and_match_their_txt_twins():
    folder = shared_path(*SADMAN, "foon_subgraphs", "JSON")
    txt = shared_path(*SADMAN, "foon_subgraphs", "TXT")
    files = sorted(folder.glob("*.json"))
    assert len(files) == 111
    total, differ = 0, {}
    for path in files:
        data = load(path)
        assert is_foon_json(data)
        plan, diagnostics = read_foon_json(data, str(path))
        assert Plan.model_validate(plan.model_dump()) == plan
        assert plan.metadata.extra["foon_json"] == "sadman3"
        assert len(plan.units) == len(data)
        total += len(plan.units)
        twin, _ = read_foon_text(txt / f"{path.stem}.txt")
        if len(twin.units) != len(plan.units):
            differ[path.stem] = (len(twin.units), len(plan.units))
        # the JSON's 0018 twin keeps the unit without outputs, like the text reader
        assert [d.code for d in diagnostics] == (
            ["FK013"] if path.stem.startswith("0018") else []
        ), path
    assert total == 2487
    # 0032-cheeseburger.txt lacks a '//' at line 114: the text reader splits there (FK010),
    # sadman3's converter merged the two units into one (motion "place", 3 inputs, 6 outputs).
    # 0083's block without a motion line is absent from the JSON and skipped by the text reader.
    assert differ == {"0032-cheeseburger": (21, 20)}


def test_sadman3_object_mapping():
    data = load(FOON / "sadman3-0001-whipped_cream.json")
    plan, diagnostics = read_foon_json(data, "whipped.json")
    assert diagnostics == []
    nodes = {n.id: n for n in plan.objects}
    mixer = nodes[plan.units[0].inputs[0].object]
    # states are labels; the container is the one related object ("in", the word is lost)
    assert mixer.states == [State(label="off (ready)"), State(label="in", related="mixing bowl")]
    carton = nodes[plan.units[1].inputs[0].object]
    assert carton.states == [State(label="contains", contents=["heavy cream"])]
    # nodes are shared at level 3 within the document: the mixer that is turned on in unit 0
    # is the same node in the later unit that uses it
    on_mixer = plan.units[0].outputs[0].object
    assert any(r.object == on_mixer for u in plan.units[1:] for r in u.inputs)
    assert [a.label for a in plan.actions][:2] == ["turn on", "pour"]
    txt, _ = read_foon_text(FOON / "sadman3-0001-whipped_cream.txt")
    assert [a.label for a in plan.actions] == [a.label for a in txt.actions]


def test_llm_generated_trees_load_with_warnings_for_stray_keys():
    folder = shared_path(*SADMAN, "LLM", "generated_trees_run1")
    files = sorted(folder.glob("*.json"))
    assert len(files) == 24
    total, warnings = 0, []
    for path in files:
        data = load(path)
        assert is_foon_json(data)
        plan, diagnostics = read_foon_json(data, str(path))
        total += len(plan.units)
        assert not [d for d in diagnostics if d.is_error], path
        warnings += diagnostics
    assert total == 216
    assert {d.code for d in warnings} == {"FK018"}
    stray = [d for d in warnings if d.path.endswith("1c134d8bda.json")]
    assert stray[0].pointer == "/0/input_nodes/0/water"
    assert "unknown key 'water'" in stray[0].message
    missing = [d for d in warnings if d.path.endswith("3661e04d0b.json")]
    assert missing[0].pointer == "/0/input_nodes/1/ingredients"


def test_foon_api_sample_round_trip():
    data = load(FOON / "foon_api_sample.json")
    assert is_foon_json(data)
    plan, diagnostics = read_foon_json(data, "sample.json")
    assert diagnostics == []
    assert plan.metadata.extra == {
        "foon_json": "foon_api",
        "sources": ["https://www.youtube.com/watch?v=jWvoUR_s1Vs"],
    }
    pour, pour_star = plan.actions
    assert (pour.start_time, pour.end_time, pour.entity, pour.success_rate) == (
        "1:15",
        "1:31",
        "robot",
        0.9,
    )
    assert (pour_star.label, pour_star.composite) == ("pour", True)
    nodes = {n.id: n for n in plan.objects}
    cup = nodes[plan.units[0].outputs[0].object]
    assert cup.label == "measuring cup"
    assert cup.states == [State(label="contains", contents=["heavy cream"])]
    assert plan.units[0].outputs[0].object == plan.units[1].inputs[0].object
    assert [r.moving for r in plan.units[1].inputs] == [True, False]
    # the writer gives back the same document (ids in first-appearance order)
    assert write_foon_api_json(plan) == data
    again, _ = read_foon_json(write_foon_api_json(plan))
    assert signature(again) == signature(plan)


def foon_api_key(node) -> tuple:
    """Level 3 as foon_api holds it: states (label, related) and one ingredients list per
    object, not per state."""
    contents = sorted(c for s in node.states for c in (s.contents or ()))
    states = sorted(
        (s.label, s.related or "") for s in node.states if s.label != "contains" or s.related
    )
    return (node.label, node.instance or 0, tuple(states), tuple(contents))


def test_foon111_through_foon_api_json_keeps_every_unit():
    exact = 0
    for path in foon111_files():
        plan, _ = read_foon_text(path)
        document = json.loads(json.dumps(write_foon_api_json(plan)))
        again, diagnostics = read_foon_json(document, "x.json")
        # foon_api's JSON has no goal or dish category, and one ingredients list per object:
        # contents written on a state other than "contains" ("seasoned {salt,black pepper}"
        # in 0003) come back on a "contains" state. Everything else survives.
        assert signature(again, False, foon_api_key) == signature(plan, False, foon_api_key), path
        exact += signature(again, False) == signature(plan, False)
        assert again.metadata.extra.get("sources") == plan.metadata.extra.get("sources")
        assert not [d for d in diagnostics if d.code not in ("FK011", "FK013")], path
    # 58 of the 111 files put contents only on "contains" states: their round trip is exact
    assert exact == 58


def test_is_foon_json_tells_foon_from_plans_and_other_documents():
    plan, _ = read_foon_text(FOON / "weighted.txt")
    assert not is_foon_json(plan_to_data(plan))
    assert not is_foon_json([])
    assert not is_foon_json({"objects": []})
    assert not is_foon_json([1, 2])
    assert not is_foon_json("text")
    assert is_foon_json({"functional_units": []})
    assert is_foon_json([{"input_nodes": [], "motion_node": "cut", "output_nodes": []}])


@pytest.mark.parametrize(
    "data, expected",
    [
        ("text", [("FK017", "")]),
        ({"functional_units": "no"}, [("FK017", "/functional_units")]),
        ([1], [("FK017", "/0")]),
        (
            [
                {
                    "input_nodes": [
                        {"label": "bowl", "states": [], "ingredients": [], "container": None}
                    ],
                    "output_nodes": [],
                }
            ],
            [("FK012", "/0")],
        ),
        (
            [{"input_nodes": [{"states": []}], "motion_node": "cut", "output_nodes": "x"}],
            [
                ("FK017", "/0/input_nodes/0/label"),
                ("FK017", "/0/output_nodes"),
                ("FK014", "/0"),
                ("FK013", "/0"),
            ],
        ),
        (
            [
                {
                    "input_nodes": [
                        {
                            "label": "bowl",
                            "states": ["ok", 3],
                            "ingredients": "salt",
                            "container": 5,
                        }
                    ],
                    "motion_node": "cut",
                    "output_nodes": [
                        {"label": "bowl", "states": [], "ingredients": [], "container": None}
                    ],
                }
            ],
            [
                ("FK017", "/0/input_nodes/0/states/1"),
                ("FK017", "/0/input_nodes/0/ingredients"),
                ("FK017", "/0/input_nodes/0/container"),
            ],
        ),
        (
            {
                "functional_units": [
                    {
                        "input_nodes": [
                            {
                                "object_label": "cup",
                                "object_states": [{"state_label": "empty"}, {"state_id": 3}],
                                "object_in_motion": "maybe",
                            }
                        ],
                        "motion_node": {
                            "motion_label": "pour",
                            "start_time": "9:9s9",
                            "weight_success": "high",
                        },
                        "output_nodes": [{"object_label": "cup", "object_states": []}],
                    }
                ],
                "extra": 1,
            },
            [
                ("FK018", "/extra"),
                ("FK011", "/functional_units/0/motion_node/start_time"),
                ("FK017", "/functional_units/0/motion_node/weight_success"),
                ("FK017", "/functional_units/0/input_nodes/0/object_in_motion"),
                ("FK017", "/functional_units/0/input_nodes/0/object_states/1/state_label"),
            ],
        ),
    ],
)
def test_malformed_json_is_reported_with_pointers(data, expected):
    plan, diagnostics = read_foon_json(data, "bad.json")
    assert [(d.code, d.pointer) for d in diagnostics] == expected
    assert all(d.path == "bad.json" for d in diagnostics)
    Plan.model_validate(plan.model_dump())


def test_foon_api_ingredients_go_to_the_contains_state_or_a_new_one():
    unit = {
        "input_nodes": [
            {
                "object_label": "pot",
                "object_states": [{"state_label": "hot"}, {"state_label": "ingredients inside"}],
                "ingredients": ["rice"],
                "object_in_motion": 0,
            },
            {
                "object_label": "pan",
                "object_states": [{"state_label": "hot"}],
                "ingredients": ["oil"],
                "object_in_motion": 1,
            },
        ],
        "motion_node": {"motion_label": "stir", "start_time": None, "end_time": None},
        "output_nodes": [
            {
                "object_label": "pot",
                "object_states": [],
                "ingredients": [],
                "object_in_motion": "None",
            }
        ],
    }
    plan, diagnostics = read_foon_json({"functional_units": [unit]})
    assert diagnostics == []
    pot, pan = plan.objects[:2]
    assert pot.states == [State(label="hot"), State(label="ingredients inside", contents=["rice"])]
    assert pan.states == [State(label="hot"), State(label="contains", contents=["oil"])]
    assert [r.moving for r in plan.units[0].inputs] == [False, True]
    assert plan.actions[0].start_time is None


def test_writer_refuses_dangling_ids():
    plan, _ = read_foon_text(FOON / "weighted.txt")
    bad = plan.model_copy(update={"objects": plan.objects[1:]})
    with pytest.raises(InputError, match="o1"):
        write_foon_api_json(bad)


def test_keys_agree_with_identity_module():
    plan, _ = read_foon_json(load(FOON / "sadman3-0001-whipped_cream.json"))
    keys = [object_key(n, 3) for n in plan.objects]
    assert len(keys) == len(set(keys))
