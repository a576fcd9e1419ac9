"""Reading plan JSON lean and fast: a large network one element at a time, its values shared.

Validated as one ``model_validate_json`` call, a network is built whole before any of its
units can share values: 7 KB a unit at peak (4.8 GB for 678,700 units), where the FOON text
reader needs under 2 KB. ``read_plan_json`` decodes the top-level object itself and the
elements of ``objects``, ``actions`` and ``units`` one at a time, validates them in small
batches and lets equal values be shared as they come (``ValueSharer``), so the file's data
never exists at once as Python objects.

It reads *plain* plan documents only: strict JSON within foonkit's bounds, no key given
twice, every field valid. For any other text it returns None, and the caller checks the
document the general way (``foonkit.check.structure``), which finds and locates every
problem. A plain document gives the same model either way, by these rules:

* Actions (and units not written as below) are validated from their decoded data, strictly:
  for their fields (text, numbers, booleans, lists, objects) that accepts exactly what strict
  validation of their JSON text accepts, with the same values. Text holding a JSON escape of
  a UTF-16 surrogate is left to the general reader: Python's decoder makes text of a lone one,
  which JSON validation refuses.
* Objects are validated from their JSON text, since a pose's tuples are JSON arrays but not
  Python lists (objects are few: 199 in MPII's 13,574 units).
* A unit as foonkit writes it, ``{"action": ID, "id": ID, "inputs": SIDE, "outputs": SIDE}``
  (keys in this order, ids non-empty JSON strings without escapes, so their text is their
  value), is matched as a whole by one pattern (``_UNIT``) and made without pydantic
  (``foonkit.io.foon_text.made_unit``). Each distinct side text is read once: matched by
  ``_SIDE`` when written as foonkit writes sides, else decoded and validated as a list of
  ``UnitObject``; a side text that is not a whole JSON array leaves the document to the
  general reader. Most of a network is units, and this is what makes a JSON plan read as fast
  as FOON text.
* Values nested deeper than ``_SHALLOW`` are left to the general reader, which applies
  ``MAX_DEPTH`` to the document as a whole.
"""

from __future__ import annotations

import functools
import re

from pydantic import TypeAdapter

from ..schema.plan import ActionNode, FunctionalUnit, ObjectNode, Plan, UnitObject
from .foon_text import made_unit
from .jsonfile import OutOfBounds, bounded_decoder, json_depth
from .limits import MAX_DEPTH


class ValueSharer:
    """Makes plan parts read from JSON share equal values, as the FOON text reader's parts do
    (``foonkit.io.foon_text.FoonBuilder``): units one ``UnitObject`` per object and motion
    flag and one list per distinct side, models one set of given fields per distinct set,
    action nodes one string per repeated text (labels, times). Values are replaced by equal
    ones, so nothing read changes (nothing else holds the parts yet), and a unit takes under
    2 KB instead of about 4.4 KB."""

    def __init__(self) -> None:
        self.refs: dict[tuple[str, bool], UnitObject] = {}
        self.sides: dict[tuple, list[UnitObject]] = {}
        self.given: dict[frozenset, set] = {}
        self.texts: dict[str, str] = {}

    def side(self, side: list[UnitObject]) -> list[UnitObject]:
        """The one list of the sides equal to ``side``, holding shared ``UnitObject`` s."""
        key = tuple([(ref.object, ref.moving) for ref in side])
        known = self.sides.get(key)
        if known is not None:
            return known
        for k, ref in enumerate(side):
            shared = self.refs.setdefault((ref.object, ref.moving), ref)
            if shared is not ref:
                side[k] = shared
        self.sides[key] = side
        return side

    def ref(self, object_id: str, flag: str) -> UnitObject:
        """The shared ``UnitObject`` of ``object_id`` with the motion flag written as ``flag``
        ("true", "false", or "" where the flag is left out)."""
        key = (object_id, flag == "true")
        ref = self.refs.get(key)
        if ref is None:
            given = {"moving": key[1]} if flag else {}
            ref = self.refs[key] = UnitObject(object=object_id, **given)
        return ref

    def fields(self, model) -> None:
        fields = model.__pydantic_fields_set__
        shared = self.given.setdefault(frozenset(fields), fields)
        if shared is not fields:
            object.__setattr__(model, "__pydantic_fields_set__", shared)

    def unit(self, unit: FunctionalUnit) -> None:
        values = unit.__dict__
        values["inputs"] = self.side(values["inputs"])
        values["outputs"] = self.side(values["outputs"])
        self.fields(unit)

    def action(self, action: ActionNode) -> None:
        self.fields(action)
        values, texts = action.__dict__, self.texts
        for key in ("label", "start_time", "end_time", "entity"):
            text = values[key]
            if text is not None:
                values[key] = texts.setdefault(text, text)


