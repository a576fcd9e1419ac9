"""FOON text files: one reader for every dialect in the wild, one writer (FOON-111 style).

A FOON text file is a list of functional units separated by ``//`` lines. A unit is its
input object lines (each followed by its state lines), one motion line, then its output
object lines. Fields are separated by tabs. The dialects this reader accepts, and how each
rule is read:

Lines
    * ``O<id>\\tlabel[\\tflag][\\t('!' | category)]...``: an object. ``<id>`` is optional
      (label-only files such as sadman3's ``FOON.txt`` write ``O\\tonion``); placeholder ids
      (``O1`` on every line, ``universal_FOON.txt``) are accepted too. The line kind is decided
      by the first field only (``O``, ``S`` or ``M`` followed by digits or nothing), so a
      capital "O" inside a label never confuses the parser.
    * ``flag``: ``1`` = the object moves in the action (``UnitObject.moving``), ``0`` = it
      does not; missing (label-only dialects) = 0. ``00`` (one line of FOON-111) is read as 0
      with an FK011 warning; anything else is FK010 and read as 0.
    * Fields after the flag: ``!`` marks a goal object (``ObjectNode.goal``); any other
      non-empty value is the dish category (FOON-111's 4th field, ``ObjectNode.category``),
      kept as written.
    * A label ``name#k`` (k a positive integer) is read as ``label=name, instance=k`` (that is
      how the writer stores foonkit's instances; no FOON file in the wild uses ``#``).
    * ``S<id>\\tlabel[\\t'[' related ']'][\\t'{' item(,item)* '}']``: a state of the object
      line above it. ``[...]`` names a related object, ``{...}`` lists contents/ingredients;
      both may appear on any state, in either order (the 2017 dialect puts ``{...}`` on states
      other than ``contains``). Empty trailing fields (the 2017 dialect's trailing tabs) are
      ignored. Contents items are stripped of surrounding spaces; duplicates are kept.
      A third field without brackets is read as a related object (FK011).
    * ``M<id>\\tlabel['*'][\\ttimes][\\tentity\\tsuccess_rate]``: the motion. ``*`` marks a
      composite unit (``ActionNode.composite``). ``times`` is ``start\\tend`` (FOON-111, 2017,
      MPII decimal seconds) or one field ``<start,end>``, ``<start-end>`` or ``<Assumed>``
      (foon_to_pddl, olp_llm, sadman3). ``<X>`` without a separator means start = end = X.
      Times are kept exactly as written (``Assumed`` too); a value that is not ``Assumed`` (in any
      case), ``m:ss``, ``m:ss:cc``, ``h:mm:ss`` or decimal seconds (``Assume``, ``1:116``,
      ``3:0s7``) gets an FK011 warning. Several intervals (``<1:00-1:04,1:05-1:07>``) are kept
      whole in ``start_time`` (``end_time`` = None); so is a bracket field that is not an
      interval at all (an unclosed ``<Assumed``), with an FK011 warning.
      ``entity`` and ``success_rate`` (weighted FOON) go to the action node.
    * ``//``: ends a unit. ``#...``: a comment; ``# Source:\\t<url>`` lines are collected in
      ``metadata.extra["sources"]``, other comments in ``metadata.extra["header"]``.
      Blank lines are skipped. CRLF, LF and CR line ends (also mixed) are all accepted.

Units
    * A unit without a motion line is skipped (FK012): which objects are inputs and which
      outputs cannot be told (FOON-111 0083).
    * A unit without output objects is kept (FK013), one without inputs too (FK014), so that
      validation also flags them (FOON-111 0018).
    * A second motion line before ``//`` (a missing separator) is FK010: the unit read so far
      is closed and a new one begins with no inputs.
    * A file that ends without a final ``//`` is fine. A file without any unit (empty) is an
      FK019 warning.

Graph
    Within one file, object occurrences that are identical at FOON level 3 (label, instance,
    states with related objects and contents; ``foonkit.graph.identity.object_key``) are one
    object node, so units link into a graph. ``goal`` is set on the node when any occurrence
    has ``!``; the category is the first one seen (a conflicting one is FK011). The motion
    flag stays per occurrence. Each unit has its own action node. Ids: objects ``o1, o2, ...``
    in first-appearance order, actions ``a1, ...``, units ``u1, ...``. The ids written in the
    file are not kept; an id that names two labels is reported once (FK016).

Reading never raises on content: a file that cannot be read or is not UTF-8 gives a plan with
no units and an FK001 / FK002 diagnostic. Every malformed line gives a diagnostic with the
path and 1-based line, what was expected and what was found, and reading goes on.
"""

from __future__ import annotations

import functools
import math
import re
from collections.abc import Iterator
from pathlib import Path

