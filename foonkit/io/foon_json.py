"""FOON JSON documents: sadman3's simplified variant and foon_api's own JSON.

Two shapes exist in the wild; ``is_foon_json`` tells them from a foonkit plan and
``read_foon_json`` reads both (each unit by its own shape, so a mixed list reads too).

sadman3 (``consolidating-task-trees/foon_subgraphs/JSON``, ``LLM/generated_trees_run1``)
    A list of units ``{"input_nodes": [obj], "motion_node": "pour", "output_nodes": [obj]}``;
    an object is ``{"label", "states": ["whole", ...], "ingredients": [...], "container"}``.
    The variant's converter moved every related object out of the states into
    ``container`` (one per object) and every ``contains {...}`` state into ``ingredients``,
    and dropped the relation word (``in``, ``on``, ``with``, ...). Read back as states:
    each string -> ``State(label)``; ingredients -> ``State("contains", contents=...)``;
    container -> ``State("in", related=container)`` (the variant's meaning of "container";
    the original word cannot be recovered). There are no motion flags, times or goals.
    LLM-generated trees carry stray keys (``"bowl": null``) and miss keys: each is a
    warning (FK018) and the rest of the object is read.

foon_api (``FOON_classes.py::getFunctionalUnit_JSON``, ``FOON_parser.py`` JSON output)
    ``{"functional_units": [unit], "source": [url, ...]}``; a unit is ``{"input_nodes",
    "motion_node", "output_nodes"}`` with objects ``{"object_id", "object_label",
    "object_states": [{"state_id", "state_label", "relative_object"?}], "ingredients",
    "object_in_motion": "0" | "1", "has_portions"}`` and the motion ``{"motion_id",
    "motion_label", "start_time", "end_time", "robot_type"?, "weight_success"?}``.
    foon_api keeps one ingredients list per object; it is read onto the object's first state
    whose label contains ``contains`` or ``ingredients`` (foon_api's own rule for writing
    ``{...}``), or onto a new ``contains`` state if there is none. Ids are not kept.

Both: nodes are shared within the document at FOON level 3, ids ``o1..``, ``a1..``, ``u1..``
in first-appearance order, exactly as the text reader does (``foonkit.io.foon_text``).
Malformed parts are FK017 errors with a JSON pointer and are skipped; a unit without a
motion is skipped (FK012), one without inputs or outputs kept (FK014 / FK013).
"""

from __future__ import annotations

import math

from ..diagnostics import Diagnostic, json_pointer
from ..schema import Plan
from .collector import gc_paused
from .foon_text import (
    FoonBuilder,
    _RawObject,
    _Unit,
    is_regular_time,
    split_composite,
    split_instance,
)

_UNIT_KEYS = {"input_nodes", "motion_node", "output_nodes"}
_SADMAN_OBJECT_KEYS = ("label", "states", "ingredients", "container")
_API_OBJECT_KEYS = {
    "object_id",
    "object_label",
    "object_states",
    "ingredients",
    "object_in_motion",
    "has_portions",
}
_API_STATE_KEYS = {"state_id", "state_label", "relative_object"}
_API_MOTION_KEYS = {
    "motion_id",
    "motion_label",
    "start_time",
    "end_time",
    "robot_type",
    "weight_success",
}


def is_foon_json(data: object) -> bool:
    """True for a sadman3 unit list or a foon_api ``{"functional_units": [...]}`` document.

    A foonkit plan (it has ``schema_version``) is not; an empty list is not (nothing tells).
    """
    if isinstance(data, dict):
        return isinstance(data.get("functional_units"), list) and "schema_version" not in data
    if isinstance(data, list) and data:
        first = data[0]
        return isinstance(first, dict) and bool(_UNIT_KEYS & set(first))
    return False