def share_values(plan: Plan) -> Plan:
    """``plan``, just read from JSON as a whole, with its parts sharing equal values."""
    sharer = ValueSharer()
    for unit in plan.units:
        sharer.unit(unit)
    for action in plan.actions:
        sharer.action(action)
    return plan


#: The plan's lists read one element at a time, and their elements' models.
_ELEMENTS = {"objects": ObjectNode, "actions": ActionNode, "units": FunctionalUnit}
#: Elements validated at a time: their decoded data is dropped once they are models (50 to 500
#: read 10x MPII as fast; one at a time is slower).
_BATCH = 100
#: Values nested deeper than this are left to the general reader.
_SHALLOW = MAX_DEPTH // 2
#: A JSON escape of a UTF-16 surrogate (see the module docstring).
_SURROGATE = re.compile(r"\\u[dD][89a-fA-F]")
_S = r"[ \t\n\r]*"  # JSON's spaces
_ID = r'"([^"\\\x00-\x1f]+)"'  # a non-empty JSON string without escapes: its text is its value
_SPACE = re.compile(_S)
#: What follows a value: a separator or a closing bracket, with the spaces around it.
_AFTER = re.compile(f"{_S}([,\\]}}]?){_S}")


def _field(name: str, value: str) -> str:
    return f'{_S}"{name}"{_S}:{_S}{value}{_S}'


def _unit_pattern() -> re.Pattern:
    side = r"(\[[^\]]*\])"  # up to the first "]": the side's text, read by ``_PlanReader.side``
    fields = [
        _field("action", _ID),
        _field("id", _ID),
        _field("inputs", side),
        _field("outputs", side),
    ]
    return re.compile(r"\{" + ",".join(fields) + r"\}" + f"{_S}([,\\]]?){_S}")  # + as _AFTER


def _ref_pattern(groups: bool) -> str:
    ident, flag = (_ID, "(true|false)") if groups else (_ID.replace("(", "(?:"), "(?:true|false)")
    return r"\{" + _field("object", ident) + f"(?:,{_field('moving', flag)})?" + r"\}"


#: A unit as foonkit writes it (see the module docstring), and the separator after it.
_UNIT = _unit_pattern()
#: A side as foonkit writes it: ``[{"object": ID}, {"object": ID, "moving": true}, ...]``, and
#: one object of it: its id and its motion flag as written ("" when it is not).
_SIDE = re.compile(
    r"\[" + _S + f"(?:{_ref_pattern(False)}(?:{_S},{_S}{_ref_pattern(False)})*)?{_S}" + r"\]"
)
_REF = re.compile(_ref_pattern(True))


class _NotPlain(Exception):
    """The text is not a plain, valid plan document (the general reader reads it)."""


def read_plan_json(text: str) -> Plan | None:
    """The plan or network in JSON ``text``, its values shared, or None when ``text`` is not
    a plain, valid plan document (see the module docstring)."""
    if "\\u" in text and _SURROGATE.search(text):
        return None
    try:
        return _PlanReader(text).plan()
    except (_NotPlain, ValueError, RecursionError, OutOfBounds):
        return None  # ValueError: not JSON (JSONDecodeError) or not valid (ValidationError)


@functools.cache
def _list_adapter(model: type) -> TypeAdapter:
    return TypeAdapter(list[model])