from ..diagnostics import Diagnostic, diag, with_path
from ..errors import InputError
from ..schema import ActionNode, FunctionalUnit, Metadata, ObjectNode, Plan
from ..schema.plan import UnitObject
from .collector import gc_paused
from .jsonfile import read_text

_TIME = re.compile(r"(?i:assumed)|\d+(?::\d\d){1,2}(?:\.\d+)?|\d+(?:\.\d+)?", re.ASCII)
_CLOCK = r"\d+(?::\d\d){1,2}(?:\.\d+)?"
#: several intervals of one motion, ``<0:46-0:48,0:52-0:54>`` (FOON-111 writes them so)
_INTERVALS = re.compile(
    rf"\s*{_CLOCK}\s*-\s*{_CLOCK}\s*(?:,\s*{_CLOCK}\s*-\s*{_CLOCK}\s*)+", re.ASCII
)
_INSTANCE = re.compile(r"(.+)#([1-9]\d*)", re.ASCII | re.DOTALL)


def is_regular_time(value: str) -> bool:
    """``Assumed``, ``m:ss``, ``m:ss:cc``, ``h:mm:ss`` (each with optional decimals, as foonkit
    writes ``m:ss.cc``) or decimal seconds."""
    return _TIME.fullmatch(value) is not None


def split_instance(label: str) -> tuple[str, int | None]:
    """``'leg#2'`` -> ``('leg', 2)``; any other label -> ``(label, None)``."""
    if "#" in label:
        m = _INSTANCE.fullmatch(label)
        if m:
            return m.group(1), int(m.group(2))
    return label, None


def split_composite(label: str) -> tuple[str, bool]:
    """``'pour*'`` -> ``('pour', True)``: a trailing ``*`` marks a composite unit."""
    if label.endswith("*"):
        return label.rstrip("*").rstrip(), True
    return label, False


def _lines(text: str, chunk: int = 1 << 20) -> Iterator[str]:
    """The lines of ``text`` (``\n`` ends), split a chunk at a time: a large file's lines are
    never all in memory at once."""
    start, size = 0, len(text)
    while start <= size:
        end = text.find("\n", start + chunk)
        end = size if end < 0 else end
        yield from text[start:end].split("\n")
        start = end + 1


_SEPARATOR = "\n//\n"


def _blocks(text: str, chunk: int = 1 << 20) -> Iterator[str]:
    """The text between ``//`` lines (``\n//\n``), split a chunk at a time: a large file's
    units are never all in memory at once. Every block is read as lines, so a block that holds
    a ``//`` line of another form (or two in a row at a chunk's end) reads the same."""
    start, size = 0, len(text)
    while True:
        end = text.find(_SEPARATOR, start + chunk)
        if end < 0:
            yield from text[start:size].split(_SEPARATOR)
            return
        yield from text[start:end].split(_SEPARATOR)
        start = end + len(_SEPARATOR)


class _RawObject:
    """One object occurrence as written, before it is matched to a node."""

    __slots__ = ("label", "instance", "moving", "goal", "category", "states", "line")

    def __init__(self, label, instance, moving, goal, category, line):
        self.label, self.instance = label, instance
        self.moving, self.goal, self.category = moving, goal, category
        self.states: list[tuple] = []  # (label, related | None, contents tuple | None)
        self.line = line

    def key(self) -> tuple:
        # Must equal foonkit.graph.identity.object_key(node, 3) of the node built from it
        # (checked by the tests); computed from the raw tuples to avoid building models.
        states = self.states
        if not states:
            return (self.label, self.instance or 0, ())
        if len(states) == 1:
            s = states[0]
            return (
                self.label,
                self.instance or 0,
                ((s[0], s[1] or "", tuple(sorted(s[2])) if s[2] else ()),),
            )
        return (
            self.label,
            self.instance or 0,
            tuple(sorted((s[0], s[1] or "", tuple(sorted(s[2])) if s[2] else ()) for s in states)),
        )


class _Unit:
    __slots__ = ("inputs", "motion", "outputs", "first_line")

    def __init__(self, first_line: int):
        self.inputs: list[_RawObject] = []
        self.motion: dict | None = None
        self.outputs: list[_RawObject] = []
        self.first_line = first_line


#: Fields every unit the builder makes sets (one set shared by them all; see ``FoonBuilder``).
_UNIT_FIELDS = {"id", "inputs", "action", "outputs"}
#: Action nodes validated at a time (their plain data is dropped once they are models).
_ACTION_BATCH = 20_000


_new, _set = object.__new__, object.__setattr__


