"""The command line starts fast: a command that runs builds only its own module, and neither
``--help`` nor a small ``validate`` imports the heavy stages (bench/cli_startup.py times it)."""

from __future__ import annotations

import json
import pkgutil
import subprocess
import sys

import typer

import foonkit.commands
from foonkit.cli import COMMANDS, command_of

PLAN = "tests/fixtures/valid/pour_water.json"
HEAVY = ("numpy", "numba", "scipy", "jsonschema", "networkx", "torch", "pybullet", "rerun")


def modules_after(*args: str) -> set[str]:
    """The modules a fresh process holds after ``foonkit ARGS`` ran."""
    code = (
        "import json, sys\n"
        "from foonkit.cli import main\n"
        "code = main(sys.argv[1:])\n"
        "print(json.dumps(sorted(sys.modules)))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code, *args], capture_output=True, text=True, check=True
    )
    return set(json.loads(result.stdout.splitlines()[-1]))


def test_validate_builds_only_its_command_and_imports_no_heavy_stage():
    loaded = modules_after("validate", PLAN)
    assert "foonkit.check.load" in loaded  # it did validate
    commands = {m for m in loaded if m.startswith("foonkit.commands.")}
    assert commands <= {
        "foonkit.commands.validate",
        "foonkit.commands._common",
        "foonkit.commands._progress",
    }
    assert not {m for m in loaded if m.split(".")[0] in HEAVY}


def test_help_imports_no_stage():
    loaded = modules_after("--help")
    assert not {m for m in loaded if m.split(".")[0] in HEAVY}
    assert not {m for m in loaded if m.startswith(("foonkit.check", "foonkit.schema", "pydantic"))}


def test_every_command_is_mapped_to_the_module_that_registers_it():
    modules = {
        m.name
        for m in pkgutil.iter_modules(foonkit.commands.__path__)
        if hasattr(__import__(f"foonkit.commands.{m.name}", fromlist=["_"]), "register")
    }
    assert set(COMMANDS.values()) == modules
    for module in modules:
        app = typer.Typer()
        registered = __import__(f"foonkit.commands.{module}", fromlist=["register"]).register(app)
        assert registered == {c for c, m in COMMANDS.items() if m == module}, module


def test_the_command_is_the_first_argument_after_the_root_options():
    assert command_of(["--debug", "-q", "validate", "x.json"]) == "validate"
    assert command_of(["eval", "plans", "--help"]) == "eval"
    assert command_of(["--help"]) is None
    assert command_of(["--version", "validate"]) is None
    assert command_of([]) is None


def test_an_unknown_command_is_a_usage_error(cli):
    result = cli("nosuch")
    assert result.code == 2
    assert "No such command" in result.err
