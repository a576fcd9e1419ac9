"""The main job, stage after stage (what ``foonkit demo`` runs).

IKEA: the bundled side-table demonstration (``examples/ikea/demo``: RGB-D frames rendered by
``foonkit synth``, with the ground truth beside them, which no stage reads as input) goes
through the whole pipeline:

1. recognize: the bundled hfswin model gives per-frame actions and part masks, the bundled
   pose estimator the parts' 6-DoF poses in the demonstration camera (``detections.json``);
2. build: the grammar-constrained decoder turns the detections into a FOON plan, each leg's
   assembled pose relative to the table top (``plan.json``, ``plan.svg``, ``plan.html``);
3. validate the plan against its domain, and diff it against the true plan;
4. interpret: compile the plan for the robot cell: every target relative to the table top,
   seated on its connection site, into the setup camera and the world (``program.json``);
5. execute it with the UR5e in pybullet, on part placements drawn from a seed the
   demonstration did not use (``trace.json``, ``final_state.json``);
6. pictures: ``demo.rrd`` (every stage on one timeline) and ``report.html``.

Figures of each stage are measured against the ground truth only after the stage ran.
FOON: the bundled FOON subgraphs are merged into one network and a task tree is retrieved.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .check.detections import check_detections
from .check.domain import check_plan_against_domain
from .check.load import load_document, raise_first
from .check.plan import check_plan
from .compile import bundled_scene_for, compile_plan, write_program
from .compile.assembly import write_execution
from .decode.build import build_plan, domain_of_track
from .diagnostics import Severity
from .errors import FoonkitError, InputError, UnknownName
from .graph.diff import diff_plans
from .graph.export import to_dot, to_mermaid
from .graph.identity import object_key, object_name, plan_counts
from .graph.merge import merge_plans
from .graph.retrieve import goal_nodes, retrieve_task_tree, starting_items
from .io.atomic import atomic_path, write_text_atomic
from .io.detections import write_detections
from .io.foon_text import read_foon_text
from .io.kitchen import parse_item
from .io.plan_json import plan_to_json
from .metrics.plans import compare_plans, goal_report
from .metrics.pose import fraction_below, match_frame_poses
from .metrics.recognizer import score_frames
from .metrics.segmentation import segmentation_scores
from .plugins import executor as make_executor
from .plugins import recognizer as make_recognizer
from .plugins import run_program
from .resources import examples_dir
from .schema.detections import Detections
from .schema.track import track_from_recording
from .viz.demo_report import demo_report_html
from .viz.plan_files import write_plan_file
from .viz.report import Stage
from .viz.rerun_demo import write_demo_rrd

#: Makes a progress reporter for a long step: ``progress(description, total)`` is a context
#: manager yielding a callable ``report(done, total)`` (the CLI's progress bar).
ProgressFactory = Callable[[str, int | None], object]


@dataclass
class StageResult:
    """One stage: its figures (name -> value, in the order shown), its verdict, the time it
    took (wall and CPU seconds) and the files it wrote (relative to the output folder)."""

    name: str
    figures: dict[str, object] = field(default_factory=dict)
    ok: bool = True
    wall: float = 0.0
    cpu: float = 0.0
    files: list[str] = field(default_factory=list)
    problem: str | None = None  #: what went wrong, where to look


@dataclass
class DemoResult:
    out: Path
    recording: Path
    stages: list[StageResult] = field(default_factory=list)
    foon: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return all(s.ok for s in self.stages)


@contextmanager
def _timed(result: StageResult) -> Iterator[StageResult]:
    wall, cpu = time.perf_counter(), time.process_time()
    try:
        yield result
    finally:
        result.wall = time.perf_counter() - wall
        result.cpu = time.process_time() - cpu


@contextmanager
def _no_progress(description: str, total: int | None = None):
    yield lambda done, total=None: None


def _demo_seeds(recording: Path) -> list[int]:
    """The seeds the demonstration was rendered from (``synth.json``; none when unknown)."""
    try:
        seeds = json.loads((recording / "synth.json").read_text(encoding="utf-8"))["seed"]
    except (OSError, ValueError, KeyError, TypeError):
        return []
    seeds = seeds if isinstance(seeds, list) else [seeds]
    return [s for s in seeds if isinstance(s, int)]


def check_ikea_demo(seed: int, recording: Path | None = None) -> Path:
    """The recording to run on (default: the bundled demonstration), once it is known to be
    one and ``seed`` is known to lay the robot's cell out differently; else an InputError."""
    recording = recording or examples_dir() / "ikea" / "demo"
    for name in ("camera.json", "rgb"):
        if not (recording / name).exists():
            raise InputError(
                f"expected the bundled IKEA demonstration, a recording with {name}, here",
                where=str(recording),
            )
    if [seed] == _demo_seeds(recording):
        raise InputError(
            f"--seed {seed} is the seed the demonstration was recorded with; pick another so "
            "the robot meets a placement the demonstration never showed"
        )
    return recording


