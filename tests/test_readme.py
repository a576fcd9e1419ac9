"""What the README shows is true: every command of its tour runs and succeeds, in order, on
the bundled examples."""

from __future__ import annotations

import re
import shlex

from tests.support import REPO


def tour_commands() -> list[tuple[list[str], int]]:
    """(arguments, expected exit code) of each ``foonkit`` line of the tour; a trailing
    ``# exits N: why`` comment names another exit code than 0."""
    text = (REPO / "README.md").read_text(encoding="utf-8")
    block = text.split("<!-- tour:start -->", 1)[1].split("<!-- tour:end -->", 1)[0]
    lines = re.findall(r"^foonkit .+$", block, flags=re.M)
    assert len(lines) >= 10, "the README's tour lists the commands a new user runs"
    out = []
    for line in lines:
        command, _, comment = line.partition("#")
        code = re.match(r"\s*exits (\d+)", comment)
        out.append((shlex.split(command)[1:], int(code.group(1)) if code else 0))
    return out


def test_every_command_of_the_readme_tour_succeeds(cli, tmp_path, monkeypatch):
    (tmp_path / "examples").symlink_to(REPO / "examples")
    monkeypatch.chdir(tmp_path)
    for args, code in tour_commands():
        res = cli(*args)
        assert res.code == code, (args, res)
    assert (tmp_path / "out" / "tour" / "whipped_cream.mmd").read_text().startswith("flowchart")
    assert (tmp_path / "out" / "tour" / "recording" / "annotations.json").is_file()


def test_the_readme_lists_every_command(cli):
    res = cli("--help")
    text = (REPO / "README.md").read_text(encoding="utf-8")
    names = re.findall(r"^  (\w+)\s{2,}", res.out.split("Commands:", 1)[1], flags=re.M)
    assert names, res
    missing = [n for n in names if f"foonkit {n}" not in text and f"`{n}`" not in text]
    assert not missing, missing


def test_the_readme_says_how_to_reach_the_installed_command():
    """The set-up scripts install into .venv without activating it: the README must say how to
    call ``foonkit`` afterwards, and that path must be where the install script puts it."""
    text = (REPO / "README.md").read_text(encoding="utf-8")
    getting_started = text.split("## Getting started", 1)[1][:600]
    assert "source .venv/bin/activate" in getting_started
    assert ".venv/bin/foonkit" in getting_started
    install = (REPO / "scripts" / "install.sh").read_text(encoding="utf-8")
    assert ".venv" in install
