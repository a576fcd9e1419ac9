"""Decoded plans from the released IKEA ASM predictions validate against their domains."""

from __future__ import annotations

import pytest

from foonkit.check.domain import check_plan_against_domain
from foonkit.decode.build import build_plan
from foonkit.domains import domain_for_video, load_domain
from foonkit.io.ikea_asm import read_ikea
from foonkit.metrics.plans import unit_prf
from tests.support import shared_path


def decoded_errors(model, videos_per_type=None):
    tracks = read_ikea(
        shared_path("ikea_asm", "predictions", f"{model}_rgb_top__segments_pred.csv.gz")
    )
    gt = read_ikea(shared_path("ikea_asm", "gt_segments_test_derived.json"))
    taken, bad, gains = {}, {}, []
    for video, track in tracks.items():
        furniture = video.split("/")[0]
        if videos_per_type is not None and taken.get(furniture, 0) >= videos_per_type:
            continue
        taken[furniture] = taken.get(furniture, 0) + 1
        domain = load_domain(domain_for_video(video))
        plan = build_plan(track, domain).plan
        errors = [d for d in check_plan_against_domain(plan, domain) if d.is_error]
        if errors:
            bad[video] = errors[:3]
        ref = build_plan(gt[video], domain).plan
        naive = build_plan(track, domain, decode_mode="none").plan
        gains.append(unit_prf(ref, plan)["unit_f1"] - unit_prf(ref, naive)["unit_f1"])
    return bad, gains


def test_decoded_p3d_plans_validate_on_a_sample():
    bad, gains = decoded_errors("p3d", videos_per_type=2)
    assert bad == {}
    assert sum(gains) / len(gains) > 0.0


@pytest.mark.slow
@pytest.mark.parametrize("model", ["p3d", "c3d"])
def test_all_decoded_plans_validate_and_beat_naive(model):
    bad, gains = decoded_errors(model)
    assert bad == {}
    assert len(gains) == 117
    assert sum(gains) / len(gains) >= 0.10  # the target