def run_ikea_demo(
    out: Path,
    *,
    seed: int = 1,
    pose_source: str = "estimator",
    recording: Path | None = None,
    progress: ProgressFactory = _no_progress,
    say: Callable[[str], None] = lambda line: None,
    final: Path | None = None,
) -> DemoResult:
    """The whole pipeline on ``recording`` (default: the bundled demonstration), writing every
    intermediate file into ``out``; the robot's cell is laid out from ``seed``, and the robot
    sees its parts through ``pose_source`` (``estimator``: foonkit's recognizers on its setup
    camera; ``simulation``: the simulator's poses with noise). ``final``: the folder ``out``
    becomes once complete (a staging folder is renamed to it), the one the files name and the
    messages show."""
    recording = check_ikea_demo(seed, recording)
    out.mkdir(parents=True, exist_ok=True)
    named = final or out
    result = DemoResult(out=named, recording=recording)
    truth_det = _truth(recording, "annotations.json", "detections")
    truth_plan = _truth(recording, "plan.json", "plan")

    stage = StageResult("recognize")
    result.stages.append(stage)
    with _timed(stage):
        say("recognising actions and parts (hfswin) ...")
        hfswin = make_recognizer("hfswin")
        hfswin.require()
        with progress("hfswin: actions and part masks", None) as bar:
            detections = hfswin.recognize(recording, progress=bar)
        say("estimating part poses ...")
        pose = make_recognizer("pose")
        pose.require()
        with progress("pose: 6-DoF part poses", None) as bar:
            detections = pose.recognize(recording, detections=detections, progress=bar)
        raise_first(check_detections(detections, path=str(named / "detections.json")))
        write_detections(detections, out / "detections.json")
        stage.files.append("detections.json")
    if truth_det is not None and truth_plan is not None:
        scores = score_frames(recording, detections)
        mIoU = segmentation_scores(scores["confusion"])["mIoU"]
        stage.figures.update({"frame top-1": scores["top1"], "part mIoU": mIoU})
    stage.figures["domain"] = detections.domain or "-"
    result.stages.append(_pose_stage(detections, truth_det))

    stage = StageResult("build")
    result.stages.append(stage)
    with _timed(stage):
        track = track_from_recording(detections, recording.name, "hfswin + pose")
        domain = domain_of_track(track, where=str(named / "detections.json"))
        built = build_plan(track, domain, recognizer=detections.source).plan
        write_text_atomic(out / "plan.json", plan_to_json(built))
        for suffix in (".svg", ".html"):
            write_plan_file(built, out / f"plan{suffix}")
        stage.files += ["plan.json", "plan.svg", "plan.html"]
    stage.figures.update({"units": len(built.units), "domain": domain.name})

    stage = StageResult("validate")
    result.stages.append(stage)
    with _timed(stage):
        where = str(named / "plan.json")
        problems = check_plan(built, path=where) + check_plan_against_domain(built, domain, where)
        goal = goal_report(built, domain)
    errors = sum(d.severity is Severity.ERROR for d in problems)
    warnings = sum(d.severity is Severity.WARNING for d in problems)
    stage.figures.update(
        {"errors": errors, "warnings": warnings, "reaches the goal": _yes(goal["reaches_goal"])}
    )
    stage.ok = errors == 0
    if problems:
        stage.problem = f"{problems[0]}; 'foonkit validate {where} --domain auto' lists them"

    if truth_plan is not None:
        stage = StageResult("diff")
        result.stages.append(stage)
        with _timed(stage):
            scores = compare_plans(truth_plan, built, domain=domain)
            changes = diff_plans(truth_plan, built, structure=True)
            write_text_atomic(out / "diff.txt", changes.render())
            stage.files.append("diff.txt")
        stage.figures.update(
            {
                "unit F1": scores["unit_f1"],
                "edit score": scores["edit_score"],
                "diff": changes.summary(),
            }
        )

    stage = StageResult("interpret")
    result.stages.append(stage)
    with _timed(stage):
        scene = bundled_scene_for(built)
        program = compile_plan(built, scene, domain=domain, plan_path=str(named / "plan.json"))
        write_program(program, out / "program.json")
        stage.files.append("program.json")
    stage.figures.update(_seat_figures(program))

    stage = StageResult("execute")
    result.stages.append(stage)
    with _timed(stage):
        say(
            f"executing the plan with the UR5e in pybullet (placement seed {seed}, part poses "
            f"from the {pose_source}) ..."
        )
        backend = make_executor(
            "pybullet", seed=seed, record=str(out / "motion"), pose_source=pose_source
        )
        with progress("pybullet: executing", len(program.units)) as bar:
            trace = run_program(
                backend,
                program,
                source=str(named / "program.json"),
                seed=seed,
                on_unit=lambda done, total, unit, outcome: bar(done, total),
            )
        write_execution(trace, backend.final_state(), out / "trace.json")
        stage.files += ["trace.json", "final_state.json", "motion/motion.json"]
    stage.ok = trace.success
    done = sum(u.status == "success" for u in trace.units)
    stage.figures.update(
        {
            "success": _yes(trace.success),
            "units done": f"{done} of {len(trace.units)}",
            "legs": _leg_errors(trace),
            "part poses from": pose_source,
        }
    )
    for key in ("simulated_seconds", "cpu_seconds"):
        if trace.extra.get(key) is not None:
            stage.figures[key.replace("_", " ")] = trace.extra[key]
    if not trace.success:
        stage.problem = f"{trace.message} (see {named / 'trace.json'})"

    stage = StageResult("pictures")
    result.stages.append(stage)
    with _timed(stage):
        say("writing demo.rrd and report.html ...")
        with atomic_path(out / "demo.rrd") as tmp:
            times = write_demo_rrd(
                tmp,
                recording=recording,
                detections=detections,
                plan=built,
                program=program,
                trace=trace,
                motion=out / "motion",
            )
        stage.files.append("demo.rrd")
        stage.figures["timeline s"] = times["execution"] + trace.extra.get("simulated_seconds", 0)
        page = _report(result, out, detections, truth_det, built, trace)
        write_text_atomic(out / "report.html", page)
        stage.files.append("report.html")
    return result


