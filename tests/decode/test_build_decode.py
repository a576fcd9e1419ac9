"""Naive and decoded builds on synthetic score sequences with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from foonkit.check.domain import check_plan_against_domain
from foonkit.decode.build import build_plan
from foonkit.domains import load_domain
from foonkit.io.ikea_asm import ACTION_CLASSES
from foonkit.schema.track import Track

SIDE = "ikea_lack_side_table"
IDX = {label: i for i, label in enumerate(ACTION_CLASSES)}


def scores(spec, floor=0.01):
    """Per-frame probabilities: spec = [(n_frames, {label: prob, ...}), ...]; rest = NA."""
    rows = []
    for n, probs in spec:
        row = np.full(len(ACTION_CLASSES), floor)
        for label, p in probs.items():
            row[IDX[label]] = p
        row[IDX["NA"]] = max(floor, 1.0 - sum(probs.values()))
        rows += [row / row.sum()] * n
    P = np.array(rows)
    return Track(
        video="synthetic",
        labels=ACTION_CLASSES,
        frame_index=np.arange(len(P)),
        frame_probs=P,
        fps=25.0,
    )


def units(plan):
    objects = {o.id: o for o in plan.objects}
    return [f"{a.label}({objects[a.roles['part']].name})" for a in plan.actions]


def errors(plan, domain=SIDE):
    return [d for d in check_plan_against_domain(plan, load_domain(domain)) if d.is_error]


PU, AL, SP, TI = "pick up leg", "align leg screw with table thread", "spin leg", "tighten leg"
FTT, FT = "flip table top", "flip table"


def test_flicker_is_smoothed_by_the_decoder():
    track = scores(
        [
            (10, {}),
            (30, {PU: 0.8}),
            (30, {AL: 0.8}),
            (40, {SP: 0.8}),
            (10, {TI: 0.45, SP: 0.40}),
            (40, {SP: 0.8}),
            (10, {}),
        ]
    )
    naive = build_plan(track, load_domain(SIDE), decode_mode="none").plan
    decoded = build_plan(track, load_domain(SIDE), decode_mode="viterbi").plan
    assert units(naive) == [
        "pick_up(leg#1)",
        "align(leg#1)",
        "spin(leg#1)",
        "tighten(leg#1)",
        "spin(leg#1)",
    ]
    assert units(decoded) == ["pick_up(leg#1)", "align(leg#1)", "spin(leg#1)"]
    assert errors(decoded) == []


def test_missed_action_is_recovered_from_the_grammar():
    # align is never the argmax (spin edges it out) but skipping it is an irregular step
    track = scores(
        [
            (10, {}),
            (30, {FTT: 0.8}),
            (30, {PU: 0.8}),
            (25, {SP: 0.45, AL: 0.40}),
            (60, {SP: 0.8}),
            (10, {}),
        ]
    )
    naive = build_plan(track, load_domain(SIDE), decode_mode="none").plan
    decoded = build_plan(track, load_domain(SIDE), decode_mode="viterbi").plan
    assert units(naive) == ["flip_top(table_top)", "pick_up(leg#1)", "spin(leg#1)"]
    assert units(decoded) == [
        "flip_top(table_top)",
        "pick_up(leg#1)",
        "align(leg#1)",
        "spin(leg#1)",
    ]
    assert (decoded.actions[2].span.start, decoded.actions[2].span.end) == (70, 94)


def test_out_of_order_action_is_dropped_by_the_decoder():
    track = scores(
        [
            (10, {}),
            (30, {FTT: 0.8}),
            (20, {PU: 0.8}),
            (20, {AL: 0.8}),
            (40, {SP: 0.8}),
            (30, {FT: 0.8}),
            (12, {AL: 0.6}),
            (20, {}),
        ]
    )
    naive = build_plan(track, load_domain(SIDE), decode_mode="none").plan
    decoded = build_plan(track, load_domain(SIDE), decode_mode="viterbi").plan
    assert units(naive)[-1] == "align(leg#1)"
    assert {d.code for d in errors(naive)} == {"FK404"}  # the top is upright again
    assert units(decoded) == [
        "flip_top(table_top)",
        "pick_up(leg#1)",
        "align(leg#1)",
        "spin(leg#1)",
        "flip_table(table_top)",
    ]
    assert errors(decoded) == []


def test_fifth_leg():
    leg = [(20, {PU: 0.8}), (20, {AL: 0.8}), (30, {SP: 0.8}), (20, {TI: 0.8}), (5, {})]
    track = scores([(10, {})] + leg * 5)
    naive = build_plan(track, load_domain(SIDE), decode_mode="none")
    decoded = build_plan(track, load_domain(SIDE), decode_mode="viterbi")
    assert "pick_up(leg#5)" in units(naive.plan)
    assert "FK405" in {d.code for d in errors(naive.plan)}
    assert naive.warnings and "leg#5" in naive.warnings[0]
    names = units(decoded.plan)
    # the decoder never invents a fifth leg: the fifth group is explained by taking an
    # inserted leg out again (an irregular but legal step), so the plan stays valid
    assert not any("leg#5" in n for n in names)
    assert {o.instance for o in decoded.plan.objects if o.label == "leg"} == {1, 2, 3, 4}
    assert sum(n.startswith("tighten") for n in names) >= 4
    assert errors(decoded.plan) == []


def test_decoded_units_keep_span_and_confidence():
    track = scores([(10, {}), (30, {PU: 0.8}), (10, {})])
    plan = build_plan(track, load_domain(SIDE)).plan  # default with scores: viterbi
    assert plan.metadata.extra["decode"] == "viterbi"
    (action,) = plan.actions
    assert (action.span.start, action.span.end) == (10, 39)
    assert action.confidence == pytest.approx(0.8 / (0.8 + 0.2 + 31 * 0.01), rel=1e-6)
    assert plan.metadata.domain == SIDE


def test_segment_form_decodes_like_frames():
    spec = [
        (10, {}),
        (30, {FTT: 0.8}),
        (30, {PU: 0.8}),
        (25, {SP: 0.45, AL: 0.40}),
        (60, {SP: 0.8}),
        (10, {}),
    ]
    track = scores(spec)
    ends = np.cumsum([n for n, _ in spec]) - 1
    starts = np.concatenate(([0], ends[:-1] + 1))
    probs = track.frame_probs[starts]  # constant within each block: the block mean
    seg = Track(
        video="s",
        labels=ACTION_CLASSES,
        starts=starts,
        ends=ends,
        label_idx=probs.argmax(axis=1),
        probs=probs,
    )
    a = build_plan(track, load_domain(SIDE)).plan
    b = build_plan(seg, load_domain(SIDE)).plan
    assert (
        units(a)
        == units(b)
        == ["flip_top(table_top)", "pick_up(leg#1)", "align(leg#1)", "spin(leg#1)"]
    )
