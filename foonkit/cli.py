"""The ``foonkit`` command line.

Exit codes (every command):

====  ==============================================================================
0     success (``diff``: the plans are the same)
1     the input was read but breaks a rule, or differs (``diff``), or has no answer
      (``retrieve``: no task tree)
2     usage error, or an input that cannot be read or parsed at all, or a command not
      available yet
====  ==============================================================================

Errors print one line on stderr; ``--debug`` shows the traceback instead. A command that runs
builds only its own module's commands, and command modules import the stages they use only
when they run, so ``foonkit --help`` and small commands start fast.
"""

from __future__ import annotations

import importlib
import re
import sys

import typer

from . import __version__
from .errors import FoonkitError

EXIT_CODES = {0: "success / same", 1: "invalid, different or not found", 2: "usage or input error"}

#: Each command and the module under foonkit.commands that registers it, in --help order.
COMMANDS = {
    "demo": "demo",
    "validate": "validate",
    "info": "info",
    "convert": "convert",
    "merge": "convert",
    "diff": "diff",
    "retrieve": "retrieve",
    "build": "build",
    "eval": "eval",
    "synth": "synth",
    "recognize": "recognize",
    "train": "train",
    "compile": "compile",
    "execute": "execute",
    "recognizers": "backends",
    "executors": "backends",
    "domains": "domains",
    "view": "view",
    "schema": "schema",
}

_state = {"debug": False}


def _readable_list_types() -> None:
    """Help text: typer (0.29) labels an argument that takes several paths ``<list[Path]>``;
    show ``<path...>`` instead. Only the label of the help text changes."""
    argument = getattr(getattr(typer, "core", None), "TyperArgument", None)
    original = getattr(argument, "display_type", None)
    if original is None:
        return

    def display_type(self, ctx) -> str:
        text = original(self, ctx)
        m = re.fullmatch(r"<list\[(\w+)\]>", text)
        return f"<{m.group(1).lower()}...>" if m else text

    argument.display_type = display_type


_readable_list_types()


def _version(value: bool) -> None:
    if value:
        typer.echo(f"foonkit {__version__}")
        raise typer.Exit(0)


def _root(
    debug: bool = typer.Option(False, "--debug", help="Show tracebacks for errors."),
    quiet: bool = typer.Option(
        False, "--quiet", "-q", help="No progress bars (they are off anyway when not a terminal)."
    ),
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Print the version and exit."
    ),
) -> None:
    from .commands._progress import set_quiet

    _state["debug"] = debug
    set_quiet(quiet)


def make_app(command: str | None = None) -> typer.Typer:
    """The command line with only the module that registers ``command``, or with every command
    when ``command`` is None or unknown (help, usage errors). Building a command's options costs
    a few milliseconds each, so a command that runs builds only its own."""
    app = typer.Typer(
        name="foonkit",
        help="Turn demonstrations into FOON plan graphs; check, compare, merge and execute them. "
        "'foonkit COMMAND --help' shows a command's options and examples.",
        no_args_is_help=True,
        add_completion=False,
        pretty_exceptions_enable=False,
        rich_markup_mode=None,
    )
    app.callback()(_root)
    modules = [COMMANDS[command]] if command in COMMANDS else list(dict.fromkeys(COMMANDS.values()))
    for module in modules:
        importlib.import_module(f".commands.{module}", __package__).register(app)
    return app


def command_of(args: list[str]) -> str | None:
    """The command ``args`` run: the first argument that is not one of the root options."""
    for arg in args:
        if arg in ("--help", "--version"):
            return None
        if not arg.startswith("-"):
            return arg
    return None


def main(argv: list[str] | None = None) -> int:
    """Entry point: run the CLI and turn foonkit errors into one line on stderr."""
    args = sys.argv[1:] if argv is None else argv
    _state["debug"] = "--debug" in args
    try:
        make_app(command_of(args))(args=args, prog_name="foonkit", standalone_mode=True)
    except FoonkitError as exc:
        if _state["debug"]:
            raise
        typer.echo(f"error: {exc}", err=True)
        return exc.exit_code
    except SystemExit as exc:
        code = exc.code
        return code if isinstance(code, int) else (0 if code is None else 2)
    except KeyboardInterrupt:
        typer.echo("error: interrupted", err=True)
        return 2
    except Exception as exc:  # a bug, not bad input: still one line unless --debug
        if _state["debug"]:
            raise
        typer.echo(
            f"error: internal error ({type(exc).__name__}: {exc}); please report it, "
            "with the traceback from 'foonkit --debug ...'",
            err=True,
        )
        return 2
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
