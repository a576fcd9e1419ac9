"""``foonkit compile`` and ``foonkit execute --sim dryrun``: outputs, exit codes, bad input."""

import json

import jsonschema
import numpy as np
import pytest

from foonkit.compile.assembly import read_final_state
from foonkit.geometry import pose_error, relative_pose
from foonkit.io.furniture import load_furniture
from foonkit.resources import example, furniture_dir, schemas_dir

PLAN = example("ikea/demo") / "plan.json"
SCENE = furniture_dir("side_table") / "scene.json"


def schema(name: str) -> dict:
    return json.loads((schemas_dir() / f"{name}.schema.json").read_text())


def test_compile_writes_a_program_that_matches_its_schema(cli, tmp_path):
    out = tmp_path / "program.json"
    res = cli("compile", PLAN, "-o", out)
    assert res.code == 0, res
    assert "18 units" in res.out
    data = json.loads(out.read_text())
    jsonschema.validate(data, schema("program"))
    assert data["kind"] == "program" and data["scene"].endswith("scene.json")


def test_execute_dryrun_writes_trace_and_final_state(cli, tmp_path):
    out = tmp_path / "trace.json"
    res = cli("execute", PLAN, "--sim", "dryrun", "-o", out)
    assert res.code == 0, res
    assert "[18/18] u18 flip_table table_top: success" in res.err  # a line per unit
    trace = json.loads(out.read_text())
    jsonschema.validate(trace, schema("trace"))
    assert trace["success"] and trace["final_state"] == "final_state.json"
    assert [p["part"] for p in trace["parts"]] == ["leg#1", "leg#2", "leg#3", "leg#4"]
    # checked from the file against parts.json, not from the trace's verdict
    final = read_final_state(tmp_path / "final_state.json")
    furniture = load_furniture(furniture_dir("side_table"))
    for leg in furniture.legs:
        position, rotation = pose_error(
            relative_pose(final["table_top"], final[leg.id]), leg.T_top_part
        )
        assert position < 1e-5 and rotation < 1e-4


def test_execute_takes_a_compiled_program(cli, tmp_path):
    program = tmp_path / "program.json"
    assert cli("compile", PLAN, "-o", program).code == 0
    res = cli("execute", program, "--sim", "dryrun", "-o", tmp_path / "trace.json")
    assert res.code == 0, res


def test_outputs_are_not_replaced_without_overwrite(cli, tmp_path):
    program, trace = tmp_path / "program.json", tmp_path / "trace.json"
    assert cli("compile", PLAN, "-o", program).code == 0
    res = cli("compile", PLAN, "-o", program)
    assert res.code == 2 and "pass --overwrite" in res.err
    assert cli("execute", program, "--sim", "dryrun", "-o", trace).code == 0
    before = (tmp_path / "final_state.json").read_bytes()
    # a new trace name, but final_state.json beside it exists: refused before any work
    res = cli("execute", program, "--sim", "dryrun", "-o", tmp_path / "trace2.json")
    assert res.code == 2 and "final_state.json" in res.err and "pass --overwrite" in res.err
    assert not (tmp_path / "trace2.json").exists()
    assert (tmp_path / "final_state.json").read_bytes() == before
    res = cli("execute", program, "--sim", "dryrun", "-o", trace, "--overwrite")
    assert res.code == 0, res


def _program_with(tmp_path, cli, kind: str, unit: int = -1):
    program = tmp_path / "program.json"
    assert cli("compile", PLAN, "-o", program).code == 0
    data = json.loads(program.read_text())
    data["units"][unit]["primitives"][0]["kind"] = kind
    program.write_text(json.dumps(data))
    return program


def test_an_unsupported_action_fails_the_run_and_is_named(cli, tmp_path):
    program = _program_with(tmp_path, cli, "levitate")
    out = tmp_path / "trace.json"
    res = cli("execute", program, "--sim", "dryrun", "-o", out)
    assert res.code == 1
    assert "u18" in res.err and "unsupported" in res.err and "levitate" in res.err
    trace = json.loads(out.read_text())  # the trace is still written, complete
    assert trace["units"][-1]["status"] == "unsupported" and not trace["success"]


def test_skip_unsupported_passes_over_it_and_says_so(cli, tmp_path):
    program = _program_with(tmp_path, cli, "levitate")
    out = tmp_path / "trace.json"
    res = cli("execute", program, "--sim", "dryrun", "--skip-unsupported", "-o", out)
    assert res.code == 0, res
    assert json.loads(out.read_text())["units"][-1]["status"] == "skipped"


def test_a_failing_unit_stops_the_run_and_leaves_the_rest_invalid(cli, tmp_path):
    program = _program_with(tmp_path, cli, "levitate", unit=2)
    out = tmp_path / "trace.json"
    res = cli("execute", program, "--sim", "dryrun", "-o", out)
    assert res.code == 1 and "u3" in res.err
    statuses = [u["status"] for u in json.loads(out.read_text())["units"]]
    assert statuses[:3] == ["success", "success", "unsupported"]
    assert set(statuses[3:]) == {"invalid"}


@pytest.mark.parametrize(
    "args, message",
    [
        (["--sim", "nosuch"], "unknown executor 'nosuch'"),
        (["--sim", "dryrun", "--gui"], "takes no --gui"),
        (["--sim", "dryrun", "--planner", "ompl"], "takes no --planner"),
        (["--sim", "dryrun", "--record", "rec"], "takes no --record"),
    ],
)
def test_usage_errors_exit_2_without_output(cli, tmp_path, args, message):
    out = tmp_path / "trace.json"
    res = cli("execute", PLAN, *args, "-o", out)
    assert res.code == 2 and message in res.err, res
    assert len(res.err.strip().splitlines()) == 1
    assert not out.exists() and not (tmp_path / "final_state.json").exists()


def test_bad_plan_and_scene_files_exit_2(cli, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    res = cli("execute", bad, "--sim", "dryrun", "-o", tmp_path / "t.json")
    assert res.code == 2 and "bad.json" in res.err
    res = cli("execute", tmp_path / "missing.json", "--sim", "dryrun", "-o", tmp_path / "t.json")
    assert res.code == 2 and "missing.json" in res.err
    res = cli("compile", PLAN, "--scene", tmp_path / "nope.json", "-o", tmp_path / "p.json")
    assert res.code == 2 and "nope.json" in res.err
    res = cli("compile", PLAN, "-o", tmp_path / "p.txt")
    assert res.code == 2 and ".json" in res.err
    assert not any(tmp_path.glob("t.json")) and not any(tmp_path.glob("p.*"))


def test_a_plan_without_poses_exits_2_naming_the_unit(cli, tmp_path):
    data = json.loads(PLAN.read_text())
    for a in data["actions"]:
        a["params"].pop("target_pose", None)
    for o in data["objects"]:
        o.pop("pose", None)
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps(data))
    res = cli("execute", plan, "--sim", "dryrun", "-o", tmp_path / "trace.json")
    assert res.code == 2 and "u3" in res.err and "leg#3" in res.err
    assert not (tmp_path / "trace.json").exists()


def test_dryrun_final_state_moves_attached_legs_with_the_flipped_table(cli, tmp_path):
    assert cli("execute", PLAN, "--sim", "dryrun", "-o", tmp_path / "t.json").code == 0
    final = read_final_state(tmp_path / "final_state.json")
    assert final["table_top"][2, 2] > 0.999  # upright again
    assert all(final[f"leg#{k}"][2, 3] < final["table_top"][2, 3] for k in range(1, 5))
    assert np.isclose(min(final[f"leg#{k}"][2, 3] for k in range(1, 5)), 0.30, atol=1e-6)