def made_unit(unit_id: str, inputs: list, action: str, outputs: list) -> FunctionalUnit:
    """``FunctionalUnit.model_construct(_UNIT_FIELDS, id=..., ...)`` without its generic
    steps (defaults, aliases, extras: a unit has none), which cost more than the unit; the
    tests check that both give the same model."""
    unit = _new(FunctionalUnit)
    _set(unit, "__dict__", {"id": unit_id, "inputs": inputs, "action": action, "outputs": outputs})
    _set(unit, "__pydantic_fields_set__", _UNIT_FIELDS)
    _set(unit, "__pydantic_extra__", None)
    _set(unit, "__pydantic_private__", None)
    return unit


@functools.cache
def _action_list():
    from pydantic import TypeAdapter

    return TypeAdapter(list[ActionNode])


class FoonBuilder:
    """Builds a plan from FOON units one at a time: shares object nodes at level 3, numbers ids.

    Used by the text reader and by ``foonkit.io.foon_json``. ``close`` takes a finished unit
    (raw objects and a motion dict) and reports, at the given line or JSON pointer, why it
    cannot be a unit (no motion: skipped) or what is missing (no inputs or outputs: kept).

    Memory is what limits the size of network foonkit can read, so the builder keeps a unit
    small: a unit's inputs and outputs are shared ``UnitObject`` values (one per object node
    and motion flag: a unit refers to them, as it refers to object nodes by id), units are made
    directly from what the reader checked (``model_construct``; the reader is their validator)
    with one shared set of given fields, repeated texts (labels, times) are one string, and
    action nodes are validated in batches so their plain data never piles up. Plan models are
    not changed in place anywhere in foonkit (``model_copy`` makes changed copies), so sharing
    is safe.
    """

    def __init__(self, path: str):
        self.path = path
        self.diagnostics: list[Diagnostic] = []
        self.sources: list[str] = []
        self.header: list[str] = []
        self.extra: dict = {}
        self.node_ids: dict[tuple, str] = {}
        self.nodes: dict[str, dict] = {}  # id -> id, label, instance, states, goal, category
        self.actions: list[ActionNode] = []
        self.pending_actions: list[dict] = []  # plain data of action nodes not yet validated
        self.units: list[FunctionalUnit] = []
        self.refs: dict[tuple[str, bool], UnitObject] = {}  # shared unit inputs and outputs
        self.texts: dict[str, str] = {}  # one string per repeated text (labels, times)
        self.closed: tuple | None = None  # the last unit closed, with its two sides

    def report(self, code: str, line: int | None, message: str, pointer: str = "") -> None:
        self.diagnostics.append(diag(code, message, line=line, pointer=pointer, path=self.path))

    def close(
        self, unit: _Unit, line: int | None = None, pointer: str = "", what: str = ""
    ) -> None:
        """Turn a finished unit into model objects (or report why it cannot be one)."""
        if unit.motion is None or not unit.inputs or not unit.outputs:
            what = what or f"the unit that began at line {unit.first_line}"
        if unit.motion is None:
            if unit.inputs or pointer:
                self.report(
                    "FK012",
                    line,
                    f"{what} has no motion (expected one between its inputs and outputs); "
                    "unit skipped",
                    pointer,
                )
            return
        if not unit.inputs:
            self.report("FK014", line, f"{what} has no input objects", pointer)
        if not unit.outputs:
            self.report("FK013", line, f"{what} has no output objects", pointer)
        inputs = [self.ref(o) for o in unit.inputs]
        outputs = [self.ref(o) for o in unit.outputs]
        self.add_unit(unit.first_line, unit.motion, inputs, outputs, pointer)
        self.closed = (unit, inputs, outputs)

    def add_unit(
        self, first_line: int, motion: dict, inputs: list, outputs: list, pointer: str = ""
    ) -> None:
        """Add the unit whose sides are ``inputs`` and ``outputs`` (``UnitObject`` lists, which
        units with the same side may share) and whose action node is ``motion``."""
        n = len(self.units) + 1
        origin = f"{self.path}:{pointer}" if pointer else f"{self.path}:{first_line}"
        texts = self.texts
        for key in ("label", "start_time", "end_time"):
            value = motion.get(key)
            if value is not None:
                motion[key] = texts.setdefault(value, value)
        action_id = f"a{n}"
        motion["id"], motion["origin"] = action_id, origin if self.path else None
        self.pending_actions.append(motion)
        if len(self.pending_actions) >= _ACTION_BATCH:
            self.flush_actions()
        self.units.append(made_unit(f"u{n}", inputs, action_id, outputs))

    def flush_actions(self) -> None:
        """Validate the pending action nodes and keep only their models (which share one set
        of given fields per distinct set: see the class docstring)."""
        if not self.pending_actions:
            return
        given: dict[frozenset, set] = {}
        for action in _action_list().validate_python(self.pending_actions):
            fields = action.__pydantic_fields_set__
            shared = given.setdefault(frozenset(fields), fields)
            if shared is not fields:
                object.__setattr__(action, "__pydantic_fields_set__", shared)
            self.actions.append(action)
        self.pending_actions = []

    def ref(self, obj: _RawObject) -> UnitObject:
        key = obj.key()
        node_id = self.node_ids.get(key)
        if node_id is None:
            node_id = self.node_ids[key] = f"o{len(self.nodes) + 1}"
            self.nodes[node_id] = {
                "id": node_id,
                "label": obj.label,
                "instance": obj.instance,
                "states": obj.states,
                "goal": obj.goal,
                "category": obj.category,
            }
        else:
            node = self.nodes[node_id]
            if obj.goal:
                node["goal"] = True
            if obj.category is not None:
                if node["category"] is None:
                    node["category"] = obj.category
                elif node["category"] != obj.category:
                    self.report(
                        "FK011",
                        obj.line,
                        f"this object was given dish category {node['category']!r} before, "
                        f"{obj.category!r} here; kept the first",
                    )
        shared = self.refs.get((node_id, obj.moving))
        if shared is None:
            shared = UnitObject.model_construct(object=node_id, moving=obj.moving)
            self.refs[node_id, obj.moving] = shared
        return shared

    def plan(self) -> Plan:
        """The plan: object nodes validated in one pass over plain data, with the units and
        action nodes made so far."""
        self.flush_actions()
        objects = [
            {
                **n,
                "states": [
                    {
                        "label": s[0],
                        "related": s[1],
                        "contents": None if s[2] is None else list(s[2]),
                    }
                    for s in n["states"]
                ],
            }
            for n in self.nodes.values()
        ]
        extra: dict = dict(self.extra)
        if self.sources:
            extra["sources"] = self.sources
        if self.header:
            extra["header"] = self.header
        name = Path(self.path).stem if self.path else None
        return Plan.model_validate(
            {
                "kind": "network",
                "metadata": {"name": name, "source": self.path or None, "extra": extra},
                "objects": objects,
                "actions": self.actions,
                "units": self.units,
            }
        )


