"""The robust-decoding options: goal prior, calibrated background, duration models, inferred
steps. The pruned decoder stays exact with them on (same path as the dense reference given the
same scores), and each option does what it says on cases with a known answer."""

from __future__ import annotations

import importlib.util
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from foonkit.check.domain import check_plan_against_domain
from foonkit.check.goal import reaches_goal
from foonkit.decode import viterbi
from foonkit.decode.build import build_plan
from foonkit.decode.compiled import compile_domain
from foonkit.decode.durations import Duration, DurationModel
from foonkit.decode.evidence import calibrate, decoder_runs
from foonkit.decode.params import DecodeParams
from foonkit.decode.priors import HARD_GOAL_WEIGHT, goal_scores, missing_per_state
from foonkit.decode.track import project
from foonkit.domains import load_domain
from foonkit.errors import InputError, UnknownName
from foonkit.io.ikea_asm import ACTION_CLASSES
from foonkit.schema.track import Track

_spec = importlib.util.spec_from_file_location(
    "reference_viterbi", Path(__file__).with_name("reference_viterbi.py")
)
_ref = importlib.util.module_from_spec(_spec)
sys.modules["reference_viterbi"] = _ref
_spec.loader.exec_module(_ref)

from test_build_viterbi_exact import random_runs, same  # noqa: E402

SIDE = "ikea_lack_side_table"
IDX = {label: i for i, label in enumerate(ACTION_CLASSES)}
PU, AL, SP, TI = "pick up leg", "align leg screw with table thread", "spin leg", "tighten leg"
FTT, FT = "flip table top", "flip table"
ROBUST = DecodeParams(
    goal="soft", goal_weight=50.0, background_weight=0.1, hide_rate=0.05, split_frames=20
)


def durations_for(cd, rng) -> DurationModel:
    rows = []
    for lc in cd.labels:
        lo = int(rng.integers(1, 20))
        rows.append((lc.label, Duration(lo, lo + float(rng.uniform(0, 60)))))
    return DurationModel(tuple(rows), 0.05, 3)


@pytest.mark.parametrize("domain", ["ikea_lack_side_table", "ikea_kallax_drawer"])
@pytest.mark.parametrize("compiled", [True, False])
def test_decoder_with_priors_matches_the_dense_reference(domain, compiled, monkeypatch):
    if compiled and viterbi.kernel.forward is None:
        pytest.skip("numba is not installed: only the numpy forward pass exists")
    monkeypatch.setattr(viterbi, "USE_KERNEL", compiled)
    cd = compile_domain(load_domain(domain))
    rng = np.random.default_rng(7)
    cases = 8 if domain == SIDE else 4
    for case in range(cases):
        runs = random_runs(cd, rng, K=int(rng.integers(1, 40)), quantised=case % 2 == 0)
        params = DecodeParams(
            switch_penalty=float(rng.choice([1.0, 3.0])),
            goal=["soft", "hard"][case % 2],
            goal_weight=float(rng.choice([5.0, 40.0])),
            durations=durations_for(cd, rng) if case % 3 else None,
            duration_weight=float(rng.choice([0.5, 1.0])),
        )
        prob = viterbi._Problem(runs, cd, params)
        priors = (prob.E, prob.dmin, prob.entry, prob.final)
        ref_params = _ref.DecodeParams(
            switch_penalty=params.switch_penalty, irregular_penalty=params.irregular_penalty
        )
        ref = _ref.decode(runs, cd, ref_params, priors)
        same(viterbi.decode(runs, cd, params), ref)


def test_priors_off_record_the_parameters_as_before():
    old = {
        "switch_penalty": 3.0,
        "irregular_penalty": 100.0,
        "emission_weight": 1.0,
        "max_entry_runs": 4,
        "min_frames_scale": 1.0,
        "initial_penalty": 0.0,
        "beam": None,
    }
    plain = DecodeParams()
    assert plain.record() == old
    assert not plain.priors_on and ROBUST.priors_on and DecodeParams.robust().priors_on
    off = DecodeParams.robust().priors_off()
    assert not off.priors_on and off.switch_penalty == DecodeParams.robust().switch_penalty > 3
    rec = ROBUST.record()
    assert rec["goal"] == "soft" and rec["goal_weight"] == 50.0 and "durations" not in rec
    assert "goal_weight" not in replace(ROBUST, goal="hard").record()


def test_goal_scores_count_missing_instances():
    cd = compile_domain(load_domain(SIDE))
    missing = missing_per_state(cd)
    start = cd.initial[0][0]
    assert missing[start] == 4  # four free legs (the top starts upright, as it must end)
    assert missing.min() == 0
    np.testing.assert_array_equal(goal_scores(cd, "off", 10.0), 0.0)
    np.testing.assert_array_equal(goal_scores(cd, "soft", 10.0), -10.0 * missing)
    np.testing.assert_array_equal(goal_scores(cd, "hard", 10.0), -HARD_GOAL_WEIGHT * missing)
    with pytest.raises(UnknownName, match="goal mode"):
        goal_scores(cd, "strict", 1.0)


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
        video="synthetic", labels=ACTION_CLASSES, frame_index=np.arange(len(P)), frame_probs=P
    )


