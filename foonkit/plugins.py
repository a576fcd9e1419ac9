"""Backends: the recognizer and executor interfaces and their entry-point discovery.

A *recognizer* turns a recording into detections (``foonkit recognize``); an *executor* runs a
compiled program in a robot cell and reports what happened (``foonkit execute``). Both are
found through entry points: the groups ``foonkit.recognizers`` and ``foonkit.executors`` map a
name to a class (``hfswin = "foonkit.recognizers.hfswin:HFSwinRecognizer"``). The groups are
read without importing any backend; a backend's module is imported the first time it is asked
for and the class is cached. foonkit registers its own backends the same way in its
pyproject, so its tests go through the same discovery path a third-party package does.

Executors follow a behaviour lifecycle in the spirit of py_trees: ``setup`` (once, with the
program), ``run_unit`` (once per unit, in plan order, returning a :class:`Status`), and
``teardown`` (always, also after a failure). :func:`run_program` drives that loop and writes
the trace.
"""

from __future__ import annotations

import importlib.util
import time
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import Enum
from functools import cache
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

from .errors import FoonkitError, InputError, UnknownName

if TYPE_CHECKING:
    from .schema.common import Pose
    from .schema.detections import Detections
    from .schema.program import Program, ProgramUnit
    from .schema.trace import PrimitiveRecord, Trace

RECOGNIZERS = "foonkit.recognizers"
EXECUTORS = "foonkit.executors"
GROUPS = {"recognizer": RECOGNIZERS, "executor": EXECUTORS}

#: ``progress(done, total)`` callbacks that long backend work reports to.
Progress = Callable[[int, int], None]


@dataclass(frozen=True)
class Availability:
    """Whether a backend can run on this machine, and if not, why and what to install."""

    ok: bool
    reason: str = ""


class Backend:
    """What recognizers and executors share: a name, a summary, what they need to run, and
    keyword options checked against the ones they declare."""

    #: the registered name (``hfswin``, ``pybullet``)
    name: ClassVar[str] = ""
    #: one line for ``foonkit recognizers`` / ``foonkit executors``
    summary: ClassVar[str] = ""
    #: modules that must be importable for the backend to run (``("torch",)``)
    requires: ClassVar[tuple[str, ...]] = ()
    #: the foonkit extra that brings them (``"vision"``), for the install hint
    extra: ClassVar[str | None] = None
    #: option name -> help text; ``__init__`` refuses any other option
    options: ClassVar[dict[str, str]] = {}

    @classmethod
    def availability(cls) -> Availability:
        """``ok`` when every module in ``requires`` is importable (nothing is imported)."""
        missing = [m for m in cls.requires if importlib.util.find_spec(m) is None]
        if not missing:
            return Availability(True)
        hint = (
            f"pip install 'foonkit[{cls.extra}]'" if cls.extra else "install " + ", ".join(missing)
        )
        return Availability(False, f"needs {', '.join(missing)} ({hint})")

    def __init__(self, **options: Any) -> None:
        unknown = sorted(set(options) - set(self.options))
        if unknown:
            raise UnknownName(f"option of {self.name!r}", unknown[0], self.options)
        self.config: dict[str, Any] = {name: options.get(name) for name in self.options}

    def require(self) -> None:
        """Raise a one-line error naming what is missing when the backend cannot run here."""
        avail = self.availability()
        if not avail.ok:
            raise InputError(f"{self.name!r} cannot run here: {avail.reason}")


class Recognizer(Backend, ABC):
    """Recording in, detections out (``foonkit.schema.detections.Detections``, frame form).

    ``detections`` are what recognizers earlier in a chain found (the pose estimator adds poses
    to the masks another recognizer detected); a recognizer that needs none ignores them.
    """

    @abstractmethod
    def recognize(
        self,
        recording: Path,
        *,
        detections: Detections | None = None,
        progress: Progress | None = None,
    ) -> Detections:
        """The detections of the recording folder (or MP4) at ``recording``."""


#: ``progress(step, total, figures)`` callbacks that training reports to (figures: loss, ...).
TrainProgress = Callable[[int, int, dict], None]


class Trainable(ABC):
    """A recognizer that ``foonkit train NAME`` can train from recordings.

    ``train`` writes a safetensors file with the config and class lists in its metadata, and
    returns a summary (figures for the user: final loss, seconds, frames/s, ...). ``configs``
    lists the named model configurations (the paper's full size and a small CPU one).
    """

    configs: ClassVar[tuple[str, ...]] = ()

    @classmethod
    @abstractmethod
    def train(
        cls,
        data: Path,
        out: Path,
        *,
        config: str,
        epochs: int | None = None,
        seed: int = 0,
        resume: bool = False,
        device: str = "cpu",
        progress: TrainProgress | None = None,
    ) -> dict:
        """Train on the recordings of ``data`` (a ``foonkit synth --count`` dataset with its
        splits.json) and write the weights to ``out``."""


class Status(str, Enum):
    """What became of a unit or primitive."""

    INVALID = "invalid"  #: not run (yet): a unit after the one that failed
    RUNNING = "running"  #: started and not finished
    SUCCESS = "success"  #: done, and its checks passed
    FAILURE = "failure"  #: tried and failed; the message says why
    UNSUPPORTED = "unsupported"  #: the executor cannot perform this action
    SKIPPED = "skipped"  #: unsupported, passed over because the user asked to


@dataclass
class UnitOutcome:
    """What ``Executor.run_unit`` returns."""

    status: Status
    message: str = ""
    primitives: list[PrimitiveRecord] = field(default_factory=list)


