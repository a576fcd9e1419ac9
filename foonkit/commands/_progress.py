"""One progress bar for every long command: on stderr, gone when done, and silent with
``foonkit --quiet`` or when stderr is not a terminal (a pipe, a log file, CI)."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

_settings = {"quiet": False}


def set_quiet(quiet: bool) -> None:
    """``foonkit --quiet``: no progress bars for the rest of this process."""
    _settings["quiet"] = quiet


def is_quiet() -> bool:
    return _settings["quiet"]


class Bar:
    """What a long step reports to: ``bar(done, total)`` sets, ``bar.advance()`` counts."""

    def __init__(self, progress, task) -> None:
        self._progress, self._task = progress, task

    def __call__(self, done: int, total: int | None = None) -> None:
        self._progress.update(self._task, completed=done, total=total)

    def advance(self, step: int = 1) -> None:
        self._progress.advance(self._task, step)

    def log(self, line: str) -> None:
        """A line above the bar (plain stderr when no bar is drawn)."""
        self._progress.console.print(line, markup=False, highlight=False, soft_wrap=True)

    def describe(self, description: str) -> None:
        self._progress.update(self._task, description=description)


@contextmanager
def progress_bar(description: str, total: int | None = None, show: bool = True) -> Iterator[Bar]:
    """A bar with a description, a count and the time left; yields a :class:`Bar`
    (``show=False``: the same calls, nothing drawn)."""
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeRemainingColumn,
    )

    console = Console(stderr=True)
    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
    )
    quiet = not show or is_quiet() or not console.is_terminal
    with Progress(*columns, console=console, transient=True, disable=quiet) as progress:
        yield Bar(progress, progress.add_task(description, total=total))
