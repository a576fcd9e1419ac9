"""Node ids: one way to mint them.

Plans name their nodes ``o1, o2, ...`` (objects), ``a1, ...`` (actions) and ``u1, ...``
(units), numbered in the order they are made. Code that needs a node by id keeps a dict from
id to node; nothing parses numbers back out of ids.
"""

from __future__ import annotations


class IdMinter:
    """Ids ``<prefix>1``, ``<prefix>2``, ... in order."""

    def __init__(self, prefix: str, start: int = 1) -> None:
        self.prefix = prefix
        self.count = start - 1

    def next(self) -> str:
        self.count += 1
        return f"{self.prefix}{self.count}"
