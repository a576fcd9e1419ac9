"""Pictures and recordings: the layered layout, SVG and HTML pages (also in headless
Chromium), and rerun recordings read back."""

from __future__ import annotations

import json
import shutil

import numpy as np

from foonkit.check.load import load_document
from foonkit.io.foon_text import read_foon_text
from foonkit.resources import example
from foonkit.viz.html import plan_html
from foonkit.viz.layout import layered_layout
from foonkit.viz.svg import plan_svg
from tests.browser import render

DEMO = example("ikea/demo")


def demo_plan():
    return load_document(DEMO / "plan.json", "plan")


def test_plan_layout_follows_the_execution_order():
    plan = demo_plan()
    layout = layered_layout(plan)
    actions = {a.id: a for a in plan.actions}
    columns = [layout.boxes[u.action].layer for u in plan.units]
    # a unit never comes before one whose output (or held object) it uses
    for edge_from, edge_to, _ in layout.edges:
        assert layout.boxes[edge_from].layer < layout.boxes[edge_to].layer
    flip = next(u for u in plan.units if actions[u.action].label == "flip_table")
    assert layout.boxes[flip.action].layer == max(columns)  # the table is flipped last
    for a, b in zip(layout.boxes.values(), list(layout.boxes.values())[1:], strict=False):
        if a.layer == b.layer and a.x == b.x:
            assert a.y + a.h <= b.y or b.y + b.h <= a.y  # no two boxes overlap


def test_network_layout_breaks_cycles_and_draws_every_edge():
    plan, _ = read_foon_text(example("foon/subgraphs/0011-easy_tomato_soup.txt"))
    layout = layered_layout(plan)
    assert len(layout.boxes) == len(plan.objects) + len(plan.actions)
    held = sum(
        len({r.object for r in u.inputs} & {r.object for r in u.outputs}) for u in plan.units
    )
    assert len(layout.edges) == sum(len(u.inputs) + len(u.outputs) for u in plan.units) - held


def test_svg_and_html_hold_every_node():
    plan = demo_plan()
    svg = plan_svg(plan, highlight={"u5"})
    assert svg.startswith("<svg") and svg.count('class="node ') == 41
    assert "#1f6fd1" in svg  # the highlighted unit
    html = plan_html(plan)
    assert (
        html.count('class="node ') == 41
        and "<script" in html
        and "http" not in html.replace("http://www.w3.org/2000/svg", "")
    )  # self-contained: nothing fetched


def test_convert_writes_svg_and_html_and_refuses_png_without_graphviz(cli, tmp_path):
    for ext in ("svg", "html"):
        res = cli("convert", DEMO / "plan.json", "-o", tmp_path / f"plan.{ext}")
        assert res.code == 0, res
    if shutil.which("dot") is None:
        res = cli("convert", DEMO / "plan.json", "-o", tmp_path / "plan.png")
        assert res.code == 2 and "Graphviz" in res.err and not (tmp_path / "plan.png").exists()


def test_plan_page_renders_in_a_browser(cli, tmp_path):
    page = tmp_path / "plan.html"
    assert cli("convert", DEMO / "plan.json", "-o", page).code == 0
    pixels, dom = render(page, tmp_path, "plan")
    assert dom.count('class="node ') == 41 and 'id="units"' in dom
    # the picture is drawn: green object boxes and red action boxes are on the screen
    green = np.all(np.abs(pixels.astype(int) - (217, 242, 217)) < 6, axis=-1).sum()
    red = np.all(np.abs(pixels.astype(int) - (244, 204, 204)) < 6, axis=-1).sum()
    assert green > 200 and red > 200, (green, red)


def entity_paths(rrd) -> set[str]:
    from rerun.chunk import RrdReader

    return set(RrdReader(str(rrd)).store().schema().entity_paths())


def test_view_writes_a_recording_with_every_document(cli, tmp_path):
    detections = tmp_path / "d.json"
    assert cli("recognize", DEMO, "-r", "annotations", "-o", detections).code == 0
    rrd = tmp_path / "v.rrd"
    res = cli("view", DEMO, DEMO / "plan.json", detections, "-o", rrd, "--every", "10")
    assert res.code == 0, res
    paths = entity_paths(rrd)
    assert {"/demo/camera/image/rgb", "/demo/camera/image/depth", "/plan"} <= paths
    assert any(p.startswith("/demo/camera/parts/") for p in paths)  # poses of the detections
    res = cli("view", DEMO / "camera.json", "-o", tmp_path / "x.rrd")
    assert res.code == 2 and not (tmp_path / "x.rrd").exists()


MINIMAL_URDF = """<robot name="arm">
  <link name="base"><visual><geometry><box size="0.1 0.1 0.1"/></geometry></visual></link>
  <link name="link1"><visual><geometry><box size="0.05 0.05 0.3"/></geometry></visual></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="link1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
</robot>
"""


def seconds_of(batch) -> np.ndarray:
    """The ``time`` column of a chunk's record batch, in seconds."""
    import pyarrow as pa

    return np.asarray(batch.column("time").cast(pa.int64()).to_pylist()) / 1e9