class _Reader(FoonBuilder):
    """A single pass over the lines of one file."""

    def __init__(self, path: str):
        super().__init__(path)
        # FOON ids seen: kind -> id -> label; ids already reported as conflicting
        self.ids: dict[str, dict[str, str]] = {"O": {}, "S": {}, "M": {}}
        self.id_conflicts: set[tuple[str, str]] = set()
        self.time_ok: dict[str, bool] = {}
        # (id, label field) of motion lines read without diagnostics -> (label, composite)
        self.motion_heads: dict[tuple[str, str], tuple[str, bool]] = {}

    def check_id(self, kind: str, ident: str, label: str, line: int) -> None:
        known = self.ids[kind]
        previous = known.get(ident)
        if previous is None:
            known[ident] = label
        elif previous != label and (kind, ident) not in self.id_conflicts:
            self.id_conflicts.add((kind, ident))
            self.report(
                "FK016",
                line,
                f"{kind}{ident} names {previous!r} earlier and {label!r} here; the labels are "
                f"what counts (further conflicts for {kind}{ident} are not reported)",
            )

    # -- the pass ------------------------------------------------------------------------------
    def read(self, text: str) -> None:
        """One pass over ``text``, a unit (the lines between two ``//`` lines) at a time.

        The objects on one side of a unit ("O220 beer 0 / S215 no state ..." before or after
        the motion line) repeat across a network's units. A side read once without any
        diagnostic, of object and state lines only, with no goal or category, reads as the
        same list of unit objects again: such a unit is made from that list and its motion
        line, without going over its object lines. Every other unit is read line by line.
        """
        text = text.replace("\r\n", "\n").replace("\r", "\n")
        self.unit: _Unit | None = None
        self.obj: _RawObject | None = None
        self.skipping = False  # the current object line was malformed: drop its state lines
        self.seen: dict[str, tuple] = {}  # O and S lines read without diagnostics -> what they read
        self.sides: dict[str, list] = {}  # a side's text -> its unit objects (see above)
        self.candidate: tuple | None = None  # the sides of the block read line by line
        lineno = 0
        for index, block in enumerate(_blocks(text)):
            if index:
                lineno += 1  # the "//" line between two blocks
                self.separator(lineno)
            count = block.count("\n") + 1
            if not self.known_unit(block, lineno + 1):
                self.read_block(block, lineno)
            lineno += count
        if self.unit is not None:
            self.close(self.unit, lineno)

    def separator(self, lineno: int) -> None:
        """A ``//`` line: the unit read so far ends."""
        if self.unit is not None:
            self.close(self.unit, lineno)
            self.remember()
        self.unit, self.obj, self.skipping = None, None, False

    def known_unit(self, block: str, first_line: int) -> bool:
        """Make the unit of ``block`` from sides read before, when it is such a unit."""
        self.candidate = None
        m = block.find("\nM")
        end = block.find("\n", m + 1) if m >= 0 else -1
        if end < 0:
            return False
        before, after = block[:m], block[end + 1 :]
        self.candidate = (before, after, len(self.diagnostics))
        inputs, outputs = self.sides.get(before), self.sides.get(after)
        if inputs is None or outputs is None:
            return False
        fields = block[m + 1 : end].split("\t")
        ident = fields[0].strip()[1:]
        if ident and not (ident.isascii() and ident.isdigit()):
            return False
        self.candidate = None
        motion = self.motion_line(fields, ident, first_line + before.count("\n") + 1)
        self.add_unit(first_line, motion, inputs, outputs)
        return True

    def remember(self) -> None:
        """After a block read line by line: keep its sides when they may be reused (read
        without diagnostics, object and state lines only, no goal or category)."""
        candidate, closed = self.candidate, self.closed
        if candidate is None or closed is None:
            return
        before, after, diagnostics = candidate
        unit, inputs, outputs = closed
        if len(self.diagnostics) != diagnostics or any(
            o.goal or o.category is not None for o in (*unit.inputs, *unit.outputs)
        ):
            return
        for side, refs in ((before, inputs), (after, outputs)):
            if side not in self.sides and all(line[:1] in "OS" for line in side.split("\n")):
                self.sides[side] = refs

    def read_block(self, block: str, before: int) -> None:
        """Read the lines of ``block`` (the last line before it is ``before``) one by one."""
        unit, obj, skipping, seen = self.unit, self.obj, self.skipping, self.seen
        for lineno, raw in enumerate(block.split("\n"), before + 1):
            if not raw or raw[0] in " \t":
                raw = raw.strip()
                if not raw:
                    continue
            first = raw[0]
            if first == "/" and raw.startswith("//"):
                if raw != "//" and raw[2:].strip():
                    self.report(
                        "FK011", lineno, f"expected '//' alone, found {raw!r}; read as '//'"
                    )
                if unit is not None:
                    self.close(unit, lineno)
                unit, obj, skipping = None, None, False
                continue
            if first == "#":
                self.comment(raw[1:].strip())
                continue
            # Object and state lines repeat a lot ("S215\tno state"): a line read once without
            # any diagnostic reads the same again (its id was checked the first time).
            hit = seen.get(raw)
            if hit is None:
                fields = raw.split("\t")
                head = fields[0].strip()
                ident = head[1:]
                if first not in "OSM" or (ident and not (ident.isascii() and ident.isdigit())):
                    self.report(
                        "FK010",
                        lineno,
                        "expected a line starting with O, S or M (optionally followed by an id "
                        f"number), '//' or '#', found {head[:40]!r}; line ignored",
                    )
                    continue
            if first == "O":
                if unit is None:
                    unit = _Unit(lineno)
                if hit is None:
                    before = len(self.diagnostics)
                    hit = self.object_line(fields, ident, lineno)
                    if hit is not None and len(self.diagnostics) == before:
                        seen[raw] = hit
                if hit is None:
                    obj, skipping = None, True
                else:
                    obj, skipping = _RawObject(*hit, lineno), False
                    (unit.inputs if unit.motion is None else unit.outputs).append(obj)
            elif first == "S":
                if obj is None:
                    if not skipping:
                        self.report(
                            "FK015",
                            lineno,
                            "expected an object line (O) before this state line, found none "
                            "since the unit began or since its motion line; state ignored",
                        )
                    continue
                if hit is None:
                    before = len(self.diagnostics)
                    hit = self.state_line(fields, ident, lineno)
                    if hit is not None and len(self.diagnostics) == before:
                        seen[raw] = hit
                if hit is not None:
                    obj.states.append(hit)
            else:  # M
                if unit is None:
                    unit = _Unit(lineno)
                elif unit.motion is not None:
                    self.report(
                        "FK010",
                        lineno,
                        f"expected '//' before a second motion line (the unit began at line "
                        f"{unit.first_line}); closed that unit here and began a new one",
                    )
                    self.close(unit, lineno)
                    unit = _Unit(lineno)
                unit.motion = self.motion_line(fields, ident, lineno)
                obj, skipping = None, False
        self.unit, self.obj, self.skipping = unit, obj, skipping

    def comment(self, text: str) -> None:
        if text.startswith("Source:"):
            url = text[len("Source:") :].strip()
            if url:
                self.sources.append(url)
                return
        if text:
            self.header.append(text)

    def object_line(self, fields: list[str], ident: str, line: int) -> tuple | None:
        """(label, instance, moving, goal, category) of an object line, or None."""
        label = fields[1].strip() if len(fields) > 1 else ""
        if not label:
            self.report(
                "FK010", line, "expected 'O<id> TAB label TAB flag', found no label; object ignored"
            )
            return None
        if ident:
            self.check_id("O", ident, label, line)
        moving = False
        if len(fields) > 2:
            flag = fields[2].strip()
            if flag == "1":
                moving = True
            elif flag == "0" or flag == "":
                pass
            elif flag.isascii() and flag.isdigit() and int(flag) in (0, 1):
                moving = int(flag) == 1
                self.report(
                    "FK011",
                    line,
                    f"expected motion flag 0 or 1, found {flag!r}; read as {int(flag)}",
                )
            else:
                self.report(
                    "FK010", line, f"expected motion flag 0 or 1, found {flag[:20]!r}; read as 0"
                )
        goal, category = False, None
        for extra in fields[3:]:
            extra = extra.strip()
            if extra == "!":
                goal = True
            elif extra:
                if category is not None:
                    self.report(
                        "FK011",
                        line,
                        f"expected one dish category, found {category!r} and {extra!r}; "
                        "kept the first",
                    )
                else:
                    category = extra
        label, instance = split_instance(label)
        return (label, instance, moving, goal, category)

    def state_line(self, fields: list[str], ident: str, line: int) -> tuple | None:
        label = fields[1].strip() if len(fields) > 1 else ""
        if not label:
            self.report("FK010", line, "expected 'S<id> TAB label', found no label; state ignored")
            return None
        if ident:
            self.check_id("S", ident, label, line)
        related = contents = None
        for extra in fields[2:]:
            extra = extra.strip()
            if not extra:
                continue
            if extra[0] == "{":
                if contents is not None:
                    self.report(
                        "FK011",
                        line,
                        f"expected one {{...}} field, found another {extra!r}; ignored",
                    )
                    continue
                inner = extra[1:-1] if extra.endswith("}") else extra[1:]
                if not extra.endswith("}"):
                    self.report(
                        "FK011",
                        line,
                        f"expected '{{...}}', found {extra!r} (unclosed); read up to the end",
                    )
                items = [item.strip() for item in inner.split(",")]
                if "" in items and inner.strip():
                    self.report("FK011", line, f"found an empty item in {extra!r}; dropped it")
                contents = tuple(item for item in items if item)
            elif extra[0] == "[":
                if related is not None:
                    self.report(
                        "FK011", line, f"expected one [...] field, found another {extra!r}; ignored"
                    )
                    continue
                if not extra.endswith("]"):
                    self.report(
                        "FK011",
                        line,
                        f"expected '[...]', found {extra!r} (unclosed); read up to the end",
                    )
                    related = extra[1:].strip()
                else:
                    related = extra[1:-1].strip()
                related = related or None
            else:
                if related is not None:
                    self.report(
                        "FK010",
                        line,
                        f"expected '[related]' or '{{contents}}', found {extra!r}; ignored",
                    )
                    continue
                self.report(
                    "FK011",
                    line,
                    f"expected '[related]' or '{{contents}}', found {extra!r}; "
                    "read as related object",
                )
                related = extra
        return (label, related, contents)

    def motion_line(self, fields: list[str], ident: str, line: int) -> dict:
        if len(fields) == 4:  # "M<id> label start end", most motion lines: the same, faster
            head = self.motion_heads.get((ident, fields[1]))
            start, end = fields[2].strip(), fields[3].strip()
            if head is not None and start and end and start[0] != "<":
                time_ok = self.time_ok
                if time_ok.get(start) and time_ok.get(end):
                    return {
                        "label": head[0],
                        "composite": head[1],
                        "start_time": start,
                        "end_time": end,
                        "entity": None,
                        "success_rate": None,
                    }
        before = len(self.diagnostics)
        motion = self.read_motion_line(fields, ident, line)
        if len(fields) > 1 and len(self.diagnostics) == before:
            self.motion_heads[ident, fields[1]] = (motion["label"], motion["composite"])
        return motion

    def read_motion_line(self, fields: list[str], ident: str, line: int) -> dict:
        label = fields[1].strip() if len(fields) > 1 else ""
        label, composite = split_composite(label)
        if not label:
            self.report("FK010", line, "expected 'M<id> TAB label', found no label; read as '?'")
            label = "?"
        if ident:
            self.check_id("M", ident, label, line)
        rest = [f.strip() for f in fields[2:]]
        while rest and not rest[-1]:
            rest.pop()
        start = end = entity = None
        rate: float | None = None
        if rest and rest[0].startswith("<"):
            start, end = self.bracket_times(rest[0], line)
            tail = rest[1:]
        else:
            start = rest[0] or None if rest else None
            end = rest[1] or None if len(rest) > 1 else None
            if start is not None:
                self.check_time(start, line)
            if end is not None and end != start:
                self.check_time(end, line)
            tail = rest[2:]
        if tail:
            entity = tail[0] or None
            if len(tail) == 1:
                self.report(
                    "FK011",
                    line,
                    f"expected 'entity TAB success_rate' after the times, found only {tail[0]!r}",
                )
            else:
                try:
                    rate = float(tail[1]) if tail[1] else None
                    if rate is not None and not math.isfinite(rate):
                        raise ValueError
                except ValueError:
                    rate = None
                    self.report(
                        "FK010",
                        line,
                        f"expected a success rate (a number), found {tail[1][:20]!r}; ignored",
                    )
            if len(tail) > 2:
                self.report(
                    "FK010",
                    line,
                    f"expected at most 'times TAB entity TAB success_rate', found {len(tail) - 2} "
                    "more field(s); ignored",
                )
        return {
            "label": label,
            "composite": composite,
            "start_time": start,
            "end_time": end,
            "entity": entity,
            "success_rate": rate,
        }

    def bracket_times(self, field: str, line: int) -> tuple[str | None, str | None]:
        inner = field[1:-1].strip() if field.endswith(">") else None
        if inner is not None and _INTERVALS.fullmatch(inner):
            return field, None  # several intervals: kept whole, as written
        parts: list[str] | None = None
        if inner is not None:
            if "," in inner and "-" not in inner:
                parts = inner.split(",")
            elif "-" in inner and "," not in inner:
                parts = inner.split("-")
            elif "," not in inner and "-" not in inner and inner:
                parts = [inner, inner]
        if parts is None or len(parts) != 2 or not all(p.strip() for p in parts):
            self.report(
                "FK011",
                line,
                "expected times as '<start,end>', '<start-end>' or '<Assumed>', "
                f"found {field[:60]!r}; "
                "kept as written",
            )
            return field, None
        start, end = parts[0].strip(), parts[1].strip()
        self.check_time(start, line)
        if end != start:
            self.check_time(end, line)
        return start, end

    def check_time(self, value: str, line: int) -> None:
        ok = self.time_ok.get(value)
        if ok is None:
            ok = self.time_ok[value] = is_regular_time(value)
        if not ok:
            self.report(
                "FK011",
                line,
                "expected a time (Assumed, m:ss[.cc], m:ss:cc, h:mm:ss or seconds), "
                f"found {value[:30]!r}; "
                "kept as written",
            )