class _PlanReader:
    def __init__(self, text: str) -> None:
        self.text = text
        self.decode, self.duplicates = bounded_decoder()
        self.sharer = ValueSharer()
        self.side_texts: dict[str, list[UnitObject]] = {}

    def plan(self) -> Plan:
        text, top = self.text, {}
        at = _SPACE.match(text).end()
        if not text.startswith("{", at):
            raise _NotPlain
        sep, at = self.after(at + 1)
        if sep == "":  # the first key is next ("}" for "{}")
            sep = ","
        elif sep != "}":
            raise _NotPlain
        while sep == ",":
            key, at = self.decode(text, at)
            if not isinstance(key, str) or key not in Plan.model_fields or key in top:
                raise _NotPlain  # another kind of document, or a key given twice
            at = _SPACE.match(text, at).end()
            if not text.startswith(":", at):
                raise _NotPlain
            at = _SPACE.match(text, at + 1).end()
            if key in _ELEMENTS and text.startswith("[", at):
                top[key], at = self.elements(at + 1, _ELEMENTS[key])
            else:
                top[key], at = self.value(at)
                if key == "kind" and top[key] not in ("plan", "network"):
                    raise _NotPlain
            sep, at = self.after(at)
        if sep != "}" or at != len(text) or self.duplicates:
            raise _NotPlain
        if "kind" not in top and "units" not in top:
            raise _NotPlain  # not read as a plan (``foonkit.check.load._declared_kind``)
        return Plan.model_validate(top, strict=True)

    def value(self, at: int) -> tuple[object, int]:
        """The JSON value at ``at`` and where it ends."""
        text = self.text
        value, end = self.decode(text, at)
        if end - at > 2 * _SHALLOW:  # else too short to nest deeper
            brackets = text.count("[", at, end) + text.count("{", at, end)  # >= its nesting
            if brackets > _SHALLOW and json_depth(value) > _SHALLOW:
                raise _NotPlain
        return value, end

    def after(self, at: int) -> tuple[str, int]:
        """The separator or bracket after the value that ends at ``at`` ("" for none), and
        where the spaces after it end."""
        found = _AFTER.match(self.text, at)
        return found.group(1), found.end()

    def elements(self, at: int, model: type) -> tuple[list, int]:
        """The validated elements of the array whose ``[`` ends at ``at``, and where the
        spaces after its ``]`` end."""
        text, items, batch = self.text, [], []
        sep, at = self.after(at)
        if sep == "]":
            return items, at
        if sep != "":  # the first element is next
            raise _NotPlain
        match_unit = _UNIT.match if model is FunctionalUnit else None
        sep = ","
        while sep == ",":
            unit = match_unit(text, at) if match_unit else None
            if unit is not None:
                if batch:
                    items += self.validated(model, batch)
                    batch = []
                action, unit_id, inputs, outputs, sep = unit.groups()
                items.append(made_unit(unit_id, self.side(inputs), action, self.side(outputs)))
                at = unit.end()
                continue
            value, end = self.value(at)
            batch.append(text[at:end] if model is ObjectNode else value)
            if len(batch) == _BATCH:
                items += self.validated(model, batch)
                batch = []
            sep, at = self.after(end)
        if sep != "]":
            raise _NotPlain
        items += self.validated(model, batch)
        return items, at

    def validated(self, model: type, batch: list) -> list:
        """The models of a batch of elements (decoded values; JSON texts for objects)."""
        if not batch:
            return []
        adapter = _list_adapter(model)
        if model is ObjectNode:
            return adapter.validate_json(f"[{','.join(batch)}]", strict=True)
        models = adapter.validate_python(batch, strict=True)
        share = self.sharer.unit if model is FunctionalUnit else self.sharer.action
        for item in models:
            share(item)
        return models

    def side(self, text: str) -> list[UnitObject]:
        """The shared list of ``UnitObject`` s a unit's side text stands for."""
        side = self.side_texts.get(text)
        if side is None:
            side = self.side_texts[text] = self.sharer.side(self.side_objects(text))
        return side

    def side_objects(self, text: str) -> list[UnitObject]:
        """The ``UnitObject`` s of a side's text: matched when it is written as foonkit writes
        sides (``_SIDE``; each new object and flag is one model), else decoded and
        validated."""
        if _SIDE.fullmatch(text):
            return [self.sharer.ref(object_id, flag) for object_id, flag in _REF.findall(text)]
        value, end = self.decode(text, 0)
        if end != len(text):
            raise _NotPlain
        return _list_adapter(UnitObject).validate_python(value, strict=True)
