"""FOON text reader and writer: every dialect in ../shared/data/foon, the known quirks, the
malformed fixtures, and lossless round trips."""

from __future__ import annotations

import functools
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from foonkit.errors import InputError
from foonkit.graph.identity import object_key
from foonkit.io.foon_text import parse_foon_text, read_foon_text, write_foon_text
from foonkit.io.plan_json import plan_to_json
from foonkit.schema import (
    FunctionalUnit,
    Plan,
    State,
    UnitObject,
)
from tests.plans import one_unit_plan
from tests.strategies import plans
from tests.support import TEST_DATA, foon111_files, shared_path

FOON = TEST_DATA / "foon"
MALFORMED = FOON / "malformed"
NOT_GRAPHS = {"Main Index.txt", "StateIndex.txt", "motionIndex.txt", "motion.txt"}


def signature(plan: Plan, goal_and_category: bool = True, key=None) -> list[tuple]:
    """Every unit at FOON level 3 plus what FOON text carries per occurrence and per motion:
    motion flags, goal, category, action label, composite, times, entity, success rate.
    ``key`` replaces ``object_key(node, 3)`` when given."""
    key = key or (lambda node: object_key(node, 3))
    nodes = {n.id: n for n in plan.objects}
    actions = {a.id: a for a in plan.actions}

    def side(refs):
        out = []
        for ref in refs:
            node = nodes[ref.object]
            extra = (node.goal, node.category or "") if goal_and_category else ()
            out.append((key(node), ref.moving, *extra))
        return sorted(out)

    return [
        (
            side(u.inputs),
            actions[u.action].label,
            actions[u.action].composite,
            actions[u.action].start_time,
            actions[u.action].end_time,
            actions[u.action].entity,
            actions[u.action].success_rate,
            side(u.outputs),
        )
        for u in plan.units
    ]


def codes_at(diagnostics, code: str) -> list[int]:
    return [d.line for d in diagnostics if d.code == code]


@functools.cache
def read_once(path: Path):
    """``read_foon_text`` of a shared file, parsed once per test session (the plans are not
    modified by the tests that share them)."""
    return read_foon_text(path)


def foon_graph_files() -> list[Path]:
    root = shared_path("foon")
    files = sorted(
        p for p in root.rglob("*.txt") if p.name not in NOT_GRAPHS and "info" not in p.parts
    )
    assert len(files) > 111, f"expected FOON-111 and the other dialects, found {len(files)} files"
    return files


FOON111 = ("foon", "davidpaulius-foon_api", "FOON-111")
JAVA = ("foon", "davidpaulius-foon_api-java-prototype")


# -- every dialect in the shared data ----------------------------------------------------------


def test_every_foon_graph_file_loads_into_a_valid_plan():
    files = foon_graph_files()
    # 111 FOON-111 + 111 sadman3 TXT + FOON.txt + universal_FOON.txt + 2 java-prototype
    # + 6 olp_llm + 2 foon_to_pddl
    assert len(files) == 234
    for path in files:
        plan, diagnostics = read_once(path)
        assert plan.units, path
        assert plan.kind == "network"
        assert plan.metadata.source == str(path) and plan.metadata.name == path.stem
        assert all(d.path == str(path) and d.line >= 1 for d in diagnostics), path
        # the models are exactly what validation accepts
        assert Plan.model_validate(plan.model_dump()) == plan
        # ids: o1.., a1.., u1.. in order, one action per unit
        assert [n.id for n in plan.objects] == [f"o{i}" for i in range(1, len(plan.objects) + 1)]
        assert [u.action for u in plan.units] == [a.id for a in plan.actions]
        assert [u.id for u in plan.units] == [f"u{i}" for i in range(1, len(plan.units) + 1)]
        # objects are shared at level 3: no two nodes have the same key
        keys = [object_key(n, 3) for n in plan.objects]
        assert len(set(keys)) == len(keys), path


