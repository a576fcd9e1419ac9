"""Reading text, JSON and YAML files with errors that say where (missing, not UTF-8, not JSON
or YAML with line:col), within the bounds of ``foonkit.io.limits``.

* Files are read once, at most ``MAX_FILE_BYTES`` of them; gzip files are decompressed in the
  same pass, streamed and bounded the same way (a small file that inflates to gigabytes stops
  at the bound). Devices are refused (a FIFO is read, bounded).
* JSON: integers beyond 2^53 (``MAX_INT``), nesting deeper than ``MAX_DEPTH`` and digits
  beyond Python's integer limit are one located error each (FK003); a key given twice in one
  object is a warning (FK020: the last one counts, as in every JSON reader). ``NaN`` and
  ``Infinity``, which Python's reader accepts, are left to the semantic checks (FK201, FK205,
  FK412), which say where they are.
* YAML: the safe loader (no Python objects), at most ``MAX_YAML_BYTES``, nesting
  ``MAX_DEPTH`` and ``MAX_YAML_NODES`` nodes once aliases are expanded (a "billion laughs"
  file stops before it is built); dates stay strings and only JSON's types are accepted, since a
  YAML document is checked as the JSON it stands for.

``read_text``/``read_json``/``parse_json``/``scan_json``/``read_yaml`` return diagnostics for
the checkers; ``load_json_file`` raises ``InputError`` for code that needs the data.
"""

from __future__ import annotations

import gzip
import json
import math
import os
import stat
import zlib
from collections.abc import Callable
from pathlib import Path

from ..diagnostics import Diagnostic, diag
from ..errors import InputError
from .limits import MAX_DEPTH, MAX_FILE_BYTES, MAX_INT, MAX_YAML_BYTES, MAX_YAML_NODES, size_text

GZIP_MAGIC = b"\x1f\x8b"


class _Unreadable(Exception):
    """A file that cannot be read within the bounds (becomes FK001 or an ``InputError``)."""


def read_bytes(path: Path, limit: int = MAX_FILE_BYTES) -> bytes:
    """The bytes of ``path`` (gzip decompressed), at most ``limit`` of them; ``InputError``
    otherwise."""
    try:
        return _bounded_bytes(path, limit)
    except _Unreadable as exc:
        raise InputError(str(exc), where=str(path)) from None


def _bounded_bytes(path: Path, limit: int) -> bytes:
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        raise _Unreadable("no such file") from None
    except OSError as exc:
        raise _Unreadable(f"cannot read: {exc.strerror}") from None
    if stat.S_ISDIR(mode):
        raise _Unreadable("is a directory, expected a file")
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) or stat.S_ISSOCK(mode):
        raise _Unreadable("is a device or socket, expected a file")
    if stat.S_ISREG(mode) and os.stat(path).st_size > limit and not _is_gzip(path):
        raise _Unreadable(f"file is larger than foonkit reads ({size_text(limit)})")
    try:
        with open(path, "rb") as handle:
            head = handle.read(2)
            if head == GZIP_MAGIC:
                return _gunzip(_Prefixed(head, handle), limit)
            raw = head + (handle.read() if stat.S_ISREG(mode) else _read_bounded(handle, limit))
    except OSError as exc:
        raise _Unreadable(f"cannot read: {exc.strerror or exc}") from None
    if len(raw) > limit:
        raise _Unreadable(f"file is larger than foonkit reads ({size_text(limit)})")
    return raw


def _read_bounded(stream, limit: int, chunk: int = 1 << 20) -> bytes:
    """At most ``limit + 1`` bytes of a stream, read a chunk at a time (a FIFO has no size;
    reading ``limit`` at once would reserve that much memory first)."""
    parts, total = [], 0
    while total <= limit:
        part = stream.read(min(chunk, limit + 1 - total))
        if not part:
            break
        parts.append(part)
        total += len(part)
    return b"".join(parts)


def _is_gzip(path: Path) -> bool:
    try:
        with open(path, "rb") as handle:
            return handle.read(2) == GZIP_MAGIC
    except OSError:
        return False


