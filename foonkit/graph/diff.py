"""Plan diff: which units one plan adds, removes or changes relative to another.

Units are matched by their identity key at a FOON level (``graph.identity``); when a key occurs
several times, a unit pairs with the one of the same id, else with the first left in plan order.
A matched pair is *changed* when anything beyond the key differs: the full level-3 objects,
motion flags, goal marks, categories, poses and attrs of the objects, or the action's span,
times, confidence, success rate, roles or params. Numbers are compared within
``TOLERANCE`` (a pose read back from a recording is not bit-identical).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from .identity import check_level, object_key, object_name

if TYPE_CHECKING:  # the command line reads TOLERANCE at start-up: no models needed for that
    from ..schema import FunctionalUnit, Plan

FORMAT_VERSION = 1
#: Numbers (poses, confidences, params) closer than this count as equal; q and -q are one
#: rotation. 1e-4 is 0.1 mm in position: below what a recogniser or a JSON round trip changes.
TOLERANCE = 1e-4
ACTION_FIELDS = (
    "span",
    "start_time",
    "end_time",
    "confidence",
    "success_rate",
    "entity",
    "composite",
    "params",
)


@dataclass
class UnitChange:
    a: str
    b: str
    text: str
    changes: list[tuple[str, object, object]]


@dataclass
class PlanDiff:
    level: int
    added: list[tuple[str, str]] = field(default_factory=list)  # (unit id in B, text)
    removed: list[tuple[str, str]] = field(default_factory=list)  # (unit id in A, text)
    changed: list[UnitChange] = field(default_factory=list)

    @property
    def same(self) -> bool:
        return not (self.added or self.removed or self.changed)

    def summary(self) -> str:
        if self.same:
            return "No changes."
        return f"{len(self.added)} added, {len(self.removed)} removed, {len(self.changed)} changed."

    def render(self) -> str:
        lines = [f"+ {uid}: {text}" for uid, text in self.added]
        lines += [f"- {uid}: {text}" for uid, text in self.removed]
        for change in self.changed:
            ids = change.a if change.a == change.b else f"{change.a} -> {change.b}"
            lines.append(f"~ {ids}: {change.text}")
            lines += [
                f"    {name}: {_show(old)} -> {_show(new)}" for name, old, new in change.changes
            ]
        return "\n".join([*lines, self.summary()]) + "\n"

    def to_json(self) -> dict:
        return {
            "format_version": FORMAT_VERSION,
            "level": self.level,
            "added": [{"unit": u, "text": t} for u, t in self.added],
            "removed": [{"unit": u, "text": t} for u, t in self.removed],
            "changed": [
                {
                    "a": c.a,
                    "b": c.b,
                    "text": c.text,
                    "changes": [
                        {"field": n, "old": _jsonable(o), "new": _jsonable(v)}
                        for n, o, v in c.changes
                    ],
                }
                for c in self.changed
            ],
            "summary": self.summary(),
        }


def _jsonable(value):
    if hasattr(value, "model_dump"):
        return value.model_dump(mode="json")
    return value


def _show(value) -> str:
    """A value as a person reads it: spans as frame ranges, poses as position and quaternion,
    numbers rounded, mappings as ``key: value`` pairs."""
    if value is None:
        return "(none)"
    if hasattr(value, "model_dump"):
        value = value.model_dump(mode="json")
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, dict):
        if value.keys() == {"start", "end"}:
            return f"frames {value['start']}-{value['end']}"
        if "position" in value and "quaternion" in value:
            pos = ", ".join(f"{v:.4f}" for v in value["position"])
            quat = ", ".join(f"{v:.4f}" for v in value["quaternion"])
            return f"({pos}) m, q ({quat}) in {value.get('frame', 'world')}"
        return "{" + ", ".join(f"{k}: {_show(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_show(v) for v in value) + "]"
    return str(value)


class _Side:
    """Lookups for one plan."""

    def __init__(self, plan: Plan, level: int, structure: bool = False) -> None:
        self.structure = structure
        self.objects = {n.id: n for n in plan.objects}
        self.actions = {a.id: a for a in plan.actions}
        self.keys = {n.id: object_key(n, level) for n in plan.objects}
        self.full = {n.id: object_key(n, 3) for n in plan.objects}

    def ref_key(self, oid: str, table) -> tuple:
        return table.get(oid, ("?", oid))

    def unit_key(self, unit: FunctionalUnit) -> tuple:
        action = self.actions.get(unit.action)
        return (
            tuple(sorted({self.ref_key(r.object, self.keys) for r in unit.inputs})),
            action.label if action else "?",
            tuple(sorted({self.ref_key(r.object, self.keys) for r in unit.outputs})),
        )

    def text(self, unit: FunctionalUnit) -> str:
        def names(refs):
            return ", ".join(
                object_name(self.objects[r.object]) if r.object in self.objects else r.object
                for r in refs
            )

        action = self.actions.get(unit.action)
        label = action.label if action else unit.action
        return f"{label}: {names(unit.inputs)} -> {names(unit.outputs)}"

    def detail(self, unit: FunctionalUnit) -> dict[str, object]:
        """Everything compared beyond the key: per side, each object's full (level-3) name,
        motion flag, goal mark, category, pose and attrs; and the action's attributes. In
        ``structure`` mode only the objects' names (labels and states) and the roles."""
        action = self.actions.get(unit.action)
        out: dict[str, object] = {}
        for side in ("inputs", "outputs"):
            refs = getattr(unit, side)
            out[side] = sorted(
                (object_name(self.objects[r.object]) if r.object in self.objects else r.object)
                + (" (moving)" if r.moving and not self.structure else "")
                for r in refs
            )
            if self.structure:
                continue
            for r in refs:
                node = self.objects.get(r.object)
                if node is None:
                    continue
                extra = {
                    "goal": node.goal or None,
                    "category": node.category,
                    "pose": node.pose,
                    "attrs": node.attrs or None,
                }
                for name, value in extra.items():
                    if value is not None:
                        out[f"{side[:-1]} {object_name(node)}: {name}"] = value
        if action is not None:
            for name in () if self.structure else ACTION_FIELDS:
                out[name] = getattr(action, name)
            out["roles"] = {
                role: self.objects[oid].name if oid in self.objects else oid
                for role, oid in action.roles.items()
            }
        return out


