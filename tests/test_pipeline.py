"""End to end: synthetic demonstration -> annotations -> foonkit build -> the true plan."""

import pytest


@pytest.mark.parametrize("furniture,seed", [("coffee_table", 7), ("side_table", 3)])
def test_build_from_synthetic_annotations_recovers_the_true_plan(cli, tmp_path, furniture, seed):
    # coffee table, seed 7: a leg laid down and picked up again twice, and the table top and
    # the legs both tracked by pose (their instance numbers must not mix across classes)
    rec = tmp_path / "rec"
    res = cli(
        "synth",
        "--furniture",
        furniture,
        "--seed",
        seed,
        "--size",
        "96x72",
        "--fps",
        "6",
        "-o",
        rec,
    )
    assert res.code == 0, res
    res = cli("build", rec / "annotations.json", "-o", tmp_path / "built.json")
    assert res.code == 0, res
    res = cli("validate", "--domain", "auto", tmp_path / "built.json", rec / "plan.json")
    assert res.code == 0, res
    res = cli("diff", rec / "plan.json", tmp_path / "built.json")
    assert res.code == 0 and res.out.strip() == "No changes.", res
