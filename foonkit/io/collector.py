"""Pausing Python's cyclic garbage collector while a large document is read and checked.

Reading and checking a network builds millions of small objects (models, dicts, tuples) and no
reference cycles. The collector scans every tracked object again and again as they are made
(and each object it moves to an older generation once more later), which costs more than the
work itself on a large file (MPII: 0.9 s -> 0.4 s to read). Pausing it is safe: memory is
still freed by reference counting, and the collector runs again afterwards.
"""

from __future__ import annotations

import contextlib
import gc
from collections.abc import Iterator


@contextlib.contextmanager
def gc_paused() -> Iterator[None]:
    """Pause the cyclic garbage collector for the block; its previous state is restored."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()
