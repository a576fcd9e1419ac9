"""Schema generation, the stale check, and fixtures run through jsonschema alone."""

import json
from pathlib import Path

import jsonschema
import pytest

from foonkit.schema import Plan
from foonkit.schema.export import schema_text

REPO = Path(__file__).resolve().parents[1]
FIXTURES = Path(__file__).parent / "fixtures"
PLAN_SCHEMA = json.loads((REPO / "schemas" / "plan.schema.json").read_text())


def test_checked_in_schemas_are_current(cli):
    res = cli("schema", "--check")
    assert res.code == 0, res


def test_schema_generation_is_deterministic():
    assert schema_text("plan", Plan) == schema_text("plan", Plan)
    assert schema_text("plan", Plan) == (REPO / "schemas" / "plan.schema.json").read_text()


def test_schema_has_versioned_id():
    assert PLAN_SCHEMA["$id"].endswith("/plan/1.0/plan.schema.json")
    assert list(PLAN_SCHEMA["$defs"]) == sorted(PLAN_SCHEMA["$defs"])


def test_stale_schema_fails_check_with_a_diff(cli, tmp_path):
    assert cli("schema", "--out", tmp_path).code == 0
    path = tmp_path / "plan.schema.json"
    path.write_text(path.read_text().replace('"title": "Plan"', '"title": "Old"'))
    res = cli("schema", "--check", "--out", tmp_path)
    assert res.code == 1
    assert '-  "title": "Old"' in res.out and '+  "title": "Plan"' in res.out
    assert "stale" in res.err


def test_missing_schema_fails_check(cli, tmp_path):
    res = cli("schema", "--check", "--out", tmp_path)
    assert res.code == 1 and "plan" in res.err


@pytest.mark.parametrize("path", sorted((FIXTURES / "valid").glob("*.json")), ids=lambda p: p.stem)
def test_valid_fixtures_pass_jsonschema(path):
    jsonschema.Draft202012Validator(PLAN_SCHEMA).validate(json.loads(path.read_text()))


@pytest.mark.parametrize(
    "path", sorted((FIXTURES / "invalid").glob("*.json")), ids=lambda p: p.stem
)
def test_invalid_fixtures_fail_jsonschema(path):
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.Draft202012Validator(PLAN_SCHEMA).validate(json.loads(path.read_text()))


@pytest.mark.parametrize(
    "path", sorted((FIXTURES / "invalid").glob("*.json")), ids=lambda p: p.stem
)
def test_invalid_fixtures_fail_validate_with_a_pointer(cli, path):
    res = cli("validate", path)
    assert res.code == 1, res
    assert f"{path}:/" in res.out and "FK004 error" in res.out