def actions(plan):
    objects = {o.id: o for o in plan.objects}
    return [
        (a.label, objects[a.roles["part"]].name, bool(a.params.get("inferred")))
        for a in plan.actions
    ]


LEG = [(30, {PU: 0.8}), (30, {AL: 0.8}), (80, {SP: 0.8})]


def test_goal_prior_infers_the_leg_the_recognizer_missed():
    # three legs seen; the fourth leg's frames read as background; the table is flipped last
    spec = [(10, {}), (30, {FTT: 0.8}), *LEG * 3, (140, {PU: 0.05, AL: 0.05, SP: 0.05})]
    spec += [(40, {FT: 0.8}), (10, {})]
    track = scores(spec)
    domain = load_domain(SIDE)
    plain = build_plan(track, domain).plan
    assert len(plain.actions) == 11 and reaches_goal(plain, domain) is False
    plan = build_plan(track, domain, params=ROBUST).plan
    assert actions(plan)[10:13] == [
        ("pick_up", "leg#4", True),
        ("align", "leg#4", True),
        ("spin", "leg#4", True),
    ]
    assert not any(inferred for *_, inferred in actions(plan)[:10])
    assert actions(plan)[-1] == ("flip_table", "table_top", False)
    inferred = [a for a in plan.actions if a.params.get("inferred")]
    seen = [a for a in plan.actions if not a.params.get("inferred")]
    assert max(a.confidence for a in inferred) < min(a.confidence for a in seen)
    # the inferred steps take their frames from the background stretch where the leg was missed
    gap = (10 + 30 + 3 * 140, 10 + 30 + 3 * 140 + 139)
    assert all(gap[0] <= a.span.start <= a.span.end <= gap[1] for a in inferred)
    assert reaches_goal(plan, domain) is True
    assert check_plan_against_domain(plan, domain) == []
    assert plan.metadata.extra["decode_params"]["goal"] == "soft"


def test_grammar_inserts_the_align_between_pick_up_and_spin():
    # the align was called background: with the calibrated background the decoder puts an
    # (inferred) align there rather than spin a leg that was never aligned
    spec = [(10, {}), (30, {FTT: 0.8}), (30, {PU: 0.8}), (30, {AL: 0.02})]
    spec += [(80, {SP: 0.8}), (10, {})]
    track = scores(spec)
    domain = load_domain(SIDE)
    params = replace(ROBUST, goal="off")
    got = actions(build_plan(track, domain, params=params).plan)
    assert got == [
        ("flip_top", "table_top", False),
        ("pick_up", "leg#1", False),
        ("align", "leg#1", True),
        ("spin", "leg#1", False),
    ]


def test_hard_goal_reaches_the_goal_even_against_the_evidence():
    spec = [(10, {}), (30, {FTT: 0.8}), *LEG * 4, (60, {})]
    track = scores(spec)
    domain = load_domain(SIDE)
    soft = build_plan(track, domain, params=replace(ROBUST, goal_weight=0.5)).plan
    assert reaches_goal(soft, domain) is False  # the table is never flipped upright
    hard = build_plan(track, domain, params=replace(ROBUST, goal="hard")).plan
    assert reaches_goal(hard, domain) is True
    assert actions(hard)[-1] == ("flip_table", "table_top", True)


def test_calibration_per_frame_matches_the_segment_form():
    cd = compile_domain(load_domain(SIDE))
    track = scores([(10, {}), (30, {PU: 0.7}), (5, {AL: 0.3}), (20, {SP: 0.6})])
    starts, ends, lab = track.runs()
    seg = Track(
        video="synthetic",
        labels=ACTION_CLASSES,
        starts=starts,
        ends=ends,
        label_idx=lab,
        probs=track.frame_probs[starts],
    )
    a = decoder_runs(track, cd, 0.2, 0.1)
    b = decoder_runs(seg, cd, 0.2, 0.1)
    np.testing.assert_allclose(a.logp, b.logp)
    np.testing.assert_array_equal(a.meanp, project(track, cd).meanp)  # confidences unchanged
    plain = decoder_runs(track, cd)
    np.testing.assert_array_equal(plain.logp, project(track, cd).logp)
    pd = np.array([[0.5, 0.3, 0.2]])
    np.testing.assert_allclose(calibrate(pd, 0.1, 0.5), [[0.05, 0.55, 0.45]])


def test_bad_prior_parameters_are_rejected():
    for bad in (
        dict(background_weight=0.0),
        dict(hide_rate=-0.1),
        dict(goal_weight=-1.0),
        dict(duration_weight=-1.0),
    ):
        with pytest.raises(InputError):
            DecodeParams(**bad)
    with pytest.raises(UnknownName, match="goal mode"):
        DecodeParams(goal="always")
