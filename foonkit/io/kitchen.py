"""Kitchen files (the items available to task-tree retrieval), goal specs, and motion weights.

Kitchens, by content:

* foonkit lines: one item a line, ``label[#instance][:state, state, ...]``, where a state is a
  word (``chopped``), a word and a related object (``in [bowl]``) or contents
  (``contains {salt, pepper}``); ``#`` starts a comment;
* FOON text: object lines (``O``) each followed by its state lines (``S``), as foon_api
  kitchen files list them; a FOON graph file (with motion lines) gives the objects it starts
  with (used before any of its units makes them);
* sadman3 JSON (``kitchen.json``): a list of ``{label, states, ingredients, container}``;
* foon_api JSON: a list of objects ``{object_label, object_states: [{state_label,
  relative_object}], ingredients}`` (or ``{"kitchen": [...]}``).

Every item is matched exactly (``foonkit.graph.retrieve.holds``); items that match nothing are
reported. Weights: ``motion<TAB>success_rate`` lines (FOONSearch ``motion.txt``) or a JSON
object ``{motion: rate}`` (``motion_cost.json``).
"""

from __future__ import annotations

import math
import re
from pathlib import Path

from ..errors import InputError
from ..graph.retrieve import Item, starting_items
from ..schema import State
from .foon_text import parse_foon_text, split_instance
from .jsonfile import read_json, read_text

_FOON_LINE = re.compile(r"^[OSM]\d*\t")


def _raise_first(problems) -> None:
    first = problems[0]
    raise InputError(first.message, where=first.location())


def _split_top(text: str, sep: str = ",") -> list[str]:
    """``text`` split at ``sep`` outside ``[...]`` and ``{...}``."""
    parts, depth, start = [], 0, 0
    for i, ch in enumerate(text):
        if ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == sep and depth == 0:
            parts.append(text[start:i])
            start = i + 1
    parts.append(text[start:])
    return [p.strip() for p in parts if p.strip()]


def parse_state(text: str, where: str = "") -> State:
    """``chopped`` | ``in [bowl]`` | ``contains {salt, pepper}`` -> a State."""
    m = re.fullmatch(r"\s*([^\[\]{}]*?)\s*(?:\[([^\[\]{}]*)\]|\{([^\[\]{}]*)\})?\s*", text)
    if not m or not m.group(1):
        raise InputError(
            f"expected a state 'word', 'word [related]' or 'word {{contents}}', found {text!r}",
            where=where,
        )
    label, related, contents = m.groups()
    items = None if contents is None else [c.strip() for c in contents.split(",") if c.strip()]
    return State(label=label, related=(related or "").strip() or None, contents=items)


def parse_item(text: str, where: str = "") -> Item:
    """``label[#instance][:state, ...]`` -> an Item (a kitchen line or a ``--goal``)."""
    name, _, states = text.partition(":")
    label, instance = split_instance(name.strip())
    if not label:
        raise InputError(f"expected 'label[#instance][:state, ...]', found {text!r}", where=where)
    parsed = tuple(parse_state(s, where) for s in _split_top(states))
    return Item(label=label, instance=instance, states=parsed, where=where)


def read_kitchen(path: Path) -> list[Item]:
    """Kitchen items from any of the formats above."""
    if path.suffix.lower() == ".json":
        data, problems = read_json(path)
        if data is None:
            _raise_first(problems)
        return _json_items(data, str(path))
    text, problems = read_text(path)
    if text is None:
        _raise_first(problems)
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if lines and all(_FOON_LINE.match(ln) or ln.strip() == "//" for ln in lines):
        return _foon_text_items(text, str(path))
    items = []
    for n, line in enumerate(text.splitlines(), 1):
        line = line.split("#", 1)[0].strip() if not _FOON_LINE.match(line) else line
        if line:
            items.append(parse_item(line, f"{path}:{n}"))
    return items


def _json_items(data: object, where: str) -> list[Item]:
    if isinstance(data, dict) and isinstance(data.get("kitchen"), list):
        data = data["kitchen"]
    if not isinstance(data, list):
        raise InputError(
            f"expected a JSON list of kitchen items, found a {type(data).__name__}", where=where
        )
    items = []
    for i, obj in enumerate(data):
        at = f"{where}:/{i}"
        if isinstance(obj, dict) and isinstance(obj.get("label"), str):
            items.append(_sadman3_item(obj, at))
        elif isinstance(obj, dict) and isinstance(obj.get("object_label"), str):
            items.append(_foon_api_item(obj, at))
        else:
            raise InputError(
                "expected an item {label, states, ingredients, container} or a foon_api object "
                f"{{object_label, object_states, ingredients}}, found {str(obj)[:80]}",
                where=at,
            )
    return items


