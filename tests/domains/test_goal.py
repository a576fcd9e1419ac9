"""Domain goals: the declaration is checked, and a plan that stops short of it gets FK417."""

from __future__ import annotations

import numpy as np
import pytest

from foonkit.check.domain import check_plan_against_domain
from foonkit.check.goal import goal_diagnostics, plan_final_states, reaches_goal
from foonkit.check.load import document_from_data, load_data
from foonkit.decode.build import build_plan
from foonkit.domains import load_domain, shipped_domains
from foonkit.errors import ValidationFailed
from foonkit.schema.track import Track

LEG_STEPS = [
    "pick up leg",
    "align leg screw with table thread",
    "spin leg",
]


def validate_domain_data(data, where):
    return document_from_data({**data, "kind": "domain"}, where).diagnostics


def labelled_plan(labels: list[str], domain: str = "ikea_lack_side_table"):
    """A plan built from one 10-frame segment per label (the labels-only build)."""
    vocab = sorted(set(labels))
    n = len(labels)
    track = Track(
        video="v",
        labels=vocab,
        starts=np.arange(n) * 10,
        ends=np.arange(n) * 10 + 9,
        label_idx=np.array([vocab.index(x) for x in labels]),
    )
    d = load_domain(domain)
    return build_plan(track, d, decode_mode="none").plan, d


@pytest.mark.parametrize("name", shipped_domains())
def test_shipped_domains_declare_a_valid_goal(name):
    d = load_domain(name)
    assert d.goal, f"{name} declares no goal"
    assert validate_domain_data(d.model_dump(mode="json"), name) == []


def test_assembled_table_reaches_the_goal_without_a_warning():
    plan, d = labelled_plan(["flip table top", *LEG_STEPS * 4, "flip table"])
    final = plan_final_states(plan, d)
    assert final == {"table_top": ["upright"], "leg": ["inserted"] * 4}
    assert reaches_goal(plan, d) is True
    assert check_plan_against_domain(plan, d) == []


def test_plan_that_stops_short_names_the_parts_not_assembled():
    plan, d = labelled_plan(["flip table top", *LEG_STEPS * 3, "pick up leg"])
    assert reaches_goal(plan, d) is False
    found = check_plan_against_domain(plan, d)
    assert [x.code for x in found] == ["FK417"]
    assert not found[0].is_error
    message = found[0].message
    assert "3 of 4 leg 'inserted' or 'attached' (leg#4 is 'in hand')" in message
    assert "table_top is 'upside down'" in message


def test_untouched_instances_count_as_their_initial_state():
    plan, d = labelled_plan(["flip table top", *LEG_STEPS * 2, "flip table"])
    assert plan_final_states(plan, d)["leg"] == ["inserted", "inserted", "free", "free"]
    assert "leg#3 is 'free', leg#4 is 'free'" in goal_diagnostics(plan, d)[0].message


def test_goal_count_asks_only_for_some_instances():
    d = load_domain("ikea_kallax_drawer")
    assert d.goal["pin"].count == 1
    final = {
        "front_panel": ["right side up"],
        "side_panel": ["attached", "attached"],
        "bottom_panel": ["inserted"],
        "back_panel": ["attached"],
        "pin": ["inserted", "free", "free"],
    }
    from foonkit.check.goal import goal_shortfall, missing_instances

    assert goal_shortfall(d, final) == []
    final["pin"] = ["free"] * 3
    final["side_panel"] = ["aligned", "attached"]
    assert missing_instances(d, final) == 2


def test_domain_without_a_goal_never_warns():
    plan, d = labelled_plan(["pick up leg"])
    bare = d.model_copy(update={"goal": {}})
    assert reaches_goal(plan, bare) is None
    assert goal_diagnostics(plan, bare) == []


def test_goal_naming_unknown_class_state_or_too_many_instances_is_rejected():
    data = load_domain("ikea_lack_side_table").model_dump(mode="json")
    data["goal"] = {
        "leg": {"states": ["glued"], "count": 5},
        "shelf": {"states": ["attached"]},
    }
    found = validate_domain_data(data, "d.yaml")
    assert [x.code for x in found] == ["FK409"] * 3
    pointers = sorted(x.pointer for x in found)
    assert pointers == ["/goal/leg/count", "/goal/leg/states/0", "/goal/shelf"]
    with pytest.raises(ValidationFailed, match="goal state .glued. is not a state of .leg."):
        load_data(data, "domain", "d.yaml")