class _Prefixed:
    """A stream whose first bytes were already read (a FIFO cannot seek back)."""

    def __init__(self, head: bytes, rest) -> None:
        self.head, self.rest = head, rest

    def read(self, n: int = -1) -> bytes:
        if not self.head:
            return self.rest.read(n)
        if n is None or n < 0:
            out, self.head = self.head + self.rest.read(), b""
            return out
        out, self.head = self.head[:n], self.head[n:]
        return out + (self.rest.read(n - len(out)) if len(out) < n else b"")


def _gunzip(stream, limit: int) -> bytes:
    """Decompress a gzip stream in one streamed pass, refusing more than ``limit`` bytes."""
    try:
        with gzip.GzipFile(fileobj=stream) as unpacked:
            raw = _read_bounded(unpacked, limit)
    except (OSError, EOFError, zlib.error) as exc:
        raise _Unreadable(f"broken gzip file: {exc}") from None
    if len(raw) > limit:
        raise _Unreadable(f"the gzip file inflates to more than foonkit reads ({size_text(limit)})")
    return raw


def decode_text(raw: bytes) -> tuple[str | None, int | None, str]:
    """(text, None, "") or (None, line, message) for bytes that are not UTF-8."""
    try:
        return raw.decode("utf-8-sig"), None, ""
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        return (
            None,
            line,
            f"expected UTF-8 text, found byte 0x{raw[exc.start]:02x} at offset {exc.start}",
        )


def read_text(path: Path, limit: int = MAX_FILE_BYTES) -> tuple[str | None, list[Diagnostic]]:
    """The file's text (gzip decompressed), or None with an FK001/FK002 diagnostic."""
    where = {"path": str(path)}
    try:
        raw = _bounded_bytes(path, limit)
    except _Unreadable as exc:
        return None, [diag("FK001", str(exc), **where)]
    text, line, message = decode_text(raw)
    if text is None:
        return None, [diag("FK002", message, line=line, **where)]
    return text, []


def load_text(path: str | os.PathLike, limit: int = MAX_FILE_BYTES) -> str:
    """The file's text (gzip decompressed); ``InputError`` when it cannot be read."""
    text, problems = read_text(Path(path), limit)
    if text is None:
        raise InputError(problems[0].message, where=problems[0].location())
    return text


# --------------------------------------------------------------------------- JSON


class OutOfBounds(Exception):
    """A JSON or YAML value outside the bounds, found while parsing."""

    def __init__(self, message: str, token: str = "") -> None:
        super().__init__(message)
        self.token = token


def _bounded_int(token: str) -> int:
    if len(token) >= 16:  # 2^53 has 16 digits: shorter integers are below it, others need a look
        if len(token.lstrip("-")) > 4000:
            raise OutOfBounds(f"an integer of {len(token)} digits (at most 2^53)", token[:20])
        value = int(token)
        if abs(value) > MAX_INT:
            shown = token[:24] + ("..." if len(token) > 24 else "")
            raise OutOfBounds(f"integer {shown} is beyond 2^53 (JSON numbers are doubles)", token)
        return value
    return int(token)


class _Pairs:
    """``object_pairs_hook`` that notes keys given twice in one object."""

    def __init__(self) -> None:
        self.duplicates: list[tuple[str, list[str]]] = []

    def __call__(self, pairs: list[tuple[str, object]]) -> dict:
        data = dict(pairs)
        if len(data) != len(pairs):
            self._note(pairs)
        return data

    def _note(self, pairs) -> None:
        if len(self.duplicates) < 20:
            keys = [k for k, _ in pairs]
            twice = sorted({k for k in keys if keys.count(k) > 1})
            self.duplicates.append((twice[0], keys))


class _Shallow(_Pairs):
    """Builds only the top-level object: nested objects become ``NESTED``; the pairs of the
    last object completed (the top level, when the document is an object) are kept."""

    def __init__(self) -> None:
        super().__init__()
        self.last: list | None = None

    def __call__(self, pairs):
        if len(pairs) > 1 and len(dict(pairs)) != len(pairs):
            self._note(pairs)
        self.last = pairs
        return NESTED


class _Nested:
    """Stands for a nested object in a shallow scan."""

    def __repr__(self) -> str:
        return "{...}"


NESTED = _Nested()