class _JsonReader(FoonBuilder):
    def warn_keys(self, obj: dict, known, where: list) -> None:
        for key in obj:
            if key not in known:
                self.report(
                    "FK018",
                    None,
                    f"unknown key {key!r} (expected one of {', '.join(sorted(known))}); ignored",
                    json_pointer([*where, key]),
                )

    def error(self, where: list, message: str) -> None:
        self.report("FK017", None, message, json_pointer(where))

    def read(self, data: object) -> None:
        if isinstance(data, dict):
            self.extra["foon_json"] = "foon_api"
            units = data.get("functional_units")
            if not isinstance(units, list):
                self.error(["functional_units"], f"expected a list of units, found {_kind(units)}")
                return
            self.warn_keys(data, {"functional_units", "source"}, [])
            source = data.get("source")
            if isinstance(source, str):
                source = [source]
            if isinstance(source, list):
                self.sources = [s for s in source if isinstance(s, str) and s]
            elif source is not None:
                self.error(["source"], f"expected a list of URLs, found {_kind(source)}; ignored")
            base: list = ["functional_units"]
        elif isinstance(data, list):
            units, base = data, []
        else:
            self.error(
                [],
                f"expected a FOON JSON list of units or a foon_api document, found {_kind(data)}",
            )
            return
        shapes = set()
        for i, unit in enumerate(units):
            where = [*base, i]
            if not isinstance(unit, dict):
                self.error(where, f"expected a unit object, found {_kind(unit)}; skipped")
                continue
            self.warn_keys(unit, _UNIT_KEYS, where)
            raw = _Unit(0)
            motion = unit.get("motion_node")
            if isinstance(motion, dict):
                shapes.add("foon_api")
                raw.motion = self.api_motion(motion, [*where, "motion_node"])
            elif isinstance(motion, str) and motion.strip():
                shapes.add("sadman3")
                label, composite = split_composite(motion.strip())
                raw.motion = {"label": label or "?", "composite": composite}
            elif motion is not None:
                self.error(
                    [*where, "motion_node"],
                    f"expected a motion label or object, found {_kind(motion)}",
                )
            for side, target in (("input_nodes", raw.inputs), ("output_nodes", raw.outputs)):
                nodes = unit.get(side)
                if nodes is None:
                    self.error(
                        [*where, side], f"missing {side!r} (expected a list of objects); read as []"
                    )
                    continue
                if not isinstance(nodes, list):
                    self.error(
                        [*where, side],
                        f"expected a list of objects, found {_kind(nodes)}; read as []",
                    )
                    continue
                for j, node in enumerate(nodes):
                    obj = self.object(node, [*where, side, j])
                    if obj is not None:
                        target.append(obj)
            self.close(raw, pointer=json_pointer(where), what=f"unit {i}")
        if base == [] and shapes:
            self.extra["foon_json"] = "+".join(sorted(shapes))

    def object(self, node: object, where: list) -> _RawObject | None:
        if not isinstance(node, dict):
            self.error(where, f"expected an object node, found {_kind(node)}; skipped")
            return None
        if "object_label" in node or "object_states" in node:
            return self.api_object(node, where)
        return self.sadman_object(node, where)

    def label(self, node: dict, key: str, where: list) -> str | None:
        label = node.get(key)
        if not isinstance(label, str) or not label.strip():
            self.error(
                [*where, key], f"expected a non-empty label, found {_kind(label)}; object skipped"
            )
            return None
        return label.strip()

    def strings(self, node: dict, key: str, where: list, missing_ok: bool = False) -> list[str]:
        if key not in node:
            if not missing_ok:
                self.report(
                    "FK018", None, f"missing key {key!r}; read as []", json_pointer([*where, key])
                )
            return []
        values = node[key]
        if values is None:
            return []
        if not isinstance(values, list):
            self.error(
                [*where, key], f"expected a list of strings, found {_kind(values)}; read as []"
            )
            return []
        out = []
        for k, v in enumerate(values):
            if isinstance(v, str) and v.strip():
                out.append(v.strip())
            else:
                self.error(
                    [*where, key, k], f"expected a non-empty string, found {_kind(v)}; skipped"
                )
        return out

    def sadman_object(self, node: dict, where: list) -> _RawObject | None:
        label = self.label(node, "label", where)
        if label is None:
            return None
        self.warn_keys(node, _SADMAN_OBJECT_KEYS, where)
        label, instance = split_instance(label)
        obj = _RawObject(label, instance, False, False, None, None)
        obj.states = [(s, None, None) for s in self.strings(node, "states", where)]
        ingredients = self.strings(node, "ingredients", where)
        if ingredients:
            obj.states.append(("contains", None, tuple(ingredients)))
        if "container" not in node:
            self.report(
                "FK018",
                None,
                "missing key 'container'; read as null",
                json_pointer([*where, "container"]),
            )
        container = node.get("container")
        if isinstance(container, str) and container.strip():
            obj.states.append(("in", container.strip(), None))
        elif container is not None and container != "":
            self.error(
                [*where, "container"],
                f"expected a label or null, found {_kind(container)}; ignored",
            )
        return obj

    def api_object(self, node: dict, where: list) -> _RawObject | None:
        label = self.label(node, "object_label", where)
        if label is None:
            return None
        self.warn_keys(node, _API_OBJECT_KEYS, where)
        label, instance = split_instance(label)
        moving = _flag(node.get("object_in_motion"))
        if moving is None:
            self.error(
                [*where, "object_in_motion"],
                f"expected 0 or 1, found {node.get('object_in_motion')!r}; read as 0",
            )
            moving = False
        obj = _RawObject(label, instance, moving, False, None, None)
        states = node.get("object_states", [])
        if not isinstance(states, list):
            self.error(
                [*where, "object_states"],
                f"expected a list of states, found {_kind(states)}; read as []",
            )
            states = []
        for k, state in enumerate(states):
            sw = [*where, "object_states", k]
            if not isinstance(state, dict):
                self.error(sw, f"expected a state object, found {_kind(state)}; skipped")
                continue
            self.warn_keys(state, _API_STATE_KEYS, sw)
            slabel = state.get("state_label")
            if not isinstance(slabel, str) or not slabel.strip():
                self.error(
                    [*sw, "state_label"],
                    f"expected a non-empty label, found {_kind(slabel)}; state skipped",
                )
                continue
            related = state.get("relative_object")
            if related is not None and not isinstance(related, str):
                self.error(
                    [*sw, "relative_object"], f"expected a label, found {_kind(related)}; ignored"
                )
                related = None
            obj.states.append((slabel.strip(), (related or "").strip() or None, None))
        ingredients = self.strings(node, "ingredients", where, missing_ok=True)
        if ingredients:
            for k, s in enumerate(obj.states):
                if "contains" in s[0] or "ingredients" in s[0]:
                    obj.states[k] = (s[0], s[1], tuple(ingredients))
                    break
            else:
                obj.states.append(("contains", None, tuple(ingredients)))
        return obj

    def api_motion(self, motion: dict, where: list) -> dict | None:
        label = motion.get("motion_label")
        if not isinstance(label, str) or not label.strip():
            self.error(
                [*where, "motion_label"], f"expected a non-empty label, found {_kind(label)}"
            )
            return None
        self.warn_keys(motion, _API_MOTION_KEYS, where)
        label, composite = split_composite(label.strip())
        out: dict = {"label": label or "?", "composite": composite}
        for key in ("start_time", "end_time"):
            value = motion.get(key)
            if isinstance(value, bool) or not isinstance(value, (str, int, float, type(None))):
                self.error([*where, key], f"expected a time, found {_kind(value)}; ignored")
                value = None
            if isinstance(value, (int, float)):
                value = str(value)
            if isinstance(value, str):
                value = value.strip() or None
                if value is not None and not is_regular_time(value):
                    self.report(
                        "FK011",
                        None,
                        f"expected a time (Assumed, m:ss, m:ss:cc, h:mm:ss or seconds), found "
                        f"{value[:30]!r}; kept as written",
                        json_pointer([*where, key]),
                    )
            out[key] = value
        entity = motion.get("robot_type")
        if entity is not None and not isinstance(entity, str):
            self.error([*where, "robot_type"], f"expected a string, found {_kind(entity)}; ignored")
            entity = None
        out["entity"] = entity or None
        rate = motion.get("weight_success")
        if rate is not None:
            try:
                if isinstance(rate, bool):
                    raise ValueError
                rate = float(rate)
                if not math.isfinite(rate):
                    raise ValueError
            except (TypeError, ValueError):
                self.error(
                    [*where, "weight_success"], f"expected a number, found {rate!r}; ignored"
                )
                rate = None
        out["success_rate"] = rate
        return out