def same_value(a, b, tol: float = TOLERANCE) -> bool:
    """Equality with numbers compared within ``tol`` and quaternions up to sign."""
    if hasattr(a, "model_dump"):
        a = a.model_dump(mode="json")
    if hasattr(b, "model_dump"):
        b = b.model_dump(mode="json")
    if isinstance(a, bool) or isinstance(b, bool):
        return type(a) is type(b) and a == b
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return abs(a - b) <= tol
    if isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            return False
        if "quaternion" in a and _numbers(a["quaternion"]) and _numbers(b["quaternion"]):
            flipped = {**b, "quaternion": [-q for q in b["quaternion"]]}
            return all(same_value(a[k], b[k], tol) for k in a) or all(
                same_value(a[k], flipped[k], tol) for k in a
            )
        return all(same_value(a[k], b[k], tol) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(same_value(x, y, tol) for x, y in zip(a, b, strict=True))
    return a == b


def _numbers(values) -> bool:
    return isinstance(values, (list, tuple)) and all(isinstance(v, (int, float)) for v in values)


def diff_plans(
    a: Plan, b: Plan, level: int = 3, tolerance: float = TOLERANCE, structure: bool = False
) -> PlanDiff:
    """What changes from plan ``a`` to plan ``b`` at identity ``level``; numbers within
    ``tolerance`` are the same. ``structure``: compare labels, roles and states only."""
    check_level(level)
    side_a, side_b = _Side(a, level, structure), _Side(b, level, structure)
    pending: dict[tuple, list[FunctionalUnit]] = {}
    for unit in b.units:
        pending.setdefault(side_b.unit_key(unit), []).append(unit)
    result = PlanDiff(level=level)
    for unit in a.units:
        matches = pending.get(side_a.unit_key(unit))
        if not matches:
            result.removed.append((unit.id, side_a.text(unit)))
            continue
        # a repeated unit pairs with its namesake first (units reordered are not changed)
        same_id = next((i for i, m in enumerate(matches) if m.id == unit.id), 0)
        other = matches.pop(same_id)
        old, new = side_a.detail(unit), side_b.detail(other)
        changes = [
            (k, old.get(k), new.get(k))
            for k in sorted(old.keys() | new.keys())
            if not same_value(old.get(k), new.get(k), tolerance)
        ]
        if changes:
            result.changed.append(UnitChange(unit.id, other.id, side_a.text(unit), changes))
    for units in pending.values():
        for unit in units:
            result.added.append((unit.id, side_b.text(unit)))
    order_b = {u.id: i for i, u in enumerate(b.units)}
    result.added.sort(key=lambda item: order_b[item[0]])
    return result
