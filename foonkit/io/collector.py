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

#: Objects a paused block may leave behind before they are frozen when the collector resumes.
FREEZE_ABOVE = 1_000_000


@contextlib.contextmanager
def gc_paused() -> Iterator[None]:
    """Pause the cyclic garbage collector for the block; its previous state is restored.

    A block that leaves more than ``FREEZE_ABOVE`` new objects (a large network: 678,700 units
    are about 7 million) has them moved to the collector's permanent generation first
    (``gc.freeze``): they hold no cycles to collect, and the collector would otherwise go
    through all of them as soon as it resumes (2 s for 678,700 units) and again in each full
    collection later. Reference counting still frees them."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            if gc.get_count()[0] > FREEZE_ABOVE:
                gc.freeze()
            gc.enable()
