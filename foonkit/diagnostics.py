"""Diagnostics: what the validators and readers report about a document.

A diagnostic has a stable code (``FKnnn``, documented in ``CODES``), a severity, a location
(a JSON pointer into a plan, and a line number for text files) and a message. The plain
rendering reads like a linter: ``plan.json:/units/3/inputs/0: FK104 error: ...``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from enum import Enum


class Severity(str, Enum):
    """How bad a diagnostic is."""

    ERROR = "error"  #: the document is invalid
    WARNING = "warning"  #: suspicious but allowed; the document stays valid
    INFO = "info"  #: for the record (e.g. a value that was normalised)


#: Every diagnostic code with its default severity and meaning. README's table is made from it.
CODES: dict[str, tuple[Severity, str]] = {
    # structure: reading and schema
    "FK001": (Severity.ERROR, "file cannot be read (missing, a directory, or no permission)"),
    "FK002": (Severity.ERROR, "file is not valid UTF-8"),
    "FK003": (Severity.ERROR, "file is not valid JSON"),
    "FK004": (Severity.ERROR, "document does not match the JSON Schema"),
    "FK005": (Severity.ERROR, "document does not match the data model (pydantic)"),
    "FK006": (Severity.ERROR, "unknown file kind (expected a plan, domain, scene or FOON text)"),
    # FOON text reading
    "FK010": (Severity.ERROR, "FOON text: malformed line"),
    "FK011": (Severity.WARNING, "FOON text: unusual but readable value (kept as written)"),
    "FK012": (Severity.ERROR, "FOON text or JSON: unit without a motion (skipped)"),
    "FK013": (Severity.ERROR, "FOON text or JSON: unit without output objects (kept)"),
    "FK014": (Severity.ERROR, "FOON text or JSON: unit without input objects (kept)"),
    "FK015": (Severity.WARNING, "FOON text: state line before any object line (ignored)"),
    "FK016": (Severity.WARNING, "FOON text: one id names two different labels"),
    "FK017": (Severity.ERROR, "FOON JSON: malformed value (that part is skipped or read as empty)"),
    "FK018": (Severity.WARNING, "FOON JSON: unknown key (ignored) or missing key (read as empty)"),
    "FK019": (Severity.WARNING, "FOON text or JSON: no functional units found (empty or not FOON)"),
    "FK020": (Severity.WARNING, "JSON: a key given twice in one object (the last one counts)"),
    # graph structure
    "FK101": (Severity.ERROR, "duplicate id"),
    "FK102": (Severity.ERROR, "dangling reference: the id names no node"),
    "FK103": (
        Severity.ERROR,
        "reference of the wrong kind (edges must run object -> action -> object)",
    ),
    "FK104": (Severity.ERROR, "unit without outputs"),
    "FK105": (Severity.ERROR, "unit without inputs"),
    "FK106": (Severity.ERROR, "action node used by no unit or by more than one"),
    "FK107": (Severity.WARNING, "object node used by no unit"),
    "FK108": (Severity.ERROR, "cycle in a plan"),
    "FK109": (Severity.WARNING, "cycle in a network (allowed: e.g. a mixer turned on and off)"),
    "FK110": (Severity.ERROR, "role binds an object that is not an input or output of the unit"),
    "FK111": (Severity.WARNING, "the same object appears twice on one side of a unit"),
    # values
    "FK201": (Severity.ERROR, "pose is not finite"),
    "FK202": (Severity.WARNING, "quaternion not unit length within tolerance: normalised"),
    "FK203": (Severity.ERROR, "quaternion far from unit length (or zero)"),
    "FK204": (Severity.ERROR, "frame span out of order (start > end) or negative"),
    "FK205": (Severity.ERROR, "confidence or success rate outside [0, 1] or not finite"),
    # semantics
    "FK301": (Severity.ERROR, "object state not available: neither initial nor produced earlier"),
    # domains and detections
    "FK401": (Severity.ERROR, "action not declared in the domain"),
    "FK402": (Severity.ERROR, "object class not declared in the domain"),
    "FK403": (Severity.ERROR, "role missing or bound to an object of the wrong class"),
    "FK404": (Severity.ERROR, "precondition not met"),
    "FK405": (Severity.ERROR, "instance count exceeded"),
    "FK406": (Severity.WARNING, "state not declared for the object class"),
    "FK407": (Severity.ERROR, "output state differs from the domain's effect"),
    "FK408": (Severity.ERROR, "object starts in a state the domain does not allow initially"),
    "FK409": (Severity.ERROR, "domain file: a reference to an undeclared class, state or action"),
    "FK410": (Severity.ERROR, "domain file: a dataset label both mapped and ignored"),
    "FK411": (Severity.ERROR, "detections: frames out of order or repeated"),
    "FK412": (Severity.ERROR, "detections: a score is not finite or negative"),
    "FK413": (Severity.ERROR, "detections: probabilities do not match the class list"),
    "FK414": (Severity.ERROR, "detections: segments out of order or overlapping"),
    "FK415": (Severity.ERROR, "detections: a label not in the class list"),
    "FK416": (Severity.ERROR, "detections: no frames or segments"),
    "FK417": (
        Severity.WARNING,
        "plan does not reach the domain's goal (parts not in their assembled state)",
    ),
    "FK418": (
        Severity.ERROR,
        "detections: a video name that is repeated or holds a control character",
    ),
    "FK419": (
        Severity.ERROR,
        "domain file: more instances or decoder states than foonkit decodes (see Limits)",
    ),
    # scenes
    "FK501": (
        Severity.ERROR,
        "scene: a file it names (furniture, part model) is missing or unreadable",
    ),
    "FK502": (Severity.ERROR, "scene: part id not in the furniture file"),
    "FK503": (Severity.ERROR, "scene: part with neither a placement nor a placement range"),
    "FK504": (Severity.ERROR, "scene: empty placement range (a minimum above its maximum)"),
    "FK505": (Severity.ERROR, "scene: duplicate part id or camera name"),
    "FK506": (Severity.ERROR, "scene: camera near clip not below far clip"),
    "FK507": (Severity.WARNING, "scene: camera principal point outside the image"),
    "FK508": (Severity.ERROR, "scene: pose not in the world frame"),
    "FK509": (Severity.WARNING, "scene: furniture part missing from the scene (it stays out)"),
    "FK510": (Severity.ERROR, "scene: a number is not finite"),
    "FK511": (
        Severity.ERROR,
        "scene: a file it names is outside the scene's folder (absolute, '..' or a link out)",
    ),
}


@dataclass(frozen=True)
class Diagnostic:
    """One finding about one place in one document."""

    code: str
    severity: Severity
    message: str
    pointer: str = ""  # JSON pointer ("/units/3/inputs/0"); "" = the whole document
    line: int | None = None  # 1-based line for text inputs
    path: str = ""  # the file it is about

    def __post_init__(self) -> None:
        if self.code not in CODES:
            raise ValueError(f"undocumented diagnostic code {self.code!r}")

    @property
    def is_error(self) -> bool:
        return self.severity is Severity.ERROR

    def location(self) -> str:
        """``file:line`` for text, ``file:/pointer`` for JSON, ``file`` for the whole file."""
        where = self.path or "<input>"
        if self.line is not None:
            where += f":{self.line}"
        if self.pointer:
            where += f":{self.pointer}"
        return where

    def render(self) -> str:
        return f"{self.location()}: {self.code} {self.severity.value}: {self.message}"

    def to_json(self) -> dict:
        data = asdict(self)
        data["severity"] = self.severity.value
        del data["path"]
        return data


def json_pointer(parts) -> str:
    """JSON pointer (RFC 6901) from path parts: ``["units", 3]`` -> ``/units/3``."""
    return "".join("/" + str(p).replace("~", "~0").replace("/", "~1") for p in parts)


def diag(code: str, message: str, **where) -> Diagnostic:
    """A diagnostic with the code's default severity."""
    return Diagnostic(code=code, severity=CODES[code][0], message=message, **where)


def with_path(diagnostics, path: str) -> list[Diagnostic]:
    """The same diagnostics, all naming ``path``."""
    from dataclasses import replace

    return [replace(d, path=path) for d in diagnostics]


def codes_table() -> str:
    """The Markdown table of every code (README.md carries it between the codes markers)."""
    rows = ["| code | severity | meaning |", "|---|---|---|"]
    rows += [f"| {code} | {sev.value} | {text} |" for code, (sev, text) in sorted(CODES.items())]
    return "\n".join(rows)


def update_readme(path) -> bool:
    """Rewrite the codes table in README ``path``; True when it changed."""
    from pathlib import Path

    path = Path(path)
    text = path.read_text(encoding="utf-8")
    start, end = "<!-- codes:start -->", "<!-- codes:end -->"
    head, _, rest = text.partition(start)
    _, _, tail = rest.partition(end)
    new = f"{head}{start}\n{codes_table()}\n{end}{tail}"
    if new != text:
        path.write_text(new, encoding="utf-8")
    return new != text


if __name__ == "__main__":  # python -m foonkit.diagnostics README.md
    import sys

    print(
        "updated" if update_readme(sys.argv[1] if len(sys.argv) > 1 else "README.md") else "current"
    )