#: What each file the main job writes holds (the report's file list).
FILES = {
    "detections.json": "per-frame actions, part masks and 6-DoF part poses (hfswin + pose)",
    "plan.json": "the FOON plan decoded from the detections",
    "plan.svg": "the plan's picture",
    "plan.html": "the plan as a page to explore (hover a node for its details)",
    "diff.txt": "the plan against the true plan",
    "program.json": "the plan interpreted for the robot cell: targets in the setup camera",
    "trace.json": "what the robot did, unit by unit",
    "final_state.json": "where every part ended",
    "motion/motion.json": "the execution over time (with robot.urdf and snapshots/)",
    "demo.rrd": "every stage on one timeline: rerun demo.rrd",
}


def _report(
    result: DemoResult, folder: Path, detections: Detections, truth: Detections | None, plan, trace
) -> str:
    """report.html's text (``folder``: where the results are being written)."""
    stages = [
        Stage(s.name, s.wall, s.figures, s.ok if s.name in ("validate", "execute") else None)
        for s in result.stages
    ]
    written = [f for s in result.stages for f in s.files if f != "report.html"]
    diff = folder / "diff.txt"
    verdict = "the robot assembled the table" if result.ok else "a stage failed"
    summary = (
        f"{result.recording.name}: recognised, planned, checked and executed in "
        f"{sum(s.wall for s in result.stages):.0f} s; {verdict}."
    )
    return demo_report_html(
        title="foonkit: from a video demonstration to an assembled table",
        summary=summary,
        stages=stages,
        recording=result.recording,
        detections=detections,
        truth=truth,
        plan=plan,
        diff_text=diff.read_text(encoding="utf-8") if diff.is_file() else None,
        trace=trace,
        motion=folder / "motion",
        files=[(name, FILES.get(name, "")) for name in written],
    )


def _truth(recording: Path, name: str, kind: str):
    """A ground-truth file of the recording, for the figures (None when it has none)."""
    path = recording / name
    return load_document(path, kind) if path.is_file() else None


def _yes(value: bool | None) -> str:
    return "-" if value is None else ("yes" if value else "no")