def test_unit_counts_of_every_dialect():
    def count(*parts):
        return len(read_once(shared_path(*parts))[0].units)

    total = sum(len(read_once(p)[0].units) for p in foon111_files())
    # 2,337 motion lines in 111 files; every unit with a motion is kept (0018's unit without
    # outputs too); the block in 0083 without a motion line is skipped and not counted.
    assert total == 2337
    assert count(*JAVA, "max_planck_revised-3.1.2017.txt") == 13574
    # 3,090 and 13,574 include 3 motion-only blocks each (e.g. "M12 shake" between two '//'),
    # kept with FK013 + FK014 so that validation flags them too.
    assert count(*JAVA, "FOON_11.1.2017.txt") == 3090
    assert count("foon", "sadman3-task-tree-generation", "universal_FOON.txt") == 2376
    assert count("foon", "sadman3-task-tree-generation", "FOON.txt") == 2344
    sadman_txt = shared_path("foon", "sadman3-consolidating-task-trees", "foon_subgraphs", "TXT")
    # 2,487 units as sadman3's JSON twins have them, + 1: 0032-cheeseburger lacks a '//'
    # between two units (line 114); foonkit reads two units (FK010), sadman3 merged them.
    assert sum(len(read_once(p)[0].units) for p in sadman_txt.glob("*.txt")) == 2488


def test_known_quirks_of_foon111_are_reported_at_their_lines():
    def diags(name):
        return read_foon_text(shared_path(*FOON111, name))

    plan, d = diags("0018-barbecue-style_country_ribs.txt")
    assert codes_at(d, "FK013") == [95]  # unit of lines 83-95 has no outputs: kept
    assert any(not u.outputs for u in plan.units)
    plan, d = diags("0083-pastel-fried_savory_pastry.txt")
    assert codes_at(d, "FK012") == [526]  # lines 517-526: no motion line: skipped
    assert "began at line 517" in next(x.message for x in d if x.code == "FK012")
    # line 512: "O416 spoon 0" without states is its own node with no states
    assert any(n.label == "spoon" and n.states == [] for n in plan.objects)
    _, d = diags("ACT-0054-lentil_kofta-2.txt")
    assert codes_at(d, "FK011") == [72] and "'00'" in d[0].message  # motion flag 00
    _, d = diags("0042-perfect_omelette.txt")
    assert [x.line for x in d if "'3:0s7'" in x.message] == [195]
    _, d = diags("0033-miso_soup.txt")
    assert [x.line for x in d if "'Assume'" in x.message] == [8]
    _, d = diags("ACT-0053-lentil_kofta-1.txt")
    assert [x.line for x in d if "'1:116'" in x.message] == [117]
    total = []
    for path in foon111_files():
        total += read_foon_text(path)[1]
    # ids in FOON-111 are consistent (no FK016); only the quirks above are errors
    assert not [x for x in total if x.code == "FK016"]
    assert sorted(x.code for x in total if x.is_error) == ["FK012", "FK013"]


def test_foon111_ids_headers_and_sharing():
    path = shared_path(*FOON111, "0001-whipped_cream.txt")
    assert b"\r\n" in path.read_bytes()
    plan, diagnostics = read_foon_text(path)
    assert not [d for d in diagnostics if d.is_error]
    assert plan.metadata.extra["sources"] == [
        "http://foonets.com/foon_subgraphs/subgraphs/0001-whipped_cream.mp4",
        "https://www.youtube.com/watch?v=jWvoUR_s1Vs",
    ]
    u1, u2 = plan.units[:2]
    # the output of unit 1 (mixer: off (ready), with [mixing bowl]) is the same node as
    # the input of unit 2, and the motion flag is per occurrence
    assert u1.outputs[0].object == u2.inputs[0].object
    mixer = next(n for n in plan.objects if n.id == u1.outputs[0].object)
    assert mixer.label == "mixer"
    assert [(s.label, s.related) for s in mixer.states] == [
        ("off (ready)", None),
        ("with", "mixing bowl"),
    ]
    bowl_in_u1 = u1.inputs[0]
    assert bowl_in_u1.moving is True
    actions = {a.id: a for a in plan.actions}
    assert (actions[u1.action].start_time, actions[u1.action].end_time) == ("Assumed", "Assumed")
    assert (actions[u2.action].label, actions[u2.action].start_time) == ("turn on", "1:10")
    pour = actions[plan.units[3].action]
    assert (pour.label, pour.composite) == ("pour", True)  # "pour*"
    goal = [n for n in plan.objects if n.category is not None]
    assert [(n.label, n.category) for n in goal] == [("whipped cream", "8")]  # dish category
    assert len(plan.objects) < sum(len(u.inputs) + len(u.outputs) for u in plan.units)