def parse_foon_text(text: str, path: str = "") -> tuple[Plan, list[Diagnostic]]:
    """Read FOON text already in memory; ``path`` names it in diagnostics and metadata."""
    with gc_paused():
        reader = _Reader(path)
        reader.read(text)
        if not reader.units and not any(d.is_error for d in reader.diagnostics):
            reader.report("FK019", None, "expected FOON functional units, found none (empty file?)")
        return reader.plan(), reader.diagnostics


def read_foon_text(
    source: str | Path, *, text: str | None = None, path: str | None = None
) -> tuple[Plan, list[Diagnostic]]:
    """Read a FOON text file (or ``text``, when given, named ``path`` or ``source``).

    Never raises on content. A file that cannot be read or decoded as UTF-8 gives a plan with
    no units and one FK001 / FK002 diagnostic (so callers handle one kind of result).
    """
    where = str(path if path is not None else source)
    if text is None:
        text, problems = read_text(Path(source))
        if text is None:
            problems = with_path(problems, where)
            name = Path(where).stem if where else None
            return Plan(
                kind="network", metadata=Metadata(name=name, source=where or None)
            ), problems
    return parse_foon_text(text, where)


# -- writing -------------------------------------------------------------------------------------


def _check(value: str, where: str, forbidden: str = "\t\n\r") -> str:
    bad = [c for c in forbidden if c in value]
    if bad or value != value.strip() or not value:
        found = f"the character {bad[0]!r}" if bad else "surrounding spaces or an empty value"
        raise InputError(
            "cannot be written as FOON text (it would not read back the same): "
            f"found {found} in {value!r}",
            where=where,
        )
    return value


