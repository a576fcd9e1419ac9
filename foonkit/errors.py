"""The one error hierarchy of foonkit.

Every error says what was expected, what was found, and where, and lists the valid
alternatives when a name is unknown. The CLI maps each class to an exit code
(see ``foonkit.cli.EXIT_CODES``) and prints ``str(error)`` as one line.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class FoonkitError(Exception):
    """Root of all foonkit errors. ``exit_code`` is what the CLI returns for it."""

    exit_code = 2

    def __init__(self, message: str, *, where: str | None = None) -> None:
        self.message = message
        self.where = where
        super().__init__(f"{where}: {message}" if where else message)


class InputError(FoonkitError):
    """A file cannot be read or parsed at all (missing, not UTF-8, not JSON, wrong schema)."""

    exit_code = 2


class ValidationFailed(FoonkitError):
    """A document was read but breaks a rule; the diagnostics say which."""

    exit_code = 1


class ExecutionFailed(FoonkitError):
    """An executor ran but a unit failed, or a part ended out of tolerance."""

    exit_code = 1


class NotFound(FoonkitError):
    """A search found nothing (no task tree for a goal, for example)."""

    exit_code = 1


class UnknownName(FoonkitError):
    """A name that is not among the known ones; the message lists the closest alternatives."""

    exit_code = 2

    def __init__(
        self, kind: str, name: str, known: Iterable[str], *, where: str | None = None
    ) -> None:
        known = sorted(set(known))
        close = difflib.get_close_matches(name, known, n=5, cutoff=0.5)
        if close:
            hint = "closest: " + ", ".join(repr(k) for k in close)
        elif len(known) <= 12:
            hint = "known: " + ", ".join(repr(k) for k in known)
        else:
            hint = f"{len(known)} known, e.g. " + ", ".join(repr(k) for k in known[:8])
        self.kind, self.name, self.known, self.close = kind, name, known, close
        super().__init__(f"unknown {kind} {name!r}; {hint}", where=where)