def test_label_only_and_placeholder_dialects():
    sadman = ("foon", "sadman3-task-tree-generation")
    plan, d = read_foon_text(shared_path(*sadman, "FOON.txt"))
    onion = plan.objects[0]
    assert (onion.label, [s.label for s in onion.states]) == ("onion", ["whole"])
    assert plan.units[0].inputs[0].moving is False  # no flag field: read as 0
    assert plan.metadata.extra["header"] == ["Date created:\t04.01.2022"]
    plan2, d2 = read_foon_text(shared_path(*sadman, "universal_FOON.txt"))
    # O1/S1/M1 everywhere: one FK016 warning per placeholder id, and labels decide
    assert sorted((x.code, x.line) for x in d2 if x.code == "FK016") == [
        ("FK016", 5),
        ("FK016", 8),
        ("FK016", 15),
    ]
    assert signature(plan2)[0] == signature(plan)[0]


def test_2017_and_mpii_dialects():
    plan, _ = read_foon_text(shared_path(*JAVA, "FOON_11.1.2017.txt"))
    bowl = next(n for n in plan.objects if n.label == "bowl")
    # trailing tab: no related object, no contents
    mixer_states = [n.states for n in plan.objects if n.label == "mixer"][0]
    assert mixer_states == [State(label="with bowl")]
    # {...} on a state that is not "contains"
    assert any(
        s.label == "with mixer" and s.contents == ["cream"]
        for n in plan.objects
        if n.label == "bowl"
        for s in n.states
    )
    assert bowl.states
    plan, d = read_foon_text(shared_path(*JAVA, "max_planck_revised-3.1.2017.txt"))
    first = plan.actions[0]
    assert (first.label, first.start_time, first.end_time) == ("remove", "9.205", "14.115")
    assert not [x for x in d if x.code == "FK011"]  # decimal seconds are regular times


def test_bracket_times_goals_and_assumed():
    plan, d = read_foon_text(
        shared_path(
            "foon", "davidpaulius-foon_to_pddl", "foon_examples", "FOON-0076-bloody_mary.txt"
        )
    )
    a = plan.actions[0]
    assert (a.label, a.start_time, a.end_time) == ("pour", "1:06", "1:10")  # <1:06-1:10>
    assert [n.label for n in plan.objects if n.goal] == ["bloody mary"]
    plan, _ = read_foon_text(
        shared_path("foon", "davidpaulius-olp_llm", "foon_prototypes", "make_tower_of_3_blocks.txt")
    )
    assert (plan.actions[0].start_time, plan.actions[0].end_time) == ("Assumed", "Assumed")
    sadman = shared_path("foon", "sadman3-consolidating-task-trees", "foon_subgraphs", "TXT")
    plan, _ = read_foon_text(sadman / "0001-whipped_cream.txt")
    assert (plan.actions[0].start_time, plan.actions[0].end_time) == ("1:10", "1:11")  # <a,b>


def test_several_intervals_and_irregular_bracket_times_are_kept_whole():
    text = "O\tbowl\t0\nM\tmix\t<1:00-1:04,1:05-1:07>\nO\tbowl\t1\n//\n"
    plan, d = parse_foon_text(text, "x.txt")
    assert (plan.actions[0].start_time, plan.actions[0].end_time) == ("<1:00-1:04,1:05-1:07>", None)
    assert codes_at(d, "FK011") == []  # several intervals of one motion: a FOON form
    again, _ = parse_foon_text(write_foon_text(plan), "x.txt")
    assert signature(again) == signature(plan)
    for odd in ("<1:00-1:04,1:05>", "<Assumed", "<1:00-1:04,>"):
        plan, d = parse_foon_text(text.replace("<1:00-1:04,1:05-1:07>", odd), "x.txt")
        assert plan.actions[0].start_time == odd and codes_at(d, "FK011") == [2], odd
    for case in ("assumed", "ASSUMED", "<assumed>"):
        _, d = parse_foon_text(text.replace("<1:00-1:04,1:05-1:07>", case), "x.txt")
        assert codes_at(d, "FK011") == [], case