def _strings(value: object, what: str, where: str) -> tuple[str, ...]:
    if value is None:
        return ()
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise InputError(f"expected {what} as a list of strings, found {value!r}", where=where)
    return tuple(value)


def _sadman3_item(obj: dict, where: str) -> Item:
    container = obj.get("container")
    if container is not None and not isinstance(container, str):
        raise InputError(f"expected a container label or null, found {container!r}", where=where)
    label, instance = split_instance(obj["label"])
    states = _strings(obj.get("states"), "states", where)
    ingredients = _strings(obj.get("ingredients"), "ingredients", where)
    return Item(label, instance, sadman3=(states, ingredients, container), where=where)


def _foon_api_item(obj: dict, where: str) -> Item:
    raw_states = obj.get("object_states") or []
    if not isinstance(raw_states, list):
        raise InputError(f"expected object_states as a list, found {raw_states!r}", where=where)
    ingredients = list(_strings(obj.get("ingredients"), "ingredients", where))
    states = []
    for st in raw_states:
        if not isinstance(st, dict) or not isinstance(st.get("state_label"), str):
            raise InputError(f"expected a state {{state_label, ...}}, found {st!r}", where=where)
        related = st.get("relative_object") or None
        label = st["state_label"]
        takes = ingredients and ("contains" in label or "ingredients" in label)
        states.append(State(label=label, related=related, contents=ingredients if takes else None))
        if takes:
            ingredients = []
    if ingredients:  # foon_api's one list per object, with no state to carry it
        states.append(State(label="contains", contents=ingredients))
    label, instance = split_instance(obj["object_label"])
    return Item(label, instance, states=tuple(states), where=where)


def _foon_text_items(text: str, where: str) -> list[Item]:
    """Items of a FOON text kitchen: object lines with their states; a graph gives the objects
    it starts with."""
    if re.search(r"^M\d*\t", text, flags=re.M):
        plan, _ = parse_foon_text(text, where)
        start = starting_items(plan)
        return [
            Item(n.label, n.instance, tuple(n.states), where=f"{where} ({n.label})")
            for n in plan.objects
            if n.id in start
        ]
    items, label, instance, states, line = [], None, None, [], 0
    for n, raw in enumerate(text.splitlines(), 1):
        fields = raw.rstrip("\r").split("\t")
        if fields[0].startswith("O") and len(fields) > 1:
            if label is not None:
                items.append(Item(label, instance, tuple(states), where=f"{where}:{line}"))
            label, instance = split_instance(fields[1].strip())
            states, line = [], n
        elif fields[0].startswith("S") and len(fields) > 1 and label is not None:
            state = fields[1].strip()
            if len(fields) > 2 and fields[2].strip():
                state += " " + fields[2].strip()
            states.append(parse_state(state, f"{where}:{n}"))
    if label is not None:
        items.append(Item(label, instance, tuple(states), where=f"{where}:{line}"))
    return items


def read_weights(path: Path) -> dict[str, float]:
    """Motion label -> success rate in [0, 1]."""
    if path.suffix.lower() == ".json":
        data, problems = read_json(path)
        if data is None:
            _raise_first(problems)
        if not isinstance(data, dict):
            raise InputError(
                f"expected a JSON object {{motion: rate}}, found a {type(data).__name__}",
                where=str(path),
            )
        pairs = [(str(k), v, f"{path}:/{k}") for k, v in data.items()]
    else:
        text, problems = read_text(path)
        if text is None:
            _raise_first(problems)
        pairs = []
        for n, line in enumerate(text.splitlines(), 1):
            if not line.strip() or line.lstrip().startswith("#"):
                continue
            label, sep, value = line.rstrip().rpartition("\t")
            if not sep:
                raise InputError(
                    f"expected 'motion<TAB>success_rate', found {line!r}", where=f"{path}:{n}"
                )
            pairs.append((label.strip(), value.strip(), f"{path}:{n}"))
    weights = {}
    for label, value, where in pairs:
        try:
            rate = float(value)
        except (TypeError, ValueError):
            raise InputError(
                f"expected a success rate in [0, 1], found {value!r}", where=where
            ) from None
        if not (math.isfinite(rate) and 0.0 <= rate <= 1.0):
            raise InputError(f"expected a success rate in [0, 1], found {rate}", where=where)
        weights[label] = rate
    return weights
