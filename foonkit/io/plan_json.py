"""Plan JSON files: canonical writing (reading them is ``foonkit.io.plan_reader``, checking
them ``foonkit.check``).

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


def plan_file_name(video: str) -> Path:
    """The relative file for the plan of ``video`` when a build writes many:
    ``Lack_TV_Bench/0025_black...`` -> ``Lack_TV_Bench/0025_black....json``, keeping only safe
    path parts (no empty, ``.`` or ``..`` parts)."""
    parts = [p for p in video.replace("\\", "/").split("/") if p not in ("", ".", "..")]
    return Path(*parts).with_name(parts[-1] + ".json") if parts else Path("plan.json")