def test_weighted_fixture_entity_success_rate_capital_o_and_instances():
    plan, diagnostics = read_foon_text(FOON / "weighted.txt")
    assert diagnostics == []
    labels = [n.label for n in plan.objects]
    assert "Orange Oil bottle" in labels  # a capital O inside a label is just text
    oil = next(n for n in plan.objects if n.label == "Orange Oil bottle")
    assert oil.states[0] == State(label="contains", contents=["Olive Oil"])
    pour, align, fry = plan.actions
    assert (pour.label, pour.composite, pour.entity, pour.success_rate) == (
        "pour",
        True,
        "robot",
        0.85,
    )
    assert (align.start_time, align.end_time, align.entity, align.success_rate) == (
        "1:06",
        "1:10",
        "human",
        0.5,
    )
    leg = next(n for n in plan.objects if n.label == "leg")
    assert leg.instance == 2
    egg = next(n for n in plan.objects if n.label == "fried egg")
    assert (egg.goal, egg.category) == (True, "23")
    assert plan.metadata.extra["sources"] == ["https://www.youtube.com/watch?v=abc//def"]
    # the frying pan with oil is one node, output of unit 1 and input of unit 3
    assert plan.units[0].outputs[0].object == plan.units[2].inputs[0].object


# -- malformed fixtures ------------------------------------------------------------------------


def read_malformed(name: str):
    path = MALFORMED / name
    plan, diagnostics = read_foon_text(path)
    assert all(d.path == str(path) for d in diagnostics)
    return plan, diagnostics


def test_truncated_units():
    plan, d = read_malformed("truncated.txt")
    assert [(x.code, x.line) for x in d] == [("FK013", 12)]  # kept without outputs
    assert len(plan.units) == 2 and plan.units[1].outputs == []
    plan, d = read_malformed("truncated_no_motion.txt")
    assert [(x.code, x.line) for x in d] == [("FK012", 12)]
    assert len(plan.units) == 1
    assert {n.label for n in plan.objects} == {"bowl", "water"}  # the spoon was not kept


def test_unknown_line_prefix():
    plan, d = read_malformed("unknown_prefix.txt")
    assert [(x.code, x.line) for x in d] == [("FK010", 3), ("FK010", 4)]
    assert "found 'X9'" in d[0].message and "found 'Onion'" in d[1].message
    assert len(plan.units) == 1 and len(plan.units[0].inputs) == 1


def test_bad_flags():
    plan, d = read_malformed("bad_flag.txt")
    assert [(x.code, x.line) for x in d] == [("FK010", 1), ("FK011", 3), ("FK010", 5)]
    assert "expected motion flag 0 or 1, found 'yes'" in d[0].message
    assert [r.moving for r in plan.units[0].inputs] == [False, False]
    assert [r.moving for r in plan.units[0].outputs] == [False, True]


def test_bad_times_are_kept_as_written():
    plan, d = read_malformed("bad_time.txt")
    assert [(x.code, x.line) for x in d] == [
        ("FK011", 2),
        ("FK011", 2),
        ("FK011", 6),
        ("FK010", 10),
    ]
    assert "'9:9s9'" in d[0].message and "'Assume'" in d[1].message
    assert [(a.start_time, a.end_time) for a in plan.actions] == [
        ("9:9s9", "Assume"),
        ("<Assumed", None),
        ("0:01", "0:02"),
    ]
    assert (plan.actions[2].entity, plan.actions[2].success_rate) == ("robot", None)


def test_state_before_object():
    plan, d = read_malformed("state_before_object.txt")
    assert [(x.code, x.line) for x in d] == [("FK015", 1), ("FK015", 5)]
    assert len(plan.units) == 1
    assert [s.label for s in plan.objects[0].states] == ["empty"]


def test_missing_separator():
    plan, d = read_malformed("missing_separator.txt")
    assert [(x.code, x.line) for x in d] == [("FK010", 5), ("FK014", 7)]
    assert len(plan.units) == 2


def test_empty_file():
    plan, d = read_malformed("empty.txt")
    assert plan.units == [] and [(x.code, x.severity.value) for x in d] == [("FK019", "warning")]


def test_not_utf8_and_unreadable_files(tmp_path):
    plan, d = read_malformed("not_utf8.txt")
    assert plan.units == [] and [(x.code, x.line) for x in d] == [("FK002", 2)]
    assert "0xe9" in d[0].message
    plan, d = read_foon_text(tmp_path / "missing.txt")
    assert plan.units == [] and [x.code for x in d] == ["FK001"]
    plan, d = read_foon_text(tmp_path)
    assert [x.code for x in d] == ["FK001"]


