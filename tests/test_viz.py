"""Pictures and recordings: the layered layout, SVG and HTML pages (also in headless
Chromium), and rerun recordings read back."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest
from PIL import Image

from foonkit.check.load import load_document
from foonkit.io.foon_text import read_foon_text
from foonkit.resources import example
from foonkit.viz.html import plan_html
from foonkit.viz.layout import layered_layout
from foonkit.viz.svg import plan_svg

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


def chromium() -> str:
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    if path is None:
        pytest.skip("headless Chromium is not installed (Debian: apt-get install chromium)")
    return path


def render(page, tmp_path, name: str) -> tuple[np.ndarray, str]:
    """A screenshot of ``page`` and its DOM after its scripts ran, from headless Chromium."""
    browser = chromium()
    shot = tmp_path / f"{name}.png"
    flags = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars"]
    subprocess.run(
        [*flags, f"--screenshot={shot}", "--window-size=1280,900", page.as_uri()],
        check=True, capture_output=True, timeout=120,
    )  # fmt: skip
    dom = subprocess.run(
        [*flags, "--dump-dom", page.as_uri()], check=True, capture_output=True, text=True,
        timeout=120,
    ).stdout  # fmt: skip
    return np.asarray(Image.open(shot).convert("RGB")), dom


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
