"""What the tests share: where the repository and the shared data are, and skipping when the
shared data is absent (a user's clone has no ../shared)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED_DATA = Path(os.environ.get("FOONKIT_SHARED_DATA", REPO.parent / "shared" / "data"))
TEST_DATA = Path(__file__).resolve().parent / "data"


def shared_path(*parts: str) -> Path:
    """A path under ../shared/data, or skip the test with the reason when it is absent."""
    path = SHARED_DATA.joinpath(*parts)
    if not path.exists():
        pytest.skip(f"shared data not available: {path} (a clone without ../shared)")
    return path


class CliResult:
    """What one in-process ``foonkit`` run gave: exit code, stdout, stderr."""

    def __init__(self, code: int, out: str, err: str) -> None:
        self.code, self.out, self.err = code, out, err

    def __repr__(self) -> str:  # shown by pytest on failure
        return f"CliResult(code={self.code}, out={self.out[-2000:]!r}, err={self.err[-2000:]!r})"


FOON111 = ("foon", "davidpaulius-foon_api", "FOON-111")


def foon111_files() -> list[Path]:
    """The 111 FOON-111 subgraph files (a loop over them can then never pass by being empty)."""
    files = sorted(shared_path(*FOON111).glob("*.txt"))
    assert len(files) == 111, f"expected the 111 FOON-111 files, found {len(files)}"
    return files