def _pose_stage(detections: Detections, truth: Detections | None) -> StageResult:
    """Figures of the estimated poses against the true ones (matched per frame; identical
    parts are interchangeable). Timed inside recognize; this stage only measures."""
    stage = StageResult("poses")
    estimated = sum(o.pose is not None for f in detections.frames or [] for o in f.objects)
    stage.figures["estimates"] = estimated
    if truth is None or not estimated:
        return stage
    matched = match_frame_poses(detections, truth)
    errors = np.array([np.linalg.norm(a[:3, 3] - b[:3, 3]) for _, a, b in matched])
    stage.figures.update(
        {
            "median position error mm": float(np.median(errors) * 1000),
            "within 2 cm %": fraction_below(errors, 0.02),
            "more than 10 cm off %": 100.0 - fraction_below(errors, 0.10),
        }
    )
    return stage


def _seat_figures(program) -> dict[str, object]:
    seated = program.extra.get("seated") or {}
    placed = {k: v for k, v in seated.items() if v.get("site")}
    figures: dict[str, object] = {"targets seated": f"{len(placed)} of {len(seated)}"}
    if placed:
        figures["largest correction mm"] = max(
            1000 * max(v["lateral_m"], v["axial_m"]) for v in placed.values()
        )
        symmetries = sorted({v["anchor_symmetry"] for v in placed.values()})
        figures["anchor read through"] = ", ".join(symmetries)
    return figures


def _leg_errors(trace) -> str:
    if not trace.parts:
        return "-"
    worst_mm = max(p.position_error for p in trace.parts) * 1000
    worst_deg = max(np.degrees(p.rotation_error) for p in trace.parts)
    ok = sum(p.ok for p in trace.parts)
    return f"{ok} of {len(trace.parts)} in place, worst {worst_mm:.1f} mm / {worst_deg:.1f} deg"


def run_foon_demo(
    out: Path,
    goal: str = "whipped cream",
    recipe: str = "0001-whipped_cream",
    progress: ProgressFactory = _no_progress,
) -> dict:
    """Load, merge, validate and search the bundled FOON example; write results under ``out``."""
    folder = examples_dir() / "foon" / "subgraphs"
    files = sorted(folder.glob("*.txt"))
    if not files:
        raise InputError(
            "expected the bundled FOON example here, found no .txt files", where=str(folder)
        )
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    plans, malformed = [], []
    with progress("reading FOON subgraphs", len(files)) as bar:
        for i, path in enumerate(files, 1):
            plan, problems = read_foon_text(path, path=path.name)
            plans.append(plan)
            malformed += [d.render() for d in problems if d.severity is Severity.ERROR]
            bar(i, len(files))
    network = merge_plans(plans, level=3, name="bundled FOON network")
    seconds = time.perf_counter() - start
    errors = sum(d.is_error for d in check_plan(network))
    write_text_atomic(out / "network.json", plan_to_json(network))
    counts = plan_counts(plans)
    by_name = {p.metadata.name: p for p in plans}
    if recipe not in by_name:
        raise UnknownName("recipe", recipe, by_name)
    own = by_name[recipe]
    starts_with = {object_key(n) for n in own.objects if n.id in starting_items(own)}
    kitchen = {n.id for n in network.objects if object_key(n) in starts_with}
    try:
        tree = retrieve_task_tree(network, goal_nodes(network, parse_item(goal)), kitchen=kitchen)
    except FoonkitError as exc:
        raise InputError(f"no task tree for {goal!r} in the bundled FOON network: {exc}") from None
    stem = goal.split(":")[0].replace(" ", "_")
    write_text_atomic(out / f"{stem}_tree.json", plan_to_json(tree))
    write_text_atomic(out / f"{stem}_tree.mmd", to_mermaid(tree))
    write_text_atomic(out / f"{stem}_tree.dot", to_dot(tree))
    write_plan_file(tree, out / f"{stem}_tree.svg")
    names = {n.id: object_name(n) for n in tree.objects}
    actions = {a.id: a.label for a in tree.actions}
    steps = [
        f"{actions[u.action]}: "
        + ", ".join(names[r.object] for r in u.inputs)
        + " -> "
        + ", ".join(names[r.object] for r in u.outputs)
        for u in tree.units
    ]
    return {
        "files": len(files),
        "units": counts["units"],
        "distinct": len(network.units),
        "read_problems": len(malformed),
        "malformed": malformed,
        "folder": str(folder),
        "errors": errors,
        "seconds": seconds,
        "goal": goal,
        "recipe": recipe,
        "kitchen": len(kitchen),
        "tree_units": len(tree.units),
        "tree_steps": steps,
        "written": [
            "network.json",
            *(f"{stem}_tree{s}" for s in (".json", ".mmd", ".dot", ".svg")),
        ],
    }
