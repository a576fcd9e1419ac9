"""The ``foonkit`` command line.

Exit codes (every command):

====  ==============================================================================
0     success (``diff``: the plans are the same)
1     the input was read but is invalid, or differs (``diff``), or has no answer
      (``retrieve``: no task tree)
2     usage error, or an input that cannot be read or parsed at all, or a command not
      available yet
====  ==============================================================================

Errors print one line on stderr; ``--debug`` shows the traceback instead.
"""

from __future__ import annotations

import importlib
import sys

import typer

from .errors import FoonkitError

EXIT_CODES = {0: "success / same", 1: "invalid, different or not found", 2: "usage or input error"}

#: Modules under foonkit.commands that register commands, in --help order.
COMMAND_MODULES = [
    "validate",
    "info",
    "convert",
    "diff",
    "retrieve",
    "schema",
    "build",
    "eval",
    "synth",
    "train",
    "recognize",
    "compile",
    "execute",
    "backends",
    "demo",
]

app = typer.Typer(
    name="foonkit",
    help="Turn demonstrations into FOON plan graphs; check, compare, merge and execute them.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)

_state = {"debug": False}


@app.callback()
def _root(
    debug: bool = typer.Option(False, "--debug", help="Show tracebacks for errors."),
) -> None:
    _state["debug"] = debug


def _register_all() -> None:
    registered: set[str] = set()
    for name in COMMAND_MODULES:
        module = importlib.import_module(f".commands.{name}", __package__)
        registered |= set(module.register(app) or ())
    from .commands import later

    later.register(app, skip=registered)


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
