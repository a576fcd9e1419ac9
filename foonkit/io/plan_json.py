"""Plan JSON files: canonical writing (reading and checking them is ``foonkit.check``).

Canonical form: keys sorted, object and action nodes sorted by id (natural order: ``o2``
before ``o10``), units kept in the plan's order (it is the execution order), default values
left out, two-space indent, ``\\n`` line ends. The same plan always gives the same bytes.
"""

from __future__ import annotations

import re
from pathlib import Path

from ..schema import Plan
from .atomic import write_text_atomic
from .strict import strict_json


def natural_key(text: str) -> tuple:
    """Sort key that orders embedded numbers numerically: o2 < o10."""
    return tuple(int(part) if part.isdigit() else part for part in re.split(r"(\d+)", text))


def canonical_plan(plan: Plan) -> Plan:
    """The same plan with objects and actions sorted by natural id (units keep their order)."""
    return plan.model_copy(
        update={
            "objects": sorted(plan.objects, key=lambda n: natural_key(n.id)),
            "actions": sorted(plan.actions, key=lambda n: natural_key(n.id)),
        }
    )


def plan_to_data(plan: Plan) -> dict:
    data = canonical_plan(plan).model_dump(mode="json", exclude_defaults=True)
    return {"schema_version": plan.schema_version, "kind": plan.kind, **data}


def plan_to_json(plan: Plan) -> str:
    """Canonical JSON text of a plan. JSON has no NaN or infinity: a plan holding one is an
    ``InputError`` naming where (``validate`` reports such values as FK201 / FK205)."""
    return strict_json(plan_to_data(plan), indent=2)


def write_plan_json(plan: Plan, path: str | Path, replace: bool = True) -> None:
    write_text_atomic(path, plan_to_json(plan), replace)


def share_values(plan: Plan) -> Plan:
    """Make ``plan`` (just read from JSON) as small in memory as one the FOON reader makes
    (``foonkit.io.foon_text.FoonBuilder``): units share one ``UnitObject`` per object and
    motion flag and one list per distinct side, and models one set of given fields per
    distinct set; equal texts (labels,
    times) become one string. Values are replaced by equal ones, so the plan is unchanged;
    nothing else holds it yet. About 4.4 KB per unit become under 2 KB."""
    refs: dict[tuple[str, bool], object] = {}
    sides: dict[tuple, list] = {}  # equal sides of units: one list (as the FOON reader does)
    given: dict[frozenset, set] = {}
    texts: dict[str, str] = {}

    def share_fields(model) -> None:
        fields = model.__pydantic_fields_set__
        shared = given.setdefault(frozenset(fields), fields)
        if shared is not fields:
            object.__setattr__(model, "__pydantic_fields_set__", shared)

    for unit in plan.units:
        values = unit.__dict__
        for name in ("inputs", "outputs"):
            side = values[name]
            key = tuple((ref.object, ref.moving) for ref in side)
            known = sides.get(key)
            if known is not None:
                values[name] = known
                continue
            for k, ref in enumerate(side):
                shared = refs.setdefault((ref.object, ref.moving), ref)
                if shared is not ref:
                    side[k] = shared
            sides[key] = side
        share_fields(unit)
    for action in plan.actions:
        share_fields(action)
        values = action.__dict__
        for key in ("label", "start_time", "end_time", "entity"):
            text = values[key]
            if text is not None:
                values[key] = texts.setdefault(text, text)
    return plan


def plan_file_name(video: str) -> Path:
    """The relative file for the plan of ``video`` when a build writes many:
    ``Lack_TV_Bench/0025_black...`` -> ``Lack_TV_Bench/0025_black....json``, keeping only safe
    path parts (no empty, ``.`` or ``..`` parts)."""
    parts = [p for p in video.replace("\\", "/").split("/") if p not in ("", ".", "..")]
    return Path(*parts).with_name(parts[-1] + ".json") if parts else Path("plan.json")
