"""The lean plan JSON reader (``foonkit.io.plan_reader``) against the general one it stands in
for: a plain plan gives the same model (values and given fields), any other text is left to
the general reader, so a document reads with the same diagnostics either way, and commands
write the same bytes."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path
from unittest import mock

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import foonkit.check.load as load
from bench.scale_inputs import hub_network, shared_object_network
from foonkit.check.load import read_document
from foonkit.io.plan_reader import read_plan_json
from foonkit.resources import example
from foonkit.schema.plan import FunctionalUnit
from tests.hardening.test_fuzz import mutated_bytes, mutated_tree

FIXTURES = Path(__file__).parents[1] / "fixtures"
CORPUS = Path(__file__).parents[1] / "hardening" / "corpus"


def seed_plans() -> list[Path]:
    return sorted(
        [
            *FIXTURES.glob("*/*.json"),
            *(CORPUS / "plan").glob("*.json"),
            *(CORPUS / "network").glob("*.json"),
            example("ikea/demo") / "plan.json",
        ]
    )


def general(path: Path):
    """The document as the general reader reads it (as foonkit read every plan before)."""
    with mock.patch.object(load, "read_plan_json", lambda text: None):
        return read_document(path)


def fields_given(model) -> list:
    """Every model's given fields, in order, through a plan's nodes, units and their sides."""
    out = [sorted(model.__pydantic_fields_set__)]
    for name in ("metadata", "objects", "actions", "units"):
        parts = getattr(model, name)
        for part in parts if isinstance(parts, list) else [parts]:
            out.append(sorted(part.__pydantic_fields_set__))
            for side in ("inputs", "outputs"):
                out += [sorted(r.__pydantic_fields_set__) for r in getattr(part, side, [])]
    return out


def assert_read_alike(path: Path) -> None:
    """``path`` reads the same with the lean reader and without: kind, model, diagnostics."""
    lean, before = read_document(path), general(path)
    assert (lean.kind, repr(lean.model)) == (before.kind, repr(before.model))  # NaN != NaN
    assert [d.render() for d in lean.diagnostics] == [d.render() for d in before.diagnostics]


def network_file(tmp_path: Path, cli, units: int = 400) -> Path:
    foon = tmp_path / "network.txt"
    foon.write_text(shared_object_network(units))
    assert cli("convert", foon, "-o", tmp_path / "network.json").code == 0
    return tmp_path / "network.json"


@pytest.mark.parametrize("path", seed_plans(), ids=lambda p: f"{p.parent.name}/{p.name}")
def test_every_bundled_plan_reads_as_before(path):
    """Valid, structurally broken and semantically broken plans alike."""
    assert_read_alike(path)
    if path.parent.name == "invalid":  # left to the general reader, which says where and why
        assert read_plan_json(path.read_text()) is None


def test_plain_plans_give_the_same_models_with_the_same_given_fields(tmp_path, cli):
    paths = [network_file(tmp_path, cli), example("ikea/demo") / "plan.json"]
    paths += [FIXTURES / "valid" / "pour_water.json", FIXTURES / "semantic" / "nan_pose.json"]
    hub = tmp_path / "hub.json"
    hub.write_text(json.dumps(hub_network(50)))
    for path in [*paths, hub]:
        lean = read_plan_json(path.read_text())
        assert lean is not None, path
        before = general(path).model
        assert repr(lean) == repr(before), path
        assert fields_given(lean) == fields_given(before)


def test_units_share_their_sides_and_objects(tmp_path, cli):
    plan = read_plan_json(network_file(tmp_path, cli).read_text())
    sides = {id(side) for unit in plan.units for side in (unit.inputs, unit.outputs)}
    refs = {id(ref) for unit in plan.units for ref in (*unit.inputs, *unit.outputs)}
    assert len(sides) <= len(plan.units) / 2  # here a unit takes and gives the same objects
    assert len(refs) <= 2 * len(plan.objects)  # one per object and motion flag


#: Texts the lean reader must leave to the general reader, each a plan unit or document
#: that is wrong in a way only strict JSON or the model sees, or that it does not read itself.
UNIT = '{"action": "a1", "id": "u1", "inputs": [{"object": "o1"}], "outputs": [{"object": "o1"}]}'
ACTION = '{"id": "a1", "label": "pour"}'
OBJECT = '{"id": "o1", "label": "water"}'


def plan_text(unit: str = UNIT, action: str = ACTION, obj: str = OBJECT, top: str = "") -> str:
    return (
        f'{{"actions": [{action}], "kind": "plan", "objects": [{obj}], "schema_version": "1.0",'
        f' "units": [{unit}]{top}}}'
    )


def in_unit(old: str, new: str) -> str:
    return plan_text(UNIT.replace(old, new))


def in_action(fields: str) -> str:
    return plan_text(action=ACTION[:-1] + fields + "}")


def in_object(fields: str) -> str:
    return plan_text(obj=OBJECT[:-1] + fields + "}")


POSE = '"position": [0, 0, 0], "quaternion": [0, 0, 0, 1]'
DEEP = '{"p": ' + "[" * 150 + "]" * 150 + "}"
DEEPER = '{"p": ' + "[" * 250 + "]" * 250 + "}"
IDS = '"action": "a1", "id": "u1"'
SIDE = '{"object": "o1"}'

HOSTILE_TEXTS = {
    "plain": plan_text(),
    "unit keys in another order": in_unit(IDS, '"id": "u1", "action": "a1"'),
    "moving true": in_unit('"o1"}]}', '"o1", "moving": true}]}'),
    "moving 1": in_unit('"o1"}]}', '"o1", "moving": 1}]}'),
    "moving 1.0": in_unit('"o1"}]}', '"o1", "moving": 1.0}]}'),
    "moving as text": in_unit('"o1"}]}', '"o1", "moving": "true"}]}'),
    "moving false before the object": in_unit(SIDE + "]}", '{"moving": false, "object": "o1"}]}'),
    "moving null": in_unit('"o1"}]}', '"o1", "moving": null}]}'),
    "an escaped object id": in_unit('"object": "o1"}]}', '"object": "o\\u0031"}]}'),
    "spaces before colons": plan_text(UNIT.replace('":', '" :')),
    "a key twice in a unit": in_unit('"id": "u1"', '"id": "u1", "id": "u2"'),
    "a key twice in a side": in_unit(SIDE + "]}", '{"object": "o1", "object": "o2"}]}'),
    "a key twice in an action": in_action(', "label": "mix"'),
    "a key twice at the top": plan_text(top=', "kind": "network"'),
    "an escaped id": in_unit('"id": "u1"', '"id": "u\\u0031"'),
    "a bracket in an id": in_unit('"object": "o1"}]', '"object": "o]1"}]'),
    "an empty id": in_unit('"id": "u1"', '"id": ""'),
    "an id that is a number": in_unit('"id": "u1"', '"id": 1'),
    "an object in a side": in_unit('"object": "o1"}]}', '"object": {"o": 1}}]}'),
    "a side that is not a list": in_unit('"outputs": [' + SIDE + "]", '"outputs": {}'),
    "an extra key in a unit": in_unit('"id": "u1"', '"id": "u1", "x": 1'),
    "NaN confidence": in_action(', "confidence": NaN'),
    "Infinity success rate": in_action(', "success_rate": -Infinity'),
    "an integer beyond 2^53": in_action(', "params": {"n": 1152921504606846976}'),
    "a lone surrogate in params": in_action(', "params": {"n": "\\ud800"}'),
    "a lone surrogate in a label": plan_text(action='{"id": "a1", "label": "po\\udfffur"}'),
    "a surrogate pair in a label": plan_text(action='{"id": "a1", "label": "\\ud83d\\ude00"}'),
    "params 150 deep": in_action(', "params": ' + DEEP),
    "params 250 deep": in_action(', "params": ' + DEEPER),
    "a pose as lists": in_object(', "pose": {' + POSE + "}"),
    "a short pose": in_object(', "pose": {' + POSE.replace("[0, 0, 0]", "[0, 0]") + "}"),
    "a span of floats": in_action(', "span": {"start": 1.0, "end": 2}'),
    "a trailing comma in units": plan_text(UNIT + ","),
    "a missing comma between units": plan_text(UNIT + " " + UNIT),
    "a missing comma at the top": plan_text().replace('"kind": "plan",', '"kind": "plan"'),
    "a comma after the brace": "{," + plan_text()[1:],
    "text after the document": plan_text() + " x",
    "two documents": plan_text() + plan_text(),
    "an unknown top-level key": plan_text(top=', "extra": 1'),
    "another kind with units": plan_text().replace('"kind": "plan"', '"kind": "detections"'),
    "no kind": plan_text().replace('"kind": "plan", ', ""),
    "a network": plan_text().replace('"kind": "plan"', '"kind": "network"'),
    "units not a list": plan_text().replace(f"[{UNIT}]", UNIT),
    "a unit that is a list": plan_text("[]"),
    "no units": plan_text().replace(f', "units": [{UNIT}]', ""),
    "empty lists": '{"actions": [], "objects": [], "units": []}',
    "an empty object": "{}",
    "a list": "[]",
    "spaces, tabs and CRLF everywhere": plan_text().replace(" ", " \t\r\n "),
    "a BOM": "\ufeff" + plan_text(),
    "a unit without outputs": in_unit("[" + SIDE + "]}", "[]}"),
    "a unit naming no object": in_unit('"object": "o1"}]}', '"object": "o9"}]}'),
}


@pytest.mark.parametrize("name", sorted(HOSTILE_TEXTS))
def test_a_hostile_plan_reads_as_before(name, tmp_path):
    path = tmp_path / "plan.json"
    path.write_text(HOSTILE_TEXTS[name], encoding="utf-8")
    assert_read_alike(path)


def test_the_lean_reader_takes_plain_plans_only():
    taken = {name for name, text in HOSTILE_TEXTS.items() if read_plan_json(text) is not None}
    assert taken == {
        "plain",
        "unit keys in another order",
        "moving true",
        "moving false before the object",
        "an escaped object id",
        "spaces before colons",
        "an escaped id",
        "a bracket in an id",
        "NaN confidence",  # valid structure: FK205 is the plan checker's
        "Infinity success rate",
        "a pose as lists",
        "no kind",
        "a network",
        "no units",
        "empty lists",
        "spaces, tabs and CRLF everywhere",
        "a unit without outputs",
        "a unit naming no object",
    }


@settings(
    max_examples=60,
    derandomize=True,
    deadline=10_000,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(st.sampled_from(seed_plans()), st.booleans(), st.data())
def test_mutated_plans_read_as_before(seed, as_tree, data):
    """The fuzz suite's mutations of every bundled plan: values of another type, NaN, huge or
    deep values, keys removed, added or given twice; bytes flipped, cut or repeated."""
    raw = seed.read_bytes()
    if as_tree:
        text = json.dumps(data.draw(mutated_tree(json.loads(raw))), allow_nan=True, indent=1)
        mutated = text.encode()
    else:
        mutated = data.draw(mutated_bytes(raw))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / seed.name
        path.write_bytes(mutated)
        assert_read_alike(path)


def test_the_unit_pattern_matches_the_unit_model():
    """``_UNIT`` and ``made_unit`` stand in for validating ``FunctionalUnit``: they assume its
    fields, types and bounds as they are here. A change to the model must change them too."""

    def shape(schema: dict) -> dict:
        return {
            "required": schema["required"],
            "extra": schema["additionalProperties"],
            "fields": {
                name: {k: v for k, v in spec.items() if k not in ("title", "description")}
                for name, spec in schema["properties"].items()
            },
        }

    schema = FunctionalUnit.model_json_schema()
    assert shape(schema) == {
        "required": ["id", "inputs", "action", "outputs"],
        "extra": False,
        "fields": {
            "id": {"minLength": 1, "type": "string"},
            "inputs": {"items": {"$ref": "#/$defs/UnitObject"}, "type": "array"},
            "action": {"minLength": 1, "type": "string"},
            "outputs": {"items": {"$ref": "#/$defs/UnitObject"}, "type": "array"},
        },
    }


def test_commands_write_the_same_bytes_either_way(tmp_path, cli, monkeypatch):
    """``validate --format json``, ``info``, ``convert`` to JSON and FOON text: the same output
    with the lean reader and without it (the general reader for every plan, as before)."""
    plans = [network_file(tmp_path, cli), example("ikea/demo") / "plan.json"]
    plans += [FIXTURES / "semantic" / "unit_without_outputs.json"]

    def outputs(tag: str) -> list:
        out = []
        for k, plan in enumerate(plans):
            for args in (["validate", "--format", "json", plan], ["info", plan]):
                res = cli(*args)
                out.append((res.code, res.out, res.err))
            for suffix in (".json", ".txt"):
                target = tmp_path / f"{tag}{k}{suffix}"
                res = cli("convert", plan, "-o", target)
                out.append((res.code, target.read_bytes() if target.exists() else None))
        return out

    lean = outputs("lean")
    monkeypatch.setattr(load, "read_plan_json", lambda text: None)
    assert outputs("general") == lean