def _flag(value: object) -> bool | None:
    if value in (None, "None", "", 0, "0", False, "False"):
        return False
    if value in (1, "1", True, "True"):
        return True
    return None


def _kind(value: object) -> str:
    if value is None:
        return "null"
    if isinstance(value, str):
        return repr(value[:40])
    return {dict: "an object", list: "a list", bool: "a boolean"}.get(type(value), repr(value)[:40])


def read_foon_json(data: object, path: str = "") -> tuple[Plan, list[Diagnostic]]:
    """Read a parsed FOON JSON document (either variant); never raises on content.

    ``metadata.extra["foon_json"]`` says which variant was read (``sadman3``, ``foon_api``).
    """
    with gc_paused():
        reader = _JsonReader(path)
        reader.read(data)
        if not reader.units and not any(d.is_error for d in reader.diagnostics):
            reader.report("FK019", None, "expected FOON functional units, found none")
        return reader.plan(), reader.diagnostics


def write_foon_api_json(plan: Plan) -> dict:
    """foon_api's JSON for ``plan`` (``{"functional_units": [...], "source": [...]}``).

    Ids are numbered per label in first-appearance order (from 0), as in the text writer.
    Contents go to the object's ``ingredients`` (foon_api holds one list per object: the
    contents of all its states, in order; reading puts them on the ``contains`` state).
    Not representable and left out: goal, category,
    node ids, roles, spans, confidences, poses, params. Times that are None are written as
    null (foon_api itself writes "Assumed"). Dangling ids raise ``InputError``.
    """
    from ..errors import InputError

    objects = {node.id: node for node in plan.objects}
    actions = {node.id: node for node in plan.actions}
    object_ids: dict[str, int] = {}
    state_ids: dict[str, int] = {}
    motion_ids: dict[str, int] = {}

    def obj(ref, where: str) -> dict:
        node = objects.get(ref.object)
        if node is None:
            raise InputError(f"names no object node: {ref.object!r}", where=where)
        label = node.label if node.instance is None else f"{node.label}#{node.instance}"
        states, ingredients = [], None
        for s in node.states:
            entry = {
                "state_id": state_ids.setdefault(s.label, len(state_ids)),
                "state_label": s.label,
            }
            if s.related is not None:
                entry["relative_object"] = s.related
            states.append(entry)
            if s.contents is not None:
                ingredients = (ingredients or []) + list(s.contents)
        return {
            "object_id": object_ids.setdefault(label, len(object_ids)),
            "object_label": label,
            "object_states": states,
            "ingredients": ingredients or [],
            "object_in_motion": "1" if ref.moving else "0",
            "has_portions": "False",
        }

    units = []
    for u, unit in enumerate(plan.units):
        action = actions.get(unit.action)
        if action is None:
            raise InputError(f"names no action node: {unit.action!r}", where=f"/units/{u}/action")
        inputs = [obj(r, f"/units/{u}/inputs/{k}/object") for k, r in enumerate(unit.inputs)]
        motion = {
            "motion_id": motion_ids.setdefault(action.label, len(motion_ids)),
            "motion_label": action.label + ("*" if action.composite else ""),
            "start_time": action.start_time,
            "end_time": action.end_time,
        }
        if action.entity is not None:
            motion["robot_type"] = action.entity
        if action.success_rate is not None:
            motion["weight_success"] = action.success_rate
        outputs = [obj(r, f"/units/{u}/outputs/{k}/object") for k, r in enumerate(unit.outputs)]
        units.append({"input_nodes": inputs, "motion_node": motion, "output_nodes": outputs})
    document: dict = {"functional_units": units}
    sources = (plan.metadata.extra or {}).get("sources")
    if sources:
        document["source"] = list(sources)
    return document
