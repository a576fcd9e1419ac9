"""Properties of diff and merge over random plans."""

from hypothesis import given, settings

from foonkit.check.load import document_from_data
from foonkit.graph.diff import diff_plans
from foonkit.graph.identity import object_key, plan_unit_keys
from foonkit.graph.merge import merge_plans
from foonkit.io.plan_json import plan_to_data, plan_to_json
from tests.strategies import plans

SETTINGS = settings(max_examples=60, deadline=None)


@SETTINGS
@given(plans())
def test_diff_of_a_plan_with_itself_is_empty(a):
    for level in (1, 2, 3):
        assert diff_plans(a, a, level=level).same


@SETTINGS
@given(plans())
def test_merge_is_idempotent(a):
    once = merge_plans([a])
    assert merge_plans([once]).units == once.units
    assert merge_plans([once]).objects == once.objects
    assert merge_plans([a, a]).units == once.units


@SETTINGS
@given(plans(), plans())
def test_merge_is_commutative_at_level_3(a, b):
    ab, ba = merge_plans([a, b]), merge_plans([b, a])
    # the same ids name the same level-3 objects (the state order of duplicates may differ)
    assert [(o.id, object_key(o)) for o in ab.objects] == [
        (o.id, object_key(o)) for o in ba.objects
    ]
    assert ab.units == ba.units
    assert sorted(plan_unit_keys(ab)) == sorted(plan_unit_keys(ba))
    assert diff_plans(ab, ba).added == [] and diff_plans(ab, ba).removed == []


@SETTINGS
@given(plans())
def test_merge_keeps_every_distinct_unit(a):
    assert set(plan_unit_keys(merge_plans([a]))) == set(plan_unit_keys(a))


@SETTINGS
@given(plans())
def test_plan_json_round_trip_is_lossless_and_canonical(a):
    doc = document_from_data(plan_to_data(a))
    back = doc.plan
    assert not [d for d in doc.diagnostics if d.code in ("FK004", "FK005")]
    assert plan_to_json(back) == plan_to_json(a)
    assert plan_unit_keys(back) == plan_unit_keys(a)