def test_crlf_lf_mix():
    plan, d = read_malformed("mixed_newlines.txt")
    assert d == []
    assert plan.metadata.extra["sources"] == ["http://example.org/a//b"]
    assert [s.label for s in plan.objects[1].states] == ["stirred"]
    lf = (MALFORMED / "mixed_newlines.txt").read_bytes().replace(b"\r\n", b"\n").decode()
    assert signature(parse_foon_text(lf)[0]) == signature(plan)


def test_text_argument_and_path_override():
    text = (FOON / "weighted.txt").read_text(encoding="utf-8")
    plan, _ = read_foon_text("ignored.txt", text=text, path="named.txt")
    assert (plan.metadata.source, plan.metadata.name) == ("named.txt", "named")
    assert signature(plan) == signature(read_foon_text(FOON / "weighted.txt")[0])


# -- writing and round trips -------------------------------------------------------------------


def round_trip(path: Path) -> None:
    plan, _ = read_once(path)
    text = write_foon_text(plan)
    again, diagnostics = parse_foon_text(text, str(path))
    assert signature(again) == signature(plan), path
    assert len(again.objects) == len(plan.objects), path
    assert again.metadata == plan.metadata
    assert write_foon_text(again) == text, path  # stable after one pass
    assert not [d for d in diagnostics if d.code in ("FK010", "FK015", "FK016")]


def test_round_trip_foon111():
    for path in foon111_files():
        round_trip(path)


def test_round_trip_2017_mpii_and_other_dialects():
    for path in foon_graph_files():
        if "FOON-111" not in path.parts:
            round_trip(path)


def test_writer_format():
    plan, _ = read_foon_text(FOON / "weighted.txt")
    text = write_foon_text(plan)
    lines = text.split("\n")
    assert lines[:3] == [
        "# Source:\thttps://www.youtube.com/watch?v=abc//def",
        "# Toy weighted FOON for foonkit tests",
        "//",
    ]
    assert lines[3] == "O0\tOrange Oil bottle\t1"
    assert "M0\tpour*\t0:10\t0:14\trobot\t0.85" in lines
    assert "O2\tleg#2\t1" in lines
    assert "O5\tfried egg\t0\t!\t23" in lines
    assert text.endswith("//\n") and "\r" not in text
    crlf = write_foon_text(plan, newline="\r\n")
    assert crlf == text.replace("\n", "\r\n")
    # the same input gives the same bytes, reading and writing
    assert write_foon_text(read_foon_text(FOON / "weighted.txt")[0]) == text
    assert plan_to_json(plan) == plan_to_json(read_foon_text(FOON / "weighted.txt")[0])


def test_determinism_on_real_data():
    path = shared_path(*FOON111, "0002-bacon_macaroni_and_cheese.txt")
    a, b = read_foon_text(path)[0], read_foon_text(path)[0]
    assert plan_to_json(a) == plan_to_json(b)
    assert write_foon_text(a).encode() == write_foon_text(b).encode()


@pytest.mark.parametrize(
    "plan, where",
    [
        (one_unit_plan(label="bo\twl"), "/objects/0/label"),
        (
            one_unit_plan(state=State(label="contains", contents=["salt,pepper"])),
            "/objects/0/states/0/contents/0",
        ),
        (one_unit_plan(state=State(label="in", related="bowl\n")), "/objects/0/states/0/related"),
        (one_unit_plan(label="size#2"), "/objects/0/label"),
        (one_unit_plan(action="pour*"), "/actions/0/label"),
        (one_unit_plan(start_time="<1:00>", end_time="1:05"), "/actions/0"),
    ],
)
def test_writer_refuses_what_would_not_read_back(plan, where):
    with pytest.raises(InputError) as err:
        write_foon_text(plan)
    assert err.value.where == where


def test_writer_refuses_dangling_ids():
    plan = one_unit_plan()
    bad = plan.model_copy(
        update={
            "units": [
                FunctionalUnit(id="u1", inputs=[UnitObject(object="o9")], action="a1", outputs=[])
            ]
        }
    )
    with pytest.raises(InputError, match="o9"):
        write_foon_text(bad)


