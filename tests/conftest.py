"""Shared test fixtures: running the CLI in-process."""

from __future__ import annotations

import pytest

from tests.support import CliResult


@pytest.fixture
def cli(capsys):
    """Run ``foonkit ARGS...`` in-process; returns exit code, stdout and stderr."""
    from foonkit.cli import main

    def run(*args: str) -> CliResult:
        capsys.readouterr()
        code = main([str(a) for a in args])
        captured = capsys.readouterr()
        return CliResult(code, captured.out, captured.err)

    return run
