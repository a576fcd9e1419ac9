"""Kitchen files (the items available to task-tree retrieval) and motion weight files.

Kitchen: a JSON list of items ``{label, states?, ingredients?, container?}`` (the sadman3 /
FOONSearch ``kitchen.json`` form), or a text file with one ``label[:state,state]`` per line
(``#`` starts a comment). Weights: ``motion<TAB>success_rate`` lines (FOONSearch
``motion.txt``) or a JSON object ``{motion: rate}`` (``motion_cost.json``).
"""

from __future__ import annotations

import math
from pathlib import Path

from ..errors import InputError
from .jsonfile import read_json, read_text


def _raise_first(problems) -> None:
    first = problems[0]
    raise InputError(first.message, where=first.location())


def read_kitchen(path: Path) -> list[dict]:
    """Kitchen items from a JSON or text file."""
    if path.suffix.lower() == ".json":
        data, problems = read_json(path)
        if data is None:
            _raise_first(problems)
        if not isinstance(data, list):
            raise InputError(
                f"expected a JSON list of items, found a {type(data).__name__}", where=str(path)
            )
        for i, item in enumerate(data):
            if not isinstance(item, dict) or not isinstance(item.get("label"), str):
                raise InputError(
                    f"expected an item {{label, states, ...}}, found {item!r}", where=f"{path}:/{i}"
                )
        return data
    text, problems = read_text(path)
    if text is None:
        _raise_first(problems)
    items = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            label, _, states = line.partition(":")
            items.append(
                {
                    "label": label.strip(),
                    "states": [s.strip() for s in states.split(",") if s.strip()],
                }
            )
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
