"""Opening pages in headless Chromium (Debian's package), for the picture tests."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest
from PIL import Image


def chromium() -> str:
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    if path is None:
        pytest.skip("headless Chromium is not installed (Debian: apt-get install chromium)")
    return path


def render(page, tmp_path, name: str) -> tuple[np.ndarray, str]:
    """A screenshot of ``page`` and its DOM after its scripts ran, from headless Chromium."""
    browser = chromium()
    shot = tmp_path / f"{name}.png"
    flags = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars"]
    subprocess.run(
        [*flags, f"--screenshot={shot}", "--window-size=1280,900", page.as_uri()],
        check=True, capture_output=True, timeout=120,
    )  # fmt: skip
    dom = subprocess.run(
        [*flags, "--dump-dom", page.as_uri()], check=True, capture_output=True, text=True,
        timeout=120,
    ).stdout  # fmt: skip
    return np.asarray(Image.open(shot).convert("RGB")), dom
