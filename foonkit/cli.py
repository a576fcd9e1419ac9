"""The ``foonkit`` command line.

Exit codes (every command):

====  ==============================================================================
0     success (``diff``: the plans are the same)
1     the input was read but breaks a rule, or differs (``diff``), or has no answer
      (``retrieve``: no task tree)
2     usage error, or an input that cannot be read or parsed at all, or a command not
      available yet
====  ==============================================================================

Errors print one line on stderr; ``--debug`` shows the traceback instead. Command modules are
imported when the CLI starts but import the stages they use only when they run, so
``foonkit --help`` and small commands start fast.
"""

from __future__ import annotations

import importlib
import re
import sys

import typer

from . import __version__
from .errors import FoonkitError

EXIT_CODES = {0: "success / same", 1: "invalid, different or not found", 2: "usage or input error"}

#: Modules under foonkit.commands that register commands, in --help order.
COMMAND_MODULES = [
    "demo",
    "validate",
    "info",
    "convert",
    "diff",
    "retrieve",
    "build",
    "eval",
    "synth",
    "recognize",
    "train",
    "compile",
    "execute",
    "backends",
    "domains",
    "view",
    "schema",
]

app = typer.Typer(
    name="foonkit",
    help="Turn demonstrations into FOON plan graphs; check, compare, merge and execute them. "
    "'foonkit COMMAND --help' shows a command's options and examples.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)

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


@app.callback()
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


def _register_all() -> None:
    for name in COMMAND_MODULES:
        importlib.import_module(f".commands.{name}", __package__).register(app)


_register_all()


def main(argv: list[str] | None = None) -> int:
    """Entry point: run the CLI and turn foonkit errors into one line on stderr."""
    args = sys.argv[1:] if argv is None else argv
    _state["debug"] = "--debug" in args
    try:
        app(args=args, prog_name="foonkit", standalone_mode=True)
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