def test_times_entity_and_rate_combinations_round_trip():
    cases = [
        dict(),
        dict(start_time="1:00"),
        dict(end_time="1:05"),
        dict(start_time="<Assumed", entity="robot"),
        dict(entity="robot"),
        dict(success_rate=0.25),
        dict(start_time="0:01", end_time="0:02", entity="human", success_rate=1.0),
    ]
    for fields in cases:
        plan = one_unit_plan(**fields)
        again, _ = parse_foon_text(write_foon_text(plan))
        assert signature(again) == signature(plan), fields


# -- property: random plans survive the text round trip ----------------------------------------


def _canonical(plan: Plan) -> Plan:
    """The plan as FOON text sees it: nodes equal at level 3 are one node (first goal/category
    settings merged the way the reader merges occurrences)."""
    return parse_foon_text(write_foon_text(plan))[0]


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(plans(free_text=True, max_objects=5, max_units=4))
def test_random_plans_round_trip_losslessly(plan):
    text = write_foon_text(plan)
    again, diagnostics = parse_foon_text(text, "random.txt")
    assert not [d for d in diagnostics if d.is_error]
    # Each unit keeps its objects at level 3, motion flags, action label, composite, times,
    # entity and success rate exactly.
    assert signature(again, goal_and_category=False) == signature(plan, goal_and_category=False)
    # goal and category are node properties: once shared at level 3 they are stable
    assert signature(_canonical(again)) == signature(again)
    keys = [object_key(n, 3) for n in plan.objects]
    if len(set(keys)) == len(keys):  # no two nodes merge: goal and category kept exactly
        assert signature(again) == signature(plan)
        assert write_foon_text(again) == text
    else:  # nodes merged on reading: stable from then on
        assert write_foon_text(_canonical(again)) == write_foon_text(again)


# -- performance (the lead's benchmark needs FOON-111 in < 0.5 s with merge, MPII in < 2 s) ----


def test_reading_speed():
    files = foon111_files()
    start = time.perf_counter()
    for path in files:
        read_foon_text(path)
    foon111 = time.perf_counter() - start
    start = time.perf_counter()
    read_foon_text(shared_path(*JAVA, "max_planck_revised-3.1.2017.txt"))
    mpii = time.perf_counter() - start
    print(f"FOON-111 (111 files): {foon111:.3f} s; MPII (13,574 units): {mpii:.3f} s")
    # generous bounds (a loaded CI machine); the report has the measured figures
    assert foon111 < 1.5 and mpii < 5.0


_fragments = st.sampled_from(
    [
        "O",
        "O1",
        "S",
        "S2",
        "M",
        "M3",
        "//",
        "#",
        "# Source:",
        "\t",
        "\n",
        "\r\n",
        "\r",
        " ",
        "bowl",
        "Onion",
        "0",
        "1",
        "00",
        "!",
        "8",
        "[cup]",
        "{salt,}",
        "{",
        "[",
        "<1:00-1:05>",
        "<Assumed",
        "Assumed",
        "1:10",
        "robot",
        "0.5",
        "x",
        "*",
        "#2",
        "\x85",
        "\u2028",
        "\u00b2",
        "\u0661",
        "nan",
        "inf",
    ]
)


@settings(max_examples=300, deadline=None)
@given(st.lists(_fragments, max_size=80).map("".join))
def test_reader_never_raises_on_content(text):
    plan, diagnostics = parse_foon_text(text, "fuzz.txt")
    assert Plan.model_validate(plan.model_dump()) == plan
    assert all(d.line is None or d.line >= 1 for d in diagnostics)
    again, _ = parse_foon_text(write_foon_text(plan), "fuzz.txt")
    assert signature(again) == signature(plan)


def test_bracket_in_the_end_field_round_trips():
    plan, _ = parse_foon_text("O0\tcup\t0\nS0\tempty\nM\t\t\t<1:00-1:05>\n//\n", "f.txt")
    action = plan.actions[0]
    assert (action.start_time, action.end_time) == (None, "<1:00-1:05>")
    again, _ = parse_foon_text(write_foon_text(plan), "f.txt")
    assert (again.actions[0].start_time, again.actions[0].end_time) == (None, "<1:00-1:05>")
