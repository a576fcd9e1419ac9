"""Cost that grows with the input, not faster: validation linear in units and edges on a state
shared by many units and on units listed goal first, retrieval too, and at most 2 KB per unit
held in memory. Times are compared within one run (4x the input may take at most about 4x
the time, with room for a noisy shared machine; quadratic work would take 16x)."""

from __future__ import annotations

import gc
import json
import time
import tracemalloc
from pathlib import Path

from bench.scale_inputs import (
    hub_network,
    long_detections,
    reversed_chain,
    shared_object_network,
)
from foonkit.check.load import document_from_data, read_document
from foonkit.check.plan import check_plan
from foonkit.graph.retrieve import retrieve_task_tree
from foonkit.io.collector import gc_paused
from tests.support import shared_path

MPII = ("foon", "davidpaulius-foon_api-java-prototype", "max_planck_revised-3.1.2017.txt")

#: 4x the input may cost at most this many times as much (linear: 4; quadratic: 16)
GROWTH = 8.0


def best_time(fn, repeat: int = 3) -> float:
    """Best CPU time of ``repeat`` runs, the collector paused (its scans grow with everything
    the test process holds, not with the work measured)."""
    best = float("inf")
    for _ in range(repeat):
        with gc_paused():
            started = time.process_time()
            fn()
            best = min(best, time.process_time() - started)
    return max(best, 1e-3)


def plan_of(data: dict):
    doc = document_from_data(data, "generated")
    assert not doc.errors, doc.errors[:3]
    return doc.model


def test_validation_is_linear_on_a_state_shared_by_many_units():
    small, large = plan_of(hub_network(1000)), plan_of(hub_network(4000))
    ratio = best_time(lambda: check_plan(large)) / best_time(lambda: check_plan(small))
    assert ratio < GROWTH, f"4x the hub took {ratio:.1f}x the time"


def test_hub_3000_validates_in_a_second(cli, tmp_path):
    path = tmp_path / "hub.json"
    path.write_text(json.dumps(hub_network(3000)))
    started = time.perf_counter()
    res = cli("validate", path)
    assert res.code == 0, res
    assert time.perf_counter() - started < 5  # 79 s before; about 0.5 s on the CI machine


def test_validation_and_retrieval_are_linear_on_units_listed_goal_first():
    small, large = plan_of(reversed_chain(1000)), plan_of(reversed_chain(4000))
    ratio = best_time(lambda: check_plan(large)) / best_time(lambda: check_plan(small))
    assert ratio < GROWTH, f"validate: 4x the chain took {ratio:.1f}x the time"

    def retrieve(plan, n):
        tree = retrieve_task_tree(plan, [f"o{n}"], kitchen={"o0"})
        assert len(tree.units) == n

    ratio = best_time(lambda: retrieve(large, 4000), 1) / best_time(
        lambda: retrieve(small, 1000), 1
    )
    assert ratio < GROWTH, f"retrieve: 4x the chain took {ratio:.1f}x the time"


def _held_per_unit(path: Path) -> float:
    read_document(path)  # warm: imports, caches
    gc.collect()
    tracemalloc.start()
    try:
        doc = read_document(path)
        gc.collect()
        held, _ = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return held / len(doc.model.units)


def _peak_per_unit(path: Path) -> float:
    """Bytes per unit at the peak of reading ``path``, its text included (traced allocations
    only: memory that pydantic's JSON parser takes outside Python is not seen)."""
    read_document(path)  # warm: imports, caches
    gc.collect()
    tracemalloc.start()
    try:
        doc = read_document(path)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return peak / len(doc.model.units)


def _network_files(tmp_path, cli, text: str) -> list[Path]:
    foon = tmp_path / "network.txt"
    foon.write_text(text)
    assert cli("convert", foon, "-o", tmp_path / "network.json").code == 0
    return [foon, tmp_path / "network.json"]


def test_a_network_holds_at_most_2_kb_per_unit(tmp_path, cli):
    """A network shaped like MPII (units over a few hundred objects; 20,000 units), read as
    FOON text and as plan JSON: at most 2 KB per unit (it was about 7 KB). A network whose
    units each bring new objects holds those nodes too (FOON-111: 2.7 nodes a unit)."""
    for path in _network_files(tmp_path, cli, shared_object_network(20_000)):
        per_unit = _held_per_unit(path)
        assert per_unit < 2048, f"{path.name}: {per_unit:.0f} bytes per unit"


def test_reading_a_json_network_peaks_under_2_5_kb_per_unit(tmp_path, cli):
    """A plan JSON network shaped like MPII (10,000 units, 0.5 KB of JSON text each) at the
    peak of reading it: about 1.9 KB a unit with its text, as its units are read one at a
    time and share values as they come; it was 4.8 KB when every unit of the file was built
    before they shared values (7.4 KB a unit with pydantic's own parse of the text)."""
    path = _network_files(tmp_path, cli, shared_object_network(10_000))[1]
    per_unit = _peak_per_unit(path)
    assert per_unit < 2560, f"{path.name}: {per_unit:.0f} bytes per unit at the peak"


def test_the_mpii_network_holds_at_most_2_kb_per_unit(tmp_path, cli):
    mpii = shared_path(*MPII)
    for path in _network_files(tmp_path, cli, mpii.read_text()):
        per_unit = _held_per_unit(path)
        assert per_unit < 2048, f"{path.name}: {per_unit:.0f} bytes per unit"


def test_a_long_detections_file_is_validated_in_one_pass(cli, tmp_path):
    """2 x 10^5 per-frame detections (17 MB): validating costs about 7x parsing the file as
    JSON (``json.loads``, collector paused) here, 21x before (the file was parsed, written
    back as JSON and parsed again before the model checked it); building about 15x. Both
    are measured against the parse in the same process, so a loaded machine slows both."""
    text = long_detections(200_000)
    detections = tmp_path / "long.json"
    detections.write_text(text)
    parse = best_time(lambda: json.loads(text), 2)
    started = time.process_time()
    res = cli("validate", detections)
    validate = time.process_time() - started
    assert res.code == 0, res
    assert validate < 12 * parse, f"validate took {validate / parse:.1f}x parsing the JSON"
    started = time.process_time()
    res = cli("build", detections, "-o", tmp_path / "plan.json")
    build = time.process_time() - started
    assert res.code == 0, res
    assert build < 30 * parse, f"build took {build / parse:.1f}x parsing the JSON"
