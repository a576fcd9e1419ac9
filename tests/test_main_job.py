"""The main job: ``foonkit demo`` on the bundled example, end to end (one run shared by the tests
that look at its results), its recording read back, its report in a browser, and its failures."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import numpy as np
import pytest

from foonkit.check.load import load_document
from foonkit.pipeline import FILES
from tests.browser import render

STAGES = ("recognize", "poses", "build", "validate", "diff", "interpret", "execute", "pictures")


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    """One run of the README's main-job command, as a user runs it (a new process)."""
    out = tmp_path_factory.mktemp("demo") / "out"
    run = subprocess.run(
        [sys.executable, "-m", "foonkit", "demo", "-o", str(out)],
        capture_output=True, text=True, timeout=900,
    )  # fmt: skip
    return out, run


def stage_line(stdout: str, name: str) -> str:
    line = next((li for li in stdout.splitlines() if li.strip().startswith(name + " ")), None)
    assert line is not None, f"no {name} line in:\n{stdout}"
    return line


def figure(line: str, name: str) -> float:
    found = re.search(re.escape(name) + r" (-?[0-9.]+)", line)
    assert found, f"no {name!r} in {line!r}"
    return float(found.group(1))


def test_demo_runs_the_whole_pipeline_to_a_success_report(demo):
    out, run = demo
    assert run.returncode == 0, run.stdout + run.stderr[-3000:]
    assert "Traceback" not in run.stderr
    for name in STAGES:
        assert " ok " in stage_line(run.stdout, name), stage_line(run.stdout, name)
    assert "result: the robot assembled the table" in run.stdout
    # the figures of each stage, measured against the recording's ground truth
    assert figure(stage_line(run.stdout, "recognize"), "frame top-1") >= 80
    assert figure(stage_line(run.stdout, "recognize"), "part mIoU") >= 0.6
    assert figure(stage_line(run.stdout, "diff"), "unit F1") >= 0.9
    assert figure(stage_line(run.stdout, "validate"), "errors") == 0
    assert "legs 4 of 4 in place" in stage_line(run.stdout, "execute")
    assert "FOON: merged 111 subgraphs" in run.stdout
    # the FOON example's read errors are shown with file and line, and where to see them all
    assert "0032-cheeseburger.txt:114: FK010 error:" in run.stdout
    assert re.search(r"'foonkit validate \S*examples/foon/subgraphs' lists every", run.stdout)


def test_no_stage_starts_from_ground_truth(demo):
    out, run = demo
    detections = load_document(out / "detections.json", "detections")
    assert "hfswin" in detections.source and "pose" in detections.source, detections.source
    assert any(o.pose is not None for f in detections.frames for o in f.objects)
    plan = load_document(out / "plan.json", "plan")
    assert plan.metadata.source != "annotations"
    trace = load_document(out / "trace.json", "trace")
    program = json.loads((out / "program.json").read_text())
    assert trace.success
    # the robot sees its parts through foonkit's recognizers, not the simulator's poses
    assert trace.pose_source.startswith("estimated on the setup camera"), trace.pose_source
    assert "part poses from estimator" in stage_line(run.stdout, "execute")
    # the files name where they are, not the staging folder they were written in
    assert program["plan"] == str(out / "plan.json") and trace.program == str(out / "program.json")
    assert not any(p.name.endswith(".partial") for p in out.parent.iterdir())
    # the robot's cell is not the demonstration's: its placement seed differs
    demo_seeds = json.loads((load_recording_folder() / "synth.json").read_text())["seed"]
    assert trace.seed is not None and [trace.seed] != demo_seeds


def load_recording_folder():
    from foonkit.resources import example

    return example("ikea/demo")


def test_demo_writes_every_intermediate_file(demo):
    out, run = demo
    kinds = {
        "detections.json": "detections",
        "plan.json": "plan",
        "program.json": "program",
        "trace.json": "trace",
        "motion/motion.json": "motion",
    }
    for name in FILES:
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
        assert name in run.stdout, name  # the user is told where each result is
    for name, kind in kinds.items():
        load_document(out / name, kind)
    final = json.loads((out / "final_state.json").read_text())
    assert final["kind"] == "final_state" and len(final["parts"]) == 5
    snapshots = sorted((out / "motion" / "snapshots").glob("*.png"))
    assert len(snapshots) == 19  # before the first unit and after each of the 18
    assert (out / "foon" / "whipped_cream_tree.svg").is_file()


def test_demo_recording_holds_every_stage_on_one_timeline(demo):
    from rerun.chunk import RrdReader

    out, _ = demo
    store = RrdReader(str(out / "demo.rrd")).store()
    paths = set(store.schema().entity_paths())
    expected = {
        "/demo/camera/image/rgb",  # the demonstration
        "/demo/camera/image/depth",
        "/demo/camera/image/predicted",  # recognised part masks
        "/demo/action",  # recognised actions
        "/demo/camera/parts/table_top",  # estimated part poses
        "/plan",  # the plan graph
        "/execution/robot/ur5e",  # the robot from its URDF
        "/execution/units",  # unit events, the plan's unit highlighted
        "/execution/setup_camera/image/snapshot",
        "/trace/units",
    }
    assert expected <= paths, expected - paths
    assert any(p.startswith("/execution/parts/leg") for p in paths)
    assert any(p.startswith("/program/targets/") for p in paths)
    assert any(p.startswith("/execution/robot/joints/") for p in paths)


def test_demo_report_renders_in_a_browser(demo, tmp_path):
    out, _ = demo
    pixels, dom = render(out / "report.html", tmp_path, "report")
    rows = re.findall(r"<tr><td>([a-z]+)</td>", dom.split('id="stages"')[1].split("</table>")[0])
    assert rows == list(STAGES)
    assert dom.count("<figure>") == 4 + 19  # recognised frames and robot snapshots
    assert dom.count('class="node ') == 0 or "<svg" in dom  # the plan picture is inline SVG
    assert "<svg" in dom and "flip_top" in dom
    for link in re.findall(r'<a href="([^"]+)"', dom):
        assert (out / link).is_file(), link  # every file the report names is there
    # the page is drawn: the predicted masks' tints show in the frames (the table top's tint,
    # where its mask lies over bright pixels; 68 with the pose estimator's verified instance
    # masks, which leave out the recognizer's coarse mask spilling onto the background)
    tint = np.all(np.abs(pixels.astype(int) - (220, 120, 40)) < 40, axis=-1).sum()
    assert tint > 30, tint


def test_demo_refuses_the_demonstration_seed_and_writes_nothing(cli, tmp_path):
    (seed,) = json.loads((load_recording_folder() / "synth.json").read_text())["seed"]
    res = cli("demo", "-o", tmp_path / "out", "--seed", seed)
    assert res.code == 2 and "the demonstration was recorded with" in res.err, res
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_demo_with_an_unknown_goal_fails_before_work_and_writes_nothing(cli, tmp_path):
    res = cli("demo", "-o", tmp_path / "out", "--goal", "no such thing")
    assert res.code == 2 and "no such thing" in res.err and "Traceback" not in res.err, res
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_demo_refuses_a_folder_with_results_without_overwrite(cli, tmp_path):
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "plan.json").write_text("{}")
    res = cli("demo", "-o", tmp_path / "out")
    assert res.code == 2 and "--overwrite" in res.err, res
    assert (tmp_path / "out" / "plan.json").read_text() == "{}"
