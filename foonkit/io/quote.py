"""Quoting a value from a document in a message: short and on one line, whatever its size.

A value is cut short before it is turned into text, so quoting a 100 MB string or a deeply
nested list costs nothing (``repr`` of the whole value could take gigabytes).
"""

from __future__ import annotations

import reprlib

_REPR = reprlib.Repr()
_REPR.maxstring = 60
_REPR.maxother = 60
_REPR.maxlist = _REPR.maxdict = _REPR.maxtuple = _REPR.maxset = 4
_REPR.maxlevel = 2


#: Longest quote, in characters.
MAX_QUOTE = 80


def found_text(value: object) -> str:
    """A short one-line text of ``value`` (``'pick up leg'``, ``[1, 2, 3, 4, ...]``)."""
    text = " ".join(_REPR.repr(value).split())
    return text if len(text) <= MAX_QUOTE else text[: MAX_QUOTE - 3] + "..."
