"""Read any foonkit input: plan JSON, FOON text, FOON JSON variants, domains, scenes,
detections, and folders of them.

``read_document`` never raises on bad content: it returns what it could read and the
diagnostics. ``load_plans`` is for commands that need plans: it raises ``InputError`` when a
file cannot be read at all, and hands back the read diagnostics for the caller to report.
"""

from __future__ import annotations

import importlib
import re
from dataclasses import dataclass, field
from pathlib import Path

from ..diagnostics import Diagnostic, diag
from ..errors import InputError
from ..schema import Plan
from .jsonfile import read_json, read_text
from .plan_json import plan_from_data

#: Extensions read as FOON text.
FOON_TEXT_SUFFIXES = {".txt", ".foon"}
#: Document kinds other than plans, and the function that validates their data.
DOCUMENT_VALIDATORS = {
    "domain": "foonkit.domains.check:validate_domain_data",
    "scene": "foonkit.scene.validate:validate_scene_data",
    "detections": "foonkit.io.detections:validate_detections_data",
}
#: Codes meaning "could not be read or parsed at all" (``validate`` exits 2 on them).
UNREADABLE = {"FK001", "FK002", "FK003", "FK006"}


@dataclass
class Document:
    """What was read from one file."""

    path: str
    kind: str  # plan, network, domain, scene, detections, foon-text, unknown
    plan: Plan | None = None
    data: object = None
    diagnostics: list[Diagnostic] = field(default_factory=list)

    @property
    def unreadable(self) -> bool:
        return any(d.code in UNREADABLE for d in self.diagnostics)


def _validator(kind: str):
    module, _, name = DOCUMENT_VALIDATORS[kind].partition(":")
    try:
        return getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError):
        return None


def expand_paths(paths: list[Path]) -> list[tuple[Path, bool]]:
    """(file, found in a folder) for the files named and the plan-like files inside named
    folders (sorted, recursive)."""
    files = []
    for path in paths:
        if path.is_dir():
            found = sorted(
                p
                for p in path.rglob("*")
                if p.is_file()
                and p.suffix.lower() in FOON_TEXT_SUFFIXES | {".json"}
                and not p.name.startswith(".")
            )
            if not found:
                raise InputError("folder holds no .json or FOON .txt files", where=str(path))
            files.extend((p, True) for p in found)
        else:
            files.append((path, False))
    return files


_FOON_LINE = re.compile(r"(//|[OSM]\d*\t)")


def looks_like_foon_text(path: Path) -> bool:
    """Whether the file's first meaningful line is a FOON line (for folder scans: a folder may
    also hold weights or index files, which are not FOON graphs)."""
    try:
        with open(path, encoding="utf-8", errors="replace") as handle:
            for line in handle:
                if line.strip() and not line.startswith("#"):
                    return _FOON_LINE.match(line) is not None
    except OSError:
        return True  # let the reader report it
    return True


def is_foreign(doc: Document) -> bool:
    """A file found in a folder that is neither a foonkit document nor FOON (a JSON Schema,
    a config file): folder scans skip it."""
    return doc.kind == "unknown" and any(d.code == "FK006" for d in doc.diagnostics)


def read_document(path: Path) -> Document:
    """Read one file of any supported kind."""
    where = str(path)
    suffix = path.suffix.lower()
    if suffix in FOON_TEXT_SUFFIXES:
        from .foon_text import read_foon_text

        text, problems = read_text(path)
        if text is None:
            return Document(where, "foon-text", diagnostics=problems)
        plan, problems = read_foon_text(path, text=text, path=where)
        return Document(where, "foon-text", plan=plan, diagnostics=problems)
    if suffix in (".yaml", ".yml"):
        return _read_yaml(path)
    data, problems = read_json(path)
    if data is None:
        return Document(where, "unknown", diagnostics=problems)
    return document_from_data(data, where)


def document_from_data(data: object, where: str) -> Document:
    kind = data.get("kind") if isinstance(data, dict) else None
    if kind in ("plan", "network") or (isinstance(data, dict) and "units" in data):
        plan, problems = plan_from_data(data, where)
        return Document(where, kind or "plan", plan=plan, data=data, diagnostics=problems)
    if kind in DOCUMENT_VALIDATORS:
        validator = _validator(kind)
        if validator is None:
            return Document(
                where,
                kind,
                data=data,
                diagnostics=[
                    diag(
                        "FK006",
                        f"{kind} documents cannot be checked: this foonkit has no {kind} "
                        "support installed",
                        path=where,
                    )
                ],
            )
        return Document(where, kind, data=data, diagnostics=validator(data, where))
    from .foon_json import is_foon_json, read_foon_json

    if is_foon_json(data):
        plan, problems = read_foon_json(data, where)
        return Document(where, "foon-json", plan=plan, data=data, diagnostics=problems)
    found = f"kind {kind!r}" if kind else f"a JSON {type(data).__name__} without 'kind'"
    return Document(
        where,
        "unknown",
        data=data,
        diagnostics=[
            diag(
                "FK006",
                "expected a foonkit document (kind plan, network, "
                + ", ".join(DOCUMENT_VALIDATORS)
                + ") or FOON JSON, found "
                + found,
                path=where,
            )
        ],
    )


def _read_yaml(path: Path) -> Document:
    import yaml

    where = str(path)
    text, problems = read_text(path)
    if text is None:
        return Document(where, "unknown", diagnostics=problems)
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = mark.line + 1 if mark is not None else None
        return Document(
            where,
            "unknown",
            diagnostics=[
                diag(
                    "FK003", f"expected YAML: {getattr(exc, 'problem', exc)}", line=line, path=where
                )
            ],
        )
    if isinstance(data, dict) and data.get("kind") is None:
        data = {**data, "kind": "domain"}  # YAML files are domains unless they say otherwise
    return document_from_data(data, where)


def load_plans(paths: list[Path]) -> tuple[list[tuple[str, Plan]], list[Diagnostic], list[str]]:
    """(file, plan) pairs from files and folders, the read diagnostics (FOON text quirks, ...),
    and the files in folders that were skipped as not plans. Raises ``InputError`` for a named
    file that cannot be read or holds no plan."""
    plans, problems, skipped = [], [], []
    for path, in_folder in expand_paths(paths):
        if (
            in_folder
            and path.suffix.lower() in FOON_TEXT_SUFFIXES
            and not looks_like_foon_text(path)
        ):
            skipped.append(str(path))
            continue
        doc = read_document(path)
        if doc.plan is None:
            if in_folder and (is_foreign(doc) or doc.kind in DOCUMENT_VALIDATORS):
                skipped.append(str(path))
                continue
            first = next((d for d in doc.diagnostics if d.is_error), None)
            if first is None:
                raise InputError(f"expected a plan, found a {doc.kind} document", where=str(path))
            raise InputError(f"{first.code} {first.message}", where=first.location())
        plan = doc.plan
        if plan.metadata.source is None:
            plan = plan.model_copy(
                update={"metadata": plan.metadata.model_copy(update={"source": str(path)})}
            )
        plans.append((str(path), plan))
        problems.extend(doc.diagnostics)
    if not plans:
        raise InputError(
            "no plans found: the folders hold no plan or FOON files",
            where=", ".join(map(str, paths)),
        )
    return plans, problems, skipped
