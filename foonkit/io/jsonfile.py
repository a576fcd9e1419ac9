"""Reading text, JSON and YAML files with errors that say where: missing, not UTF-8, not
JSON or YAML (line:col)."""

from __future__ import annotations

import json
from pathlib import Path

from ..diagnostics import Diagnostic, diag


def read_text(path: Path) -> tuple[str | None, list[Diagnostic]]:
    """The file's text, or None with an FK001/FK002 diagnostic."""
    where = {"path": str(path)}
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        return None, [diag("FK001", "no such file", **where)]
    except IsADirectoryError:
        return None, [diag("FK001", "is a directory, expected a file", **where)]
    except OSError as exc:
        return None, [diag("FK001", f"cannot read: {exc.strerror}", **where)]
    try:
        return raw.decode("utf-8-sig"), []
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        return None, [
            diag(
                "FK002",
                f"expected UTF-8 text, found byte 0x{raw[exc.start]:02x} at offset {exc.start}",
                line=line,
                **where,
            )
        ]


def read_json(path: Path) -> tuple[object | None, list[Diagnostic]]:
    """Parsed JSON, or None with an FK001/FK002/FK003 diagnostic."""
    text, problems = read_text(path)
    if text is None:
        return None, problems
    return parse_json(text, path)


def parse_json(text: str, path: Path | str) -> tuple[object | None, list[Diagnostic]]:
    """``text`` parsed as JSON, or None with an FK003 diagnostic that says where."""
    try:
        return json.loads(text), []
    except json.JSONDecodeError as exc:
        return None, [
            diag(
                "FK003",
                f"expected JSON: {exc.msg} (line {exc.lineno}, column {exc.colno})",
                line=exc.lineno,
                path=str(path),
            )
        ]


def read_yaml(path: Path) -> tuple[object | None, list[Diagnostic]]:
    """Parsed YAML (safe loader: no Python objects), or None with an FK001/FK002/FK003
    diagnostic."""
    import yaml  # loaded only for YAML files (domains)

    text, problems = read_text(path)
    if text is None:
        return None, problems
    try:
        return yaml.safe_load(text), []
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = mark.line + 1 if mark is not None else None
        return None, [
            diag(
                "FK003",
                f"expected YAML: {getattr(exc, 'problem', None) or exc}",
                line=line,
                path=str(path),
            )
        ]
