"""Reading any foonkit input, checked: plan JSON, FOON text, FOON JSON variants, domains,
scenes, detections, programs, traces, and folders of them.

``read_document`` never raises on bad content: it returns what it could read and every
diagnostic (structure and semantics, one pass). ``load_document`` is for code that needs the
model: it raises the first error (:func:`raise_first`, the one way foonkit turns diagnostics
into an exception). ``load_plans`` reads the plans a command works on and refuses inputs too
broken to compute with; ``load_tracks`` reads action evidence (detections or IKEA ASM files).
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

from pydantic import BaseModel

from ..diagnostics import Diagnostic, Severity, diag
from ..errors import InputError, ValidationFailed
from ..io.collector import gc_paused
from ..io.foon_json import is_foon_json, read_foon_json
from ..io.foon_text import read_foon_text
from ..io.formats import WRITE_ONLY
from ..io.jsonfile import parse_json, read_text, read_yaml, scan_json
from ..io.plan_reader import read_plan_json, share_values
from ..io.quote import found_text
from ..schema.plan import ActionNode, Plan
from .kinds import KINDS
from .plan import check_plan, normalised
from .structure import structured

if TYPE_CHECKING:
    from ..schema.detections import Detections
    from ..schema.track import Track

#: Extensions read as FOON text.
FOON_TEXT_SUFFIXES = {".txt", ".foon"}
#: Codes meaning "could not be read or parsed at all" (``validate`` exits 2 on them).
UNREADABLE = {"FK001", "FK002", "FK003", "FK006"}
#: Codes meaning "the document's structure is wrong": loading raises ``InputError`` (exit 2);
#: any other error is a broken rule: ``ValidationFailed`` (exit 1).
STRUCTURAL = UNREADABLE | {"FK004", "FK005", "FK010"}
#: Findings that make a plan unusable as input to convert, merge, diff, retrieve or info: what
#: they would compute from it would be wrong. Other findings (a FOON unit without outputs, a
#: cycle in a plan, a state used before it is made) are reported and the command goes on,
#: since real FOON corpora contain them.
BLOCKING = {"FK101", "FK102", "FK103", "FK201", "FK203"}


@dataclass
class Document:
    """What was read from one file."""

    path: str
    kind: str  # plan, network, domain, scene, detections, program, trace, foon-text, ...
    model: BaseModel | None = None
    data: object = None
    diagnostics: list[Diagnostic] = field(default_factory=list)

    @property
    def plan(self) -> Plan | None:
        return self.model if isinstance(self.model, Plan) else None

    @property
    def unreadable(self) -> bool:
        return any(d.code in UNREADABLE for d in self.diagnostics)

    @property
    def errors(self) -> list[Diagnostic]:
        return [d for d in self.diagnostics if d.is_error]


def raise_first(diagnostics: Iterable[Diagnostic], hint: str = "") -> None:
    """Raise the first error of ``diagnostics`` as one line (``InputError`` for an input that
    cannot be read or has the wrong structure, ``ValidationFailed`` for a broken rule), noting
    how many more there are; do nothing when there is no error."""
    errors = [d for d in diagnostics if d.is_error]
    if not errors:
        return
    first = errors[0]
    more = f" (and {len(errors) - 1} more{hint})" if len(errors) > 1 else ""
    error = InputError if first.code in STRUCTURAL else ValidationFailed
    raise error(f"{first.code} {first.message}{more}", where=first.location())


# --------------------------------------------------------------------------- documents


def read_document(path: Path) -> Document:
    """Read and check one file of any supported kind; never raises on bad content. The
    cyclic garbage collector is paused meanwhile (``foonkit.io.collector``)."""
    with gc_paused():
        return _read_document(path)


def _read_document(path: Path) -> Document:
    where = str(path)
    suffix = path.suffix.lower()
    if suffix in WRITE_ONLY:
        message = (
            f"foonkit writes {suffix} files but does not read them; expected a plan (.json), "
            "a FOON file (.txt) or another foonkit document"
        )
        return Document(where, "unknown", diagnostics=[diag("FK006", message, path=where)])
    if suffix in FOON_TEXT_SUFFIXES:
        text, problems = read_text(path)
        if text is None:
            return Document(where, "foon-text", diagnostics=problems)
        plan, problems = read_foon_text(path, text=text, path=where)
        return Document(where, "foon-text", plan, diagnostics=problems + foon_checks(plan, where))
    if suffix in (".yaml", ".yml"):
        data, problems = read_yaml(path)
        if problems and data is None:
            return Document(where, "unknown", diagnostics=problems)
        if isinstance(data, dict) and data.get("kind") is None:
            data = {**data, "kind": "domain"}  # YAML files are domains unless they say otherwise
        doc = document_from_data(data, where, path.parent)
        doc.diagnostics[:0] = problems
        return doc
    text, problems = read_text(path)
    if text is None:
        return Document(where, "unknown", diagnostics=problems)
    plan = read_plan_json(text)  # a plain, valid plan: read one unit at a time
    if plan is None:
        return document_from_json_text(text, where, path.parent)
    del text  # the checks do not need it (370 MB for 678,700 units)
    found = KINDS[plan.kind].check(plan, path=where, folder=path.parent)
    return Document(where, plan.kind, plan, None, found)


def document_from_json_text(text: str, where: str = "", folder: Path | None = None) -> Document:
    """Check a JSON document from its text. Documents of a foonkit kind are validated from the
    text in one pass (their data is never built as Python dicts first, which for a large plan
    would cost more than the plan); FOON JSON and unknown documents are parsed in full."""
    top, problems = scan_json(text, where)
    if top is None:
        return Document(where, "unknown", diagnostics=problems)
    kind = _declared_kind(top)
    if kind is None:
        data, problems = parse_json(text, where)
        if data is None:
            return Document(where, "unknown", diagnostics=problems)
        doc = document_from_data(data, where, folder)
        doc.diagnostics[:0] = problems
        return doc
    else:
        spec = KINDS[kind]
        model, found = structured(
            top, spec.schema, spec.model, where, text, lambda: parse_json(text, where)[0]
        )
        if model is not None:
            if isinstance(model, Plan):
                share_values(model)
            found = spec.check(model, path=where, folder=folder)
        doc = Document(where, kind, model, None, found)
    doc.diagnostics[:0] = problems
    return doc


def _declared_kind(data: object) -> str | None:
    """The foonkit kind a parsed document is checked as: the kind it declares, ``plan`` for
    one with units and no known kind (a wrong kind is then reported), else None."""
    kind = data.get("kind") if isinstance(data, dict) else None
    if isinstance(kind, str) and kind in KINDS:
        return kind
    if isinstance(data, dict) and "units" in data:
        return "plan"
    return None


def foon_checks(plan: Plan, where: str) -> list[Diagnostic]:
    """The plan checks of a FOON file, located as its reader locates: a unit is named by the
    line (or JSON pointer) it was read from. A unit without inputs or outputs is left to the
    reader's own finding (FK013 / FK014), so one fault is reported once. A FOON file is a
    demonstration in its order: a state it revisits (a bowl empty, filled, and emptied again)
    is expected there, so dependency cycles (FK109) are not reported (``foonkit validate
    --all-cycles`` does)."""
    out = []
    actions: dict[str, ActionNode] | None = None  # made when a finding names a unit
    for d in check_plan(plan, path=where, cycles=False):
        if d.code in ("FK104", "FK105", "FK109"):
            continue
        m = re.match(r"/units/(\d+)", d.pointer)
        if m and int(m.group(1)) < len(plan.units):
            if actions is None:
                actions = {a.id: a for a in plan.actions}
            unit = plan.units[int(m.group(1))]
            origin = (actions.get(unit.action) or ActionNode(id="?", label="?")).origin or ""
            place = origin.rpartition(":")[2]
            name = f"the unit at line {place}" if place.isdigit() else f"the unit at {place}"
            message = d.message.replace(f"unit {unit.id!r}", name)
            if place.isdigit():
                d = replace(d, line=int(place), pointer="", message=message)
            elif place:
                d = replace(d, pointer=place, message=message)
        out.append(d)
    return out


def document_from_data(
    data: object, where: str = "", folder: Path | None = None, text: str | None = None
) -> Document:
    """Check parsed ``data`` (read from ``text``, when given) as the kind it declares (or FOON
    JSON)."""
    kind = _declared_kind(data)
    if kind is not None:
        spec = KINDS[kind]
        model, problems = structured(data, spec.schema, spec.model, where, text)
        if model is not None:
            problems = spec.check(model, path=where, folder=folder)
        return Document(where, kind, model, data, problems)
    if is_foon_json(data):
        plan, problems = read_foon_json(data, where)
        return Document(where, "foon-json", plan, data, problems + foon_checks(plan, where))
    kind = data.get("kind") if isinstance(data, dict) else None
    found = f"kind {kind!r}" if kind else f"a JSON {type(data).__name__} without 'kind'"
    return Document(
        where,
        "unknown",
        data=data,
        diagnostics=[
            diag(
                "FK006",
                "expected a foonkit document (kind " + ", ".join(KINDS) + ") or FOON JSON, "
                f"found {found}",
                path=where,
            )
        ],
    )


def load_document(path: str | Path, kind: str | None = None) -> BaseModel:
    """The checked model of the file at ``path``; raises its first error. With ``kind``, a
    document of another kind is an error too."""
    doc = read_document(Path(path))
    raise_first(doc.diagnostics, "; 'foonkit validate' lists them")
    if doc.model is None:
        raise InputError("holds no foonkit document", where=str(path))
    if kind is not None and doc.kind != kind and not (kind == "plan" and doc.kind == "network"):
        raise InputError(f"expected a {kind} document, found a {doc.kind}", where=str(path))
    return doc.model


def load_data(data: object, kind: str, where: str, folder: Path | None = None) -> BaseModel:
    """The checked model of parsed ``data`` that must be of ``kind``; raises its first error."""
    if not isinstance(data, dict) or data.get("kind", kind) != kind:
        found = data.get("kind") if isinstance(data, dict) else type(data).__name__
        raise InputError(f"expected a {kind} document, found {found!r}", where=where)
    doc = document_from_data({**data, "kind": kind}, where, folder)
    raise_first(doc.diagnostics)
    return doc.model


# --------------------------------------------------------------------------- plans


def expand_paths(paths: list[Path]) -> list[tuple[Path, bool]]:
    """(file, found in a folder) for the files named and the plan-like files inside named
    folders (sorted, recursive, hidden files left out)."""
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


def scan(paths: list[Path]) -> tuple[list[tuple[Document, bool]], list[str]]:
    """(document, found in a folder) for every document in the given files and folders, read
    and checked, and the files in folders that were skipped as neither foonkit documents nor
    FOON."""
    docs, skipped = [], []
    for path, in_folder in expand_paths(paths):
        if (
            in_folder
            and path.suffix.lower() in FOON_TEXT_SUFFIXES
            and not looks_like_foon_text(path)
        ):
            skipped.append(str(path))
            continue
        doc = read_document(path)
        if in_folder and is_foreign(doc):
            skipped.append(str(path))
            continue
        docs.append((doc, in_folder))
    return docs, skipped


@dataclass
class LoadedPlans:
    """The plans a command works on, what reading them found, and what was skipped."""

    plans: list[Plan]
    paths: list[str]
    diagnostics: list[Diagnostic]
    skipped: list[str]

    @property
    def errors(self) -> int:
        return sum(d.severity is Severity.ERROR for d in self.diagnostics)

    @property
    def warnings(self) -> int:
        return sum(d.severity is Severity.WARNING for d in self.diagnostics)


def load_plans(paths: list[Path]) -> LoadedPlans:
    """Plans from files and folders, checked once; quaternions within tolerance normalised.

    Raises ``InputError`` for a named file that cannot be read or holds no plan, and
    ``ValidationFailed`` for a plan with a ``BLOCKING`` finding. Files in folders that are
    not plans (JSON Schemas, domains, weights) are skipped and listed.
    """
    with gc_paused():  # see read_document
        return _load_plans(paths)


def _load_plans(paths: list[Path]) -> LoadedPlans:
    plans, where, problems = [], [], []
    docs, skipped = scan(paths)
    for doc, in_folder in docs:
        if doc.plan is None:
            if in_folder and doc.kind in KINDS:  # a domain or scene beside the plans
                skipped.append(doc.path)
                continue
            raise_first(doc.diagnostics)
            raise InputError(f"expected a plan, found a {doc.kind} document", where=doc.path)
        blocking = [d for d in doc.diagnostics if d.code in BLOCKING]
        raise_first(blocking, "; 'foonkit validate' lists them")
        plan = doc.plan
        if plan.metadata.source is None:
            metadata = plan.metadata.model_copy(update={"source": doc.path})
            plan = plan.model_copy(update={"metadata": metadata})
        plans.append(normalised(plan))
        where.append(doc.path)
        problems.extend(doc.diagnostics)
    if not plans:
        raise InputError(
            "no plans found: the folders hold no plan or FOON files",
            where=", ".join(map(str, paths)),
        )
    return LoadedPlans(plans, where, problems, skipped)


# --------------------------------------------------------------------------- evidence


def tracks_from_detections(doc: Detections, path: str) -> dict[str, Track]:
    """``{video: Track}`` of a checked detections document (one or several recordings)."""
    from ..schema.track import track_from_recording  # numpy: only when tracks are read

    stem = Path(path).name
    for suffix in (".gz", ".json", ".detections"):
        stem = stem[: -len(suffix)] if stem.endswith(suffix) else stem
    if doc.recordings is not None:
        return {
            rec.video or f"{stem}_{i}": track_from_recording(rec, rec.video or f"{stem}_{i}", path)
            for i, rec in enumerate(doc.recordings)
        }
    name = doc.video or stem
    return {name: track_from_recording(doc, name, path)}


def load_tracks(path: str | Path, warn=None) -> dict[str, Track]:
    """Action evidence from a detections file or any IKEA ASM file, told apart by content. The
    file is read once; ``warn(message)`` gets what is wrong but readable (a key given twice)."""
    from ..io.ikea_asm import is_ikea_json, read_activitynet, read_ikea

    path = Path(path)
    if path.is_dir():
        raise InputError("is a directory, expected a detections or IKEA ASM file", where=str(path))
    if path.name.lower().endswith((".csv", ".csv.gz")):
        return read_ikea(path)
    text, problems = read_text(path)
    raise_first(problems)
    doc = document_from_json_text(text, str(path), path.parent)
    del text
    for problem in doc.diagnostics:
        if not problem.is_error and warn is not None:
            warn(problem.render())
    if doc.kind == "detections":
        raise_first(doc.diagnostics)
        return tracks_from_detections(doc.model, str(path))
    data = doc.data
    if is_ikea_json(data):
        return read_activitynet(path, data)
    raise_first([d for d in doc.diagnostics if d.code != "FK006"])
    kind = data.get("kind") if isinstance(data, dict) else type(data).__name__
    raise InputError(
        "expected a detections file (kind: detections) or IKEA ASM segments JSON; "
        f"found kind {found_text(kind)}",
        where=str(path),
    )