class Executor(Backend, ABC):
    """A program in, actions in a cell out. Lifecycle: ``setup`` -> ``run_unit`` per unit ->
    ``teardown`` (always called, also after a failure)."""

    @abstractmethod
    def setup(self, program: Program, *, scene: Path | None = None) -> None:
        """Prepare the cell for ``program`` (``scene`` overrides the program's scene file)."""

    @abstractmethod
    def run_unit(self, unit: ProgramUnit) -> UnitOutcome:
        """Perform one unit's primitives."""

    def teardown(self) -> None:  # noqa: B027 - optional hook
        """Release what ``setup`` took (a simulator connection, a viewer)."""

    def final_state(self) -> dict[str, Pose]:
        """World pose of every part at the end (empty when the backend has no parts)."""
        return {}

    def results(self) -> dict[str, Any]:
        """Fields for the trace after the last unit (``parts``, ``pose_source``, ...)."""
        return {}


def run_program(
    executor: Executor,
    program: Program,
    *,
    scene: Path | None = None,
    skip_unsupported: bool = False,
    source: str | None = None,
    seed: int | None = None,
    on_unit: Callable[[int, int, ProgramUnit, UnitOutcome], None] | None = None,
) -> Trace:
    """Run ``program`` on ``executor`` unit by unit and return the trace.

    The run stops at the first failing unit; the units after it stay ``invalid``. An
    unsupported unit fails the run unless ``skip_unsupported``, which records it ``skipped``.
    ``teardown`` is called whatever happens.
    """
    from .schema.trace import Trace, UnitRecord

    records: list[UnitRecord] = []
    failed: str | None = None
    executor.require()
    executor.setup(program, scene=scene)
    try:
        for i, unit in enumerate(program.units):
            if failed is not None:
                records.append(UnitRecord(unit=unit.unit, action=unit.action, status="invalid"))
                continue
            started = time.perf_counter()
            outcome = executor.run_unit(unit)
            if outcome.status is Status.UNSUPPORTED and skip_unsupported:
                outcome.status = Status.SKIPPED
            if outcome.status not in (Status.SUCCESS, Status.SKIPPED):
                failed = f"unit {unit.unit} ({unit.action}): {outcome.status.value}" + (
                    f": {outcome.message}" if outcome.message else ""
                )
            records.append(
                UnitRecord(
                    unit=unit.unit,
                    action=unit.action,
                    status=outcome.status.value,
                    message=outcome.message or None,
                    wall_time=round(time.perf_counter() - started, 6),
                    primitives=outcome.primitives,
                )
            )
            if on_unit is not None:
                on_unit(i + 1, len(program.units), unit, outcome)
        results = executor.results()
    finally:
        executor.teardown()
    parts = results.pop("parts", [])
    success = failed is None and all(p.ok for p in parts)
    message = failed
    if failed is None and not success:
        off = [p.part for p in parts if not p.ok]
        message = "parts not within tolerance of their assembled pose: " + ", ".join(off)
    return Trace(
        executor=executor.name,
        program=source,
        seed=seed,
        success=success,
        message=message,
        units=records,
        parts=parts,
        **results,
    )


# --------------------------------------------------------------------------- discovery


@dataclass(frozen=True)
class BackendInfo:
    """One registered backend as ``foonkit recognizers`` / ``foonkit executors`` lists it."""

    kind: str
    name: str
    target: str  #: ``module:Class`` as registered
    distribution: str | None
    summary: str = ""
    available: bool = False
    reason: str = ""


@cache
def entry_points(group: str) -> dict[str, metadata.EntryPoint]:
    """Name -> entry point of ``group``, read from the installed distributions' metadata
    (nothing imported). When two distributions register one name, the first found wins."""
    found: dict[str, metadata.EntryPoint] = {}
    for ep in metadata.entry_points(group=group):
        found.setdefault(ep.name, ep)
    return dict(sorted(found.items()))


def _group(kind: str) -> str:
    if kind not in GROUPS:
        raise UnknownName("backend kind", kind, GROUPS)
    return GROUPS[kind]


def backend_names(kind: str) -> list[str]:
    """Registered names of ``kind`` (``recognizer`` or ``executor``)."""
    return list(entry_points(_group(kind)))


@cache
def load_backend(kind: str, name: str) -> type[Backend]:
    """The class registered as ``name``, imported on first use and cached."""
    eps = entry_points(_group(kind))
    if name not in eps:
        raise UnknownName(kind, name, eps)
    ep = eps[name]
    try:
        cls = ep.load()
    except Exception as exc:  # a broken third-party backend must not crash foonkit
        raise InputError(
            f"{kind} {name!r} ({ep.value}) failed to load: {type(exc).__name__}: {exc}"
        ) from None
    base = Recognizer if kind == "recognizer" else Executor
    if not (isinstance(cls, type) and issubclass(cls, base)):
        raise InputError(f"{kind} {name!r} ({ep.value}) is not a foonkit {base.__name__} subclass")
    return cls


def recognizer(name: str, **options: Any) -> Recognizer:
    """An instance of the recognizer registered as ``name``."""
    return load_backend("recognizer", name)(**options)  # type: ignore[return-value]


def executor(name: str, **options: Any) -> Executor:
    """An instance of the executor registered as ``name``."""
    return load_backend("executor", name)(**options)  # type: ignore[return-value]


def describe(kind: str) -> list[BackendInfo]:
    """Every registered backend of ``kind`` with whether it can run here (a backend whose
    module fails to import is listed as unavailable with the error)."""
    out = []
    for name, ep in entry_points(_group(kind)).items():
        dist = ep.dist.name if ep.dist is not None else None
        try:
            cls = load_backend(kind, name)
        except FoonkitError as exc:
            out.append(BackendInfo(kind, name, ep.value, dist, "", False, exc.message))
            continue
        avail = cls.availability()
        out.append(BackendInfo(kind, name, ep.value, dist, cls.summary, avail.ok, avail.reason))
    return out