def small_motion(folder, **change) -> dict:
    """A hand-made motion record: a one-joint arm, the side table's parts, two samples."""
    pose = {"position": [0.0, 0.3, 0.0], "quaternion": [0.0, 0.0, 0.0, 1.0], "frame": "world"}
    parts = ["table_top", "leg#1", "leg#2", "leg#3", "leg#4"]
    start = {p: [0.1 * i, 0.0, 0.02, 0.0, 0.0, 0.0, 1.0] for i, p in enumerate(parts)}
    data = {
        "schema_version": "1.0",
        "kind": "motion",
        "executor": "pybullet",
        "rate": 24.0,
        "duration": 0.5,
        "robot": {"urdf": "arm.urdf", "T_world_base": pose, "joints": ["j1"]},
        "furniture": {"name": "side_table"},
        "parts": [{"id": p} for p in parts],
        "workbench": [0.9, 0.6, 0.75],
        "samples": [
            {"t": 0.0, "q": [0.0], "parts": start},
            {"t": 1 / 24, "q": [0.5], "parts": {"leg#3": [0, 0, 0.1, 0, 0, 0, 1]},
             "grasped": "leg#3"},
            {"t": 0.5, "q": [1.0]},
        ],
        "units": [
            {"unit": "u2", "action": "pick_up", "part": "leg#3", "status": "success",
             "start": 0.0, "end": 0.5},
            {"unit": "u3", "action": "align", "status": "invalid"},
        ],
    }  # fmt: skip
    data.update(change)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "arm.urdf").write_text(MINIMAL_URDF)
    (folder / "motion.json").write_text(json.dumps(data))
    return data


def test_log_motion_puts_the_execution_after_the_offset(tmp_path):
    from rerun.chunk import RrdReader

    from foonkit.viz.rerun_common import recording_stream
    from foonkit.viz.rerun_motion import log_motion

    small_motion(tmp_path / "rec")
    rrd = tmp_path / "m.rrd"
    rec = recording_stream("foonkit", "test", rrd)
    motion = log_motion(rec, tmp_path / "rec", offset=30.0)
    rec.flush()
    rec.disconnect()
    assert len(motion.samples) == 3
    store = RrdReader(str(rrd)).store()
    assert {"/execution/parts/leg\\#3", "/execution/bench"} <= set(store.schema().entity_paths())
    seconds = {}
    for chunk in store.stream():
        batch = chunk.to_record_batch()
        if "time" in batch.schema.names:
            values = seconds_of(batch)
            seconds.setdefault(str(chunk.entity_path), []).extend(values)
    # the cell waits in its first state from 0 until the execution starts at the offset
    assert np.allclose(seconds["/execution/robot/joints/j1"], [0.0, 30.0, 30 + 1 / 24, 30.5])
    assert np.allclose(seconds["/execution/parts/leg\\#3"], [0.0, 30.0, 30 + 1 / 24])
    assert np.allclose(seconds["/execution/parts/leg\\#1"], [0.0, 30.0])
    assert np.allclose(seconds["/execution/units"], [30.0, 30.5])  # u3 never started


def test_view_refuses_a_bad_motion_record(cli, tmp_path):
    small_motion(tmp_path / "a", samples=[{"t": 0.0, "q": [0.0, 1.0], "parts": {}}])
    for path in (tmp_path / "a", tmp_path / "a" / "motion.json"):
        res = cli("view", path, "-o", tmp_path / "x.rrd")
        assert res.code == 2 and len(res.err.strip().splitlines()) == 1, res
        assert "motion.json" in res.err and not (tmp_path / "x.rrd").exists()
    small_motion(tmp_path / "b", robot={"urdf": "missing.urdf", "T_world_base": {
        "position": [0, 0, 0], "quaternion": [0, 0, 0, 1]}, "joints": ["j1"]})  # fmt: skip
    res = cli("view", tmp_path / "b", "-o", tmp_path / "x.rrd")
    assert res.code == 2 and "missing.urdf" in res.err and not (tmp_path / "x.rrd").exists()


def test_a_recording_goes_on_the_time_timeline_in_seconds(tmp_path):
    from rerun.chunk import RrdReader

    from foonkit.io.recording import Recording
    from foonkit.viz.rerun_common import recording_stream
    from foonkit.viz.rerun_docs import log_recording

    rrd = tmp_path / "r.rrd"
    rec = recording_stream("foonkit", "test", rrd)
    assert log_recording(rec, DEMO, every=100, timeline="time", offset=2.0) > 2
    rec.flush()
    rec.disconnect()
    fps = Recording(DEMO).fps
    for chunk in RrdReader(str(rrd)).store().stream():
        if str(chunk.entity_path) == "/demo/camera/image/rgb":
            times = seconds_of(chunk.to_record_batch())
            assert np.allclose(times, 2.0 + np.arange(0, len(times) * 100, 100) / fps)
            assert "frame" not in chunk.timeline_names
            break
    else:
        raise AssertionError("no RGB images in the recording")