def bounded_decoder() -> tuple[Callable[[str, int], tuple[object, int]], list]:
    """``raw_decode(text, at)`` of a JSON decoder within the bounds ``parse_json`` applies
    (an integer beyond 2^53 raises ``OutOfBounds``; nesting is the caller's to check), and the
    list it notes keys given twice in one object in, as ``(key, keys of that object)``."""
    pairs = _Pairs()
    decoder = json.JSONDecoder(object_pairs_hook=pairs, parse_int=_bounded_int)
    return decoder.raw_decode, pairs.duplicates


def _line_of(text: str, token: str) -> int | None:
    at = text.find(token) if token else -1
    return text.count("\n", 0, at) + 1 if at >= 0 else None


def _duplicate_line(text: str, key: str) -> int | None:
    """The line where ``key`` is given a second time in one object, found by a scan of the
    text's brackets and keys (only done when a duplicate was found; None for huge texts)."""
    import re

    if len(text) > 20 << 20:
        return None
    objects: list[bool | None] = []  # per open bracket: key seen (objects) or None (arrays)
    for m in re.finditer(r'"((?:[^"\\]|\\.)*)"(\s*:)?|[{}\[\]]', text):
        token = m.group(0)
        if token in "{[":
            objects.append(False if token == "{" else None)
        elif token in "}]":
            if objects:
                objects.pop()
        elif m.group(2) and objects and objects[-1] is not None:
            try:
                name = json.loads(f'"{m.group(1)}"')
            except ValueError:
                continue
            if name == key:
                if objects[-1]:
                    return text.count("\n", 0, m.start()) + 1
                objects[-1] = True
    return None


def _parse(text: str, path, hook) -> tuple[object | None, list[Diagnostic]]:
    where = {"path": str(path)}
    try:
        data = json.loads(text, object_pairs_hook=hook, parse_int=_bounded_int)
    except json.JSONDecodeError as exc:
        message = f"expected JSON: {exc.msg} (line {exc.lineno}, column {exc.colno})"
        return None, [diag("FK003", message, line=exc.lineno, **where)]
    except RecursionError:
        message = f"expected JSON nested at most {MAX_DEPTH} levels deep, found deeper"
        return None, [diag("FK003", message, **where)]
    except OutOfBounds as exc:
        line = _line_of(text, exc.token)
        message = f"expected JSON within foonkit's bounds: {exc}"
        return None, [diag("FK003", message, line=line, **where)]
    problems = [
        diag(
            "FK020",
            f"key {key!r} is given twice in one object (keys {', '.join(map(repr, keys[:8]))}"
            f"{', ...' if len(keys) > 8 else ''}); the last one counts",
            line=_duplicate_line(text, key),
            **where,
        )
        for key, keys in hook.duplicates
    ]
    return data, problems


def parse_json(text: str, path: Path | str) -> tuple[object | None, list[Diagnostic]]:
    """``text`` parsed as JSON, or None with an FK003 diagnostic that says where; keys given
    twice are FK020 warnings."""
    data, problems = _parse(text, path, _Pairs())
    if data is not None and not problems and json_depth(data) > MAX_DEPTH:
        message = f"expected JSON nested at most {MAX_DEPTH} levels deep, found deeper"
        return None, [diag("FK003", message, path=str(path))]
    if data is not None and any(p.code == "FK003" for p in problems):
        return None, problems
    return data, problems


def scan_json(text: str, path: Path | str) -> tuple[object | None, list[Diagnostic]]:
    """A cheap first look at a JSON document: its top-level object with every nested object
    replaced by ``NESTED`` (lists and scalars kept), or None with FK003; keys given twice
    anywhere are FK020. For choosing a document's kind without building it in Python."""
    hook = _Shallow()
    data, problems = _parse(text, path, hook)
    if data is NESTED:
        data = dict(hook.last or ())
    return data, problems


def json_depth(data: object) -> int:
    """How deeply ``data`` nests (a scalar is 0, ``[]`` and ``{}`` are 1)."""
    deepest, stack = 0, [(data, 1)]
    while stack:
        node, depth = stack.pop()
        if isinstance(node, dict):
            children = node.values()
        elif isinstance(node, list):
            children = node
        else:
            continue
        deepest = max(deepest, depth)
        if depth > MAX_DEPTH:
            return depth
        stack.extend((child, depth + 1) for child in children if isinstance(child, (dict, list)))
    return deepest