def write_foon_text(plan: Plan, *, newline: str = "\n") -> str:
    """FOON-111 style text of ``plan``: ids, tabs, ``//`` after every unit.

    Ids are given per label in first-appearance order (objects, states and motions each count
    from 0), so the same plan always gives the same bytes. Header: ``metadata.extra["sources"]``
    as ``# Source:`` lines and ``metadata.extra["header"]`` as ``#`` lines, then ``//``.
    Written per occurrence: label (``label#k`` for an instance), motion flag, ``!`` for a goal,
    the dish category, states with ``[related]`` and ``{contents}``; per unit: motion label
    (``*`` when composite), start and end time, entity and success rate. Not representable in
    FOON text and left out: node ids, roles, spans, confidences, poses, params and attrs.
    Raises ``InputError`` (with a JSON pointer) for a value that would not read back the same
    (a tab or line break in a label, a comma in a contents item) or a dangling id.
    """
    objects = {node.id: (i, node) for i, node in enumerate(plan.objects)}
    actions = {node.id: (i, node) for i, node in enumerate(plan.actions)}
    object_ids: dict[str, int] = {}
    state_ids: dict[str, int] = {}
    motion_ids: dict[str, int] = {}
    rendered: dict[str, list[str]] = {}  # node id -> [object line fields after the flag, states]
    out: list[str] = []
    extra = plan.metadata.extra or {}
    for url in extra.get("sources", []) or []:
        out.append(f"# Source:\t{_check(str(url), '/metadata/extra/sources', chr(10) + chr(13))}")
    for text in extra.get("header", []) or []:
        out.append(f"# {_check(str(text), '/metadata/extra/header', chr(10) + chr(13))}")
    if out:
        out.append("//")

    def object_text(node_index: int, node: ObjectNode) -> list[str]:
        cached = rendered.get(node.id)
        if cached is not None:
            return cached
        where = f"/objects/{node_index}"
        label = _check(node.label, where + "/label")
        if node.instance is None and _INSTANCE.fullmatch(label):
            raise InputError(
                f"a label ending in '#<number>' would read back as an instance: {label!r}",
                where=where + "/label",
            )
        if node.instance is not None:
            label = f"{label}#{node.instance}"
        oid = object_ids.setdefault(label, len(object_ids))
        tail = ""
        if node.goal:
            tail += "\t!"
        if node.category is not None:
            tail += "\t" + _check(node.category, where + "/category")
            if node.category == "!":
                raise InputError("a dish category cannot be '!'", where=where + "/category")
        lines = [f"O{oid}\t{label}\t", tail]
        for j, s in enumerate(node.states):
            sw = f"{where}/states/{j}"
            slabel = _check(s.label, sw + "/label")
            sid = state_ids.setdefault(slabel, len(state_ids))
            line = f"S{sid}\t{slabel}"
            if s.related is not None:
                line += "\t[" + _check(s.related, sw + "/related") + "]"
            if s.contents is not None:
                items = [
                    _check(c, f"{sw}/contents/{k}", "\t\n\r,") for k, c in enumerate(s.contents)
                ]
                line += "\t{" + ",".join(items) + "}"
            lines.append(line)
        rendered[node.id] = lines
        return lines

    def refs(unit_index: int, side: str, refs_) -> None:
        for k, ref in enumerate(refs_):
            found = objects.get(ref.object)
            if found is None:
                raise InputError(
                    f"names no object node: {ref.object!r}",
                    where=f"/units/{unit_index}/{side}/{k}/object",
                )
            lines = object_text(*found)
            out.append(lines[0] + ("1" if ref.moving else "0") + lines[1])
            out.extend(lines[2:])

    for u, unit in enumerate(plan.units):
        refs(u, "inputs", unit.inputs)
        found = actions.get(unit.action)
        if found is None:
            raise InputError(f"names no action node: {unit.action!r}", where=f"/units/{u}/action")
        a, action = found
        where = f"/actions/{a}"
        label = _check(action.label, where + "/label")
        if label.endswith("*"):
            raise InputError(
                "an action label cannot end with '*' in FOON text", where=where + "/label"
            )
        mid = motion_ids.setdefault(label, len(motion_ids))
        fields = [f"M{mid}", label + ("*" if action.composite else "")]
        start = (
            "" if action.start_time is None else _check(action.start_time, where + "/start_time")
        )
        end = "" if action.end_time is None else _check(action.end_time, where + "/end_time")
        if start.startswith("<") and action.end_time is not None:
            raise InputError(
                "a start time starting with '<' is read back as a bracket form, which takes no "
                "end time",
                where=where,
            )
        weighted = action.entity is not None or action.success_rate is not None
        if action.end_time is None and (start.startswith("<") or (start and not weighted)):
            fields.append(start)  # one field: a bracket form kept as written, or a lone time
        elif action.end_time is not None or weighted:
            fields += [start, end]
        if weighted:
            fields.append("" if action.entity is None else _check(action.entity, where + "/entity"))
            if action.success_rate is not None:
                if not math.isfinite(action.success_rate):
                    raise InputError(
                        "a success rate that is not a finite number cannot be written",
                        where=where + "/success_rate",
                    )
                fields.append(repr(float(action.success_rate)))
        out.append("\t".join(fields))
        refs(u, "outputs", unit.outputs)
        out.append("//")
    return newline.join(out) + newline if out else ""
