"""The robust decoder on the released IKEA ASM predictions (valid plans, the issue's targets),
and the decoder without priors still making today's plans, byte for byte."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from foonkit.check.domain import check_plan_against_domain
from foonkit.check.goal import reaches_goal
from foonkit.decode.build import build_plan
from foonkit.decode.params import DecodeParams
from foonkit.domains import domain_for_video, load_domain
from foonkit.io.ikea_asm import read_ikea
from foonkit.metrics.plans import unit_prf
from tests.support import REPO, TEST_DATA, shared_path

TARGET_F1 = {"p3d": 0.80, "c3d": 0.70}  # the robust decoder's targets (issue: P3D held out)


def robust_scores(model, videos_per_type=None):
    tracks = read_ikea(
        shared_path("ikea_asm", "predictions", f"{model}_rgb_top__segments_pred.csv.gz")
    )
    gt = read_ikea(shared_path("ikea_asm", "gt_segments_test_derived.json"))
    taken, bad, f1, goals = {}, {}, [], 0
    for video, track in tracks.items():
        furniture = video.split("/")[0]
        if videos_per_type is not None and taken.get(furniture, 0) >= videos_per_type:
            continue
        taken[furniture] = taken.get(furniture, 0) + 1
        domain = load_domain(domain_for_video(video))
        plan = build_plan(track, domain, params=DecodeParams.robust()).plan
        errors = [d for d in check_plan_against_domain(plan, domain) if d.is_error]
        if errors:
            bad[video] = errors[:3]
        goals += bool(reaches_goal(plan, domain))
        f1.append(unit_prf(build_plan(gt[video], domain).plan, plan)["unit_f1"])
    return bad, f1, goals


def test_robust_plans_validate_on_a_sample():
    bad, f1, goals = robust_scores("c3d", videos_per_type=2)
    assert bad == {} and len(f1) == 8 and goals == 8


@pytest.mark.slow
@pytest.mark.parametrize("model", ["p3d", "c3d"])
def test_all_robust_plans_validate_and_reach_the_targets(model):
    bad, f1, goals = robust_scores(model)
    assert bad == {}
    assert len(f1) == 117
    assert np.mean(f1) >= TARGET_F1[model]


def manifest(folder) -> str:
    """``find . -name '*.json' | sort | xargs sha256sum`` inside ``folder``."""
    files = sorted("./" + p.relative_to(folder).as_posix() for p in folder.rglob("*.json"))
    lines = [f"{hashlib.sha256((folder / f[2:]).read_bytes()).hexdigest()}  {f}" for f in files]
    return "\n".join(lines) + "\n"


@pytest.mark.slow
@pytest.mark.parametrize("model", ["p3d", "c3d"])
@pytest.mark.parametrize("decode", ["viterbi", "none"])
def test_plans_without_priors_keep_their_bytes(cli, tmp_path, monkeypatch, model, decode):
    """The regression manifests were made before the priors existed, from the repository root
    with the input named ``../shared/data/...`` (plans record their source path)."""
    name = f"{model}_rgb_top__segments_pred.csv.gz"
    path = shared_path("ikea_asm", "predictions", name)
    rel = f"../shared/data/ikea_asm/predictions/{name}"
    if (REPO / rel).resolve() != path.resolve():
        pytest.skip(f"the manifests name the input {rel}; the shared data is elsewhere")
    monkeypatch.chdir(REPO)
    res = cli("build", rel, "--decode", decode, "-o", tmp_path)
    assert res.code == 0, res
    want = (TEST_DATA / "regression" / f"{model}_{decode}.sha256").read_text()
    assert manifest(tmp_path) == want


@pytest.mark.slow
def test_ground_truth_plans_keep_their_bytes(cli, tmp_path, monkeypatch):
    path = shared_path("ikea_asm", "gt_segments_test_derived.json")
    rel = "../shared/data/ikea_asm/gt_segments_test_derived.json"
    if (REPO / rel).resolve() != path.resolve():
        pytest.skip(f"the manifest names the input {rel}; the shared data is elsewhere")
    monkeypatch.chdir(REPO)
    res = cli("build", rel, "-o", tmp_path)
    assert res.code == 0, res
    assert manifest(tmp_path) == (TEST_DATA / "regression" / "gt.sha256").read_text()