def read_json(path: Path) -> tuple[object | None, list[Diagnostic]]:
    """Parsed JSON, or None with an FK001/FK002/FK003 diagnostic."""
    text, problems = read_text(path)
    if text is None:
        return None, problems
    return parse_json(text, path)


def load_json_file(path: str | os.PathLike, what: str = "JSON") -> object:
    """Parsed JSON of ``path``; ``InputError`` (one line, located) when it cannot be read or
    parsed within the bounds."""
    data, problems = read_json(Path(path))
    errors = [p for p in problems if p.is_error]
    if errors:
        raise InputError(f"{what}: {errors[0].message}", where=errors[0].location())
    return data


# --------------------------------------------------------------------------- YAML


def read_yaml(path: Path) -> tuple[object | None, list[Diagnostic]]:
    """Parsed YAML (safe loader: no Python objects; JSON types only), or None with an
    FK001/FK002/FK003 diagnostic."""
    import yaml  # loaded only for YAML files (domains)

    text, problems = read_text(path, MAX_YAML_BYTES)
    if text is None:
        return None, problems
    where = {"path": str(path)}
    try:
        return _load_yaml(text), []
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = mark.line + 1 if mark is not None else None
        message = f"expected YAML: {getattr(exc, 'problem', None) or exc}"
        return None, [diag("FK003", message, line=line, **where)]
    except OutOfBounds as exc:
        return None, [diag("FK003", f"expected YAML within foonkit's bounds: {exc}", **where)]


def _loader_class():
    import yaml

    class JsonYamlLoader(yaml.SafeLoader):
        """The safe loader with dates read as strings (YAML here stands for JSON)."""

    JsonYamlLoader.yaml_implicit_resolvers = {
        first: [(tag, regexp) for tag, regexp in resolvers if tag != "tag:yaml.org,2002:timestamp"]
        for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
    }
    return JsonYamlLoader


def _load_yaml(text: str) -> object:
    import yaml

    loader_class = _loader_class()
    depth = 0
    for event in yaml.parse(text, Loader=loader_class):  # iterative: depth before composing
        if isinstance(event, (yaml.SequenceStartEvent, yaml.MappingStartEvent)):
            depth += 1
            if depth > MAX_DEPTH:
                raise OutOfBounds(f"nesting deeper than {MAX_DEPTH} levels")
        elif isinstance(event, (yaml.SequenceEndEvent, yaml.MappingEndEvent)):
            depth -= 1
    loader = loader_class(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        count = _expanded_nodes(node)
        if count > MAX_YAML_NODES:
            raise OutOfBounds(f"more than {MAX_YAML_NODES:,} nodes once its aliases are expanded")
        data = loader.construct_document(node)
    finally:
        loader.dispose()
    _check_json_types(data)
    return data


def _expanded_nodes(root) -> int:
    """Nodes of a composed YAML document with every alias expanded (aliases share node
    objects, so sizes are memoised per node: linear in the file, not in the expansion)."""
    import yaml

    sizes: dict[int, int] = {}
    stack = [(root, False)]
    while stack:
        node, children_done = stack.pop()
        if id(node) in sizes:
            continue
        if isinstance(node, yaml.ScalarNode):
            sizes[id(node)] = 1
            continue
        children = (
            [c for pair in node.value for c in pair]
            if isinstance(node, yaml.MappingNode)
            else list(node.value)
        )
        if children_done:
            sizes[id(node)] = min(1 + sum(sizes[id(c)] for c in children), MAX_YAML_NODES + 1)
        else:
            stack.append((node, True))
            stack.extend((c, False) for c in children if id(c) not in sizes)
    return sizes[id(root)]


def _check_json_types(data: object) -> None:
    stack = [data]
    while stack:
        node = stack.pop()
        if isinstance(node, dict):
            for key in node:
                if not isinstance(key, (str, int, float, bool)) and key is not None:
                    raise OutOfBounds(
                        f"a key of YAML type {type(key).__name__} (JSON keys are text)"
                    )
            stack.extend(node.values())
        elif isinstance(node, list):
            stack.extend(node)
        elif isinstance(node, float) and not math.isfinite(node):
            continue  # left to the semantic checks, as in JSON
        elif not (node is None or isinstance(node, (str, int, float, bool))):
            raise OutOfBounds(f"a value of YAML type {type(node).__name__} (expected JSON's types)")
