"""Shipped domains: loading, coverage of the IKEA ASM labels, checks, and the real ground truth."""

from __future__ import annotations

import json

import pytest

from foonkit.check.domain import check_plan_against_domain
from foonkit.check.load import document_from_data
from foonkit.decode.build import build_plan
from foonkit.domains import domain_for_video, load_domain, shipped_domains
from foonkit.errors import InputError, UnknownName
from foonkit.io.ikea_asm import ACTION_CLASSES
from tests.plans import make_plan, obj
from tests.support import shared_path

NAMES = [
    "ikea_kallax_drawer",
    "ikea_lack_coffee_table",
    "ikea_lack_side_table",
    "ikea_lack_tv_bench",
]


def validate_domain_data(data, where):
    return document_from_data({**data, "kind": "domain"}, where).diagnostics


def test_four_domains_ship_and_each_knows_all_33_labels():
    assert shipped_domains() == NAMES
    mapped = set()
    for name in NAMES:
        d = load_domain(name)
        known = set(d.labels) | set(d.background) | set(d.foreign)
        assert known == set(ACTION_CLASSES), name
        assert set(d.background) == {"NA", "other"}
        mapped |= set(d.labels)
    assert mapped == set(ACTION_CLASSES) - {"NA", "other"}


def test_observed_labels_are_mapped_per_furniture_type():
    info = json.loads(shared_path("ikea_asm", "furniture_types.json").read_text())
    for furniture, labels in info["labels_observed_in_test"].items():
        d = load_domain(domain_for_video(f"{furniture}/x"))
        assert set(labels) - {"NA", "other"} <= set(d.labels), furniture


def test_unknown_domain_lists_the_shipped_ones():
    with pytest.raises(UnknownName) as info:
        load_domain("lack")
    assert "ikea_lack_side_table" in str(info.value)


def test_domain_file_problems(tmp_path):
    data = load_domain("ikea_lack_side_table").model_dump(mode="json")
    data["actions"]["spin"]["roles"]["part"] = ["bolt"]
    data["labels"]["dance"] = {"action": "boogie", "roles": {"part": "leg"}}
    codes = [d.code for d in validate_domain_data(data, "d.yaml")]
    assert codes.count("FK409") >= 2
    path = tmp_path / "bad.yaml"
    path.write_text("schema_version: '1.0'\nkind: domain\nname: x\nobjects: {}\nactions: {}\n")
    with pytest.raises(InputError, match="FK004"):
        load_domain(path)
    path.write_text("kind: [unclosed\n")
    with pytest.raises(InputError, match="expected YAML"):
        load_domain(path)


def test_plan_check_reports_unknown_action_class_and_precondition():
    d = load_domain("ikea_lack_side_table")
    objects = [
        obj("o1", "leg", "free", instance=1),
        obj("o2", "leg", "aligned", instance=1, related="table_top"),
        obj("o3", "table_top", "upright"),
        obj("o4", "bolt", "free"),
    ]
    plan = make_plan(
        objects,
        [
            (["o1", "o3"], "align", ["o2", "o3"], {"part": "o1", "base": "o3"}),
            (["o4"], "dance", ["o4"], {"part": "o4"}),
        ],
    )
    codes = sorted(d.code for d in check_plan_against_domain(plan, d))
    # align on an upright top; dance; bolt; and the table is not assembled (a warning)
    assert codes == ["FK401", "FK402", "FK404", "FK417"]


def test_all_117_ground_truth_plans_validate_against_their_domains():
    from foonkit.io.ikea_asm import read_ikea

    tracks = read_ikea(shared_path("ikea_asm", "gt_segments_test_derived.json"))
    bad, empty = {}, []
    for video, track in tracks.items():
        domain = load_domain(domain_for_video(video))
        result = build_plan(track, domain)
        errors = [d for d in check_plan_against_domain(result.plan, domain) if d.is_error]
        if errors or result.warnings:
            bad[video] = (errors[:2], result.warnings[:2])
        if not result.plan.units:
            empty.append(video)
    assert bad == {}
    assert empty == ["Lack_Coffee_Table/0014_black_floor_08_04_2019_08_28_11_07"]  # all NA


def test_shipped_domain_files_validate_clean_and_json_form_loads(tmp_path):
    import yaml

    from foonkit.resources import domain_file

    for name in NAMES:
        path = domain_file(name)
        data = yaml.safe_load(path.read_text())
        assert data["kind"] == "domain" and data["schema_version"] == "1.0"
        assert validate_domain_data(data, str(path)) == []
    as_json = tmp_path / "side.json"
    as_json.write_text(json.dumps(load_domain("ikea_lack_side_table").model_dump(mode="json")))
    assert load_domain(as_json).name == "ikea_lack_side_table"
