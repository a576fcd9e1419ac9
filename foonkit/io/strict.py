"""Strict JSON out: what foonkit writes is JSON that any reader accepts.

Python's ``json`` writes ``NaN`` and ``Infinity``, which are not JSON; ``strict_json`` refuses
them with an error that names where the value is (``/actions/3/confidence``), so a plan with a
non-finite number is never written half-valid. Keys are sorted and non-ASCII text is kept, so
the same data always gives the same bytes.
"""

from __future__ import annotations

import json
import math

from ..diagnostics import json_pointer
from ..errors import InputError


def strict_json(data: object, indent: int | None = 2) -> str:
    """Canonical JSON text of ``data`` (a final newline); ``InputError`` for NaN or infinity."""
    try:
        return (
            json.dumps(data, indent=indent, sort_keys=True, ensure_ascii=False, allow_nan=False)
            + "\n"
        )
    except ValueError:
        where = non_finite_pointer(data)
        raise InputError(
            "JSON has no NaN or infinity: the value here is not a finite number; "
            "'foonkit validate' reports it",
            where=where or None,
        ) from None


def non_finite_pointer(data: object) -> str:
    """The JSON pointer of the first NaN or infinity in ``data`` ("" when there is none)."""
    stack = [(data, [])]
    while stack:
        node, path = stack.pop()
        if isinstance(node, float) and not math.isfinite(node):
            return json_pointer(path)
        if isinstance(node, dict):
            stack.extend((v, [*path, k]) for k, v in reversed(list(node.items())))
        elif isinstance(node, (list, tuple)):
            stack.extend((v, [*path, i]) for i, v in reversed(list(enumerate(node))))
    return ""
