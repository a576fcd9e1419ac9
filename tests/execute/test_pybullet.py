"""The pybullet executor end to end: one leg screwed in, grasps, determinism, bad targets,
the motion record (``--record``) and its rerun recording.

The fast test assembles one leg on a table top that starts upside down (about 15 s on a
2-core CPU); the whole demo plan runs under ``-m slow`` and in ``bench/execute.py``.
"""

import json
import math
import shutil

import numpy as np
import pytest

pytest.importorskip("pybullet")
pytest.importorskip("toppra")
pytest.importorskip("airo_models")
pytest.importorskip("ur_analytic_ik")

from foonkit.compile import compile_plan  # noqa: E402
from foonkit.compile.assembly import read_final_state  # noqa: E402
from foonkit.geometry import pose_error, relative_pose  # noqa: E402
from foonkit.io.furniture import load_furniture  # noqa: E402
from foonkit.plugins import executor, run_program  # noqa: E402
from foonkit.resources import example, furniture_dir  # noqa: E402
from foonkit.schema.plan import Plan  # noqa: E402

PLAN = example("ikea/demo") / "plan.json"
FURNITURE = furniture_dir("side_table")


def cell_folder(tmp_path, change) -> object:
    """A copy of the side table's folder with ``change(scene_dict)`` applied to its scene."""
    folder = tmp_path / "cell"
    shutil.copytree(FURNITURE, folder)
    scene = json.loads((folder / "scene.json").read_text())
    change(scene)
    (folder / "scene.json").write_text(json.dumps(scene))
    return folder / "scene.json"


def upside_down(scene) -> None:
    top = next(p for p in scene["parts"] if p["id"] == "table_top")
    top["placement_range"]["base_quaternion"] = [1.0, 0.0, 0.0, 0.0]  # turned over about x


def sub_plan(unit_ids) -> Plan:
    """The demo plan's units ``unit_ids`` with the objects and actions they use; the align
    of leg#3 (a3) carries its assembled pose (the tighten's) when the tighten is left out."""
    data = json.loads(PLAN.read_text())
    target = next(a for a in data["actions"] if a["id"] == "a5")["params"]["target_pose"]
    next(a for a in data["actions"] if a["id"] == "a3")["params"]["target_pose"] = target
    units = [u for u in data["units"] if u["id"] in unit_ids]
    actions = {u["action"] for u in units}
    objects = {o["object"] for u in units for o in u["inputs"] + u["outputs"]}
    data["units"] = units
    data["actions"] = [a for a in data["actions"] if a["id"] in actions]
    data["objects"] = [o for o in data["objects"] if o["id"] in objects]
    return Plan.model_validate(data)


@pytest.fixture(scope="module")
def one_leg(tmp_path_factory):
    """Pick up, align, spin and tighten leg#3 on a top that starts upside down."""
    tmp = tmp_path_factory.mktemp("leg")
    scene = cell_folder(tmp, upside_down)
    program = compile_plan(sub_plan({"u2", "u3", "u4", "u5"}), scene)
    backend = executor("pybullet", seed=1)
    trace = run_program(backend, program, seed=1)
    return trace, backend, program


def test_one_leg_is_screwed_in_end_to_end(one_leg):
    trace, backend, _ = one_leg
    assert [u.status for u in trace.units] == ["success"] * 4, trace.message
    furniture = load_furniture(FURNITURE)
    final = {k: np.asarray(v) for k, v in backend._final.items()}
    leg = furniture.part("leg#3")
    position, rotation = pose_error(
        relative_pose(final["table_top"], final["leg#3"]), leg.T_top_part
    )
    assert position < 0.01 and rotation < math.radians(5)
    result = next(p for p in trace.parts if p.part == "leg#3")
    assert result.ok and math.isclose(result.position_error, position, abs_tol=1e-5)
    assert "simulation with noise" in trace.pose_source


def test_parts_never_move_unless_held_or_fixed(one_leg):
    _, backend, _ = one_leg
    initial, final = backend.initial, backend._final
    for part in ("table_top", "leg#1", "leg#2", "leg#4"):
        assert np.array_equal(initial[part], final[part]), part
    assert not np.allclose(initial["leg#3"], final["leg#3"])


def test_the_trace_records_each_motion(one_leg):
    trace, _, _ = one_leg
    spin = trace.units[2]
    kinds = [p.kind for p in spin.primitives]
    assert kinds.count("screw") >= 2 and kinds.count("grasp") >= 2  # a regrasp between turns
    moved = [p for u in trace.units for p in u.primitives if p.duration]
    assert moved and all(p.planning_time is not None and p.path_length >= 0 for p in moved)
    worst = max(p.tracking_error for p in moved)
    assert worst < 0.05, [(p.kind, p.tracking_error) for p in moved]
    screws = [p for p in spin.primitives if p.kind == "screw"]
    assert all(abs(p.extra["wrist"]) <= 2 * math.pi for p in screws)


def test_a_grasp_holds_only_when_both_fingers_touch(tmp_path):
    from foonkit.executors.pybullet.skills import PrimitiveFailed

    scene = cell_folder(tmp_path, upside_down)
    program = compile_plan(sub_plan({"u2"}), scene)
    backend = executor("pybullet", seed=0)
    backend.setup(program)
    try:
        before = backend.cell.true_poses()
        with pytest.raises(PrimitiveFailed, match="neither finger touches leg#3"):
            backend.skills.close_on("leg#3")  # the gripper is nowhere near it
        assert backend.cell.held == {}
        after = backend.cell.true_poses()
        assert all(np.array_equal(before[k], after[k]) for k in before)
        # the setup camera renders the cell as RGB-D (what a pose estimator would be given)
        rgb, depth = backend._render()
        assert rgb.shape == (480, 640, 3) and depth.shape == (480, 640)
        assert 0.2 * depth.size < np.count_nonzero(depth)  # the bench, the parts, the robot
        # the table top's centre, projected with the camera's intrinsics, is at its depth
        camera = backend.program_camera.intrinsics
        top = np.linalg.inv(backend.T_world_camera) @ backend.cell.poses["table_top"]
        x, y, z = top[:3, 3]
        u, v = camera.fx * x / z + camera.cx, camera.fy * y / z + camera.cy
        assert abs(depth[int(round(v)), int(round(u))] - z) < 0.07  # its upper face, seen aslant
    finally:
        backend.teardown()


def _strip_times(data):
    if isinstance(data, dict):
        return {
            k: _strip_times(v)
            for k, v in data.items()
            if k not in ("planning_time", "wall_time", "cpu_seconds")
        }
    if isinstance(data, list):
        return [_strip_times(v) for v in data]
    return data


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """Leg#3 picked up and aligned (u2, u3) with seed 5 twice: through ``run_program``, and
    through ``foonkit execute --record``. Returns (plain trace, out folder, scene)."""
    from foonkit.cli import main

    tmp = tmp_path_factory.mktemp("record")
    scene = cell_folder(tmp, upside_down)
    plan = sub_plan({"u2", "u3"})
    plain = run_program(executor("pybullet", seed=5), compile_plan(plan, scene), seed=5)
    plan_path = tmp / "plan.json"
    plan_path.write_text(json.dumps(plan.model_dump(mode="json")))
    out = tmp / "out"
    args = ["execute", plan_path, "--scene", scene, "--seed", "5", "-o", out / "trace.json"]
    # exit 1: the units succeed, but three legs are not in the top, so the table is not done
    assert main([str(a) for a in args + ["--record", out / "rec"]]) == 1
    return plain, out, plan_path


def test_the_same_seed_gives_the_same_trace_recorded_or_not(recorded):
    plain, out, _ = recorded
    assert plain.units[-1].status == "success", plain.message
    recorded_trace = json.loads((out / "trace.json").read_text())
    expected = plain.model_dump(mode="json", exclude_none=True)
    for data in (recorded_trace, expected):
        data.pop("program", None), data.pop("final_state", None)
    assert _strip_times(recorded_trace) == _strip_times(expected)


def test_the_record_holds_samples_units_and_snapshots(recorded):
    import jsonschema
    from PIL import Image

    from foonkit.check.load import load_document
    from foonkit.resources import schemas_dir

    _, out, _ = recorded
    record = out / "rec"
    data = json.loads((record / "motion.json").read_text())
    jsonschema.validate(data, json.loads((schemas_dir() / "motion.schema.json").read_text()))
    motion = load_document(record / "motion.json", "motion")
    assert motion.rate == 24.0 and motion.robot.urdf == "robot.urdf"
    times = np.array([s.t for s in motion.samples])
    assert np.allclose(np.diff(times)[:-1], 1 / 24, atol=2e-6) and times[-1] == motion.duration
    assert [(u.unit, u.status, u.part) for u in motion.units] == [
        ("u2", "success", "leg#3"),
        ("u3", "success", "leg#3"),
    ]
    u2, u3 = motion.units
    assert 0 == u2.start < u2.end == u3.start < u3.end == motion.duration
    # the leg is in the gripper from its grasp in u2 to its release in u3
    held = [s.t for s in motion.samples if s.grasped == "leg#3"]
    assert held and u2.start < held[0] < u2.end < held[-1] < u3.end
    # parts that never move are only in the first sample; the held leg moves with the gripper
    assert all("leg#1" not in s.parts for s in motion.samples[1:])
    assert sum("leg#3" in s.parts for s in motion.samples) > len(held) * 0.9
    # the last pose of every part is the one final_state.json holds
    final = read_final_state(out / "final_state.json")
    for part in final:
        last = next(s.parts[part] for s in reversed(motion.samples) if part in s.parts)
        assert np.allclose(last[:3], final[part][:3, 3], atol=2e-6), part
        quat = final_state_quaternion(out / "final_state.json", part)
        assert np.allclose(last[3:], quat, atol=2e-6) or np.allclose(last[3:], -quat, atol=2e-6)
    # a setup camera snapshot before the first unit and at the end of every unit
    names = [motion.start_snapshot] + [u.snapshot for u in motion.units]
    assert names == ["snapshots/start.png", "snapshots/u2.png", "snapshots/u3.png"]
    first, last = (np.asarray(Image.open(record / n)) for n in (names[0], names[-1]))
    assert first.shape == (480, 640, 3) and np.abs(first.astype(int) - last).sum() > 0
    # the URDF beside it names every recorded joint and no collision geometry
    urdf = (record / "robot.urdf").read_text()
    assert all(f'joint name="{j}"' in urdf for j in motion.robot.joints)
    assert "<collision" not in urdf and "package://airo_models/" in urdf


def final_state_quaternion(path, part) -> np.ndarray:
    return np.array(json.loads(path.read_text())["parts"][part]["quaternion"])


def test_view_writes_the_execution_with_robot_parts_and_units(recorded, cli, tmp_path):
    from rerun.chunk import RrdReader

    _, out, plan_path = recorded
    rrd = tmp_path / "execution.rrd"
    res = cli("view", plan_path, out / "trace.json", out / "rec", "-o", rrd)
    # the cell's furniture is outside the record's folder: read only when the user allows it
    assert res.code == 2 and "--allow-outside-files" in res.err, res
    res = cli(
        "view", plan_path, out / "trace.json", out / "rec", "-o", rrd, "--allow-outside-files"
    )
    assert res.code == 0, res
    assert "motion of" in res.out and "2 units" in res.out
    store = RrdReader(str(rrd)).store()
    paths = set(store.schema().entity_paths())
    links = {p.split("/")[-2] for p in paths if "/visual_geometries/" in p}
    assert {"shoulder_link", "wrist_3_link", "gripper_left_inner_finger_pad"} <= links
    assert {"/execution/parts/leg\\#3", "/execution/parts/table_top", "/plan"} <= paths
    texts, plan_rows = [], 0
    for chunk in store.stream():
        batch = chunk.to_record_batch()
        if str(chunk.entity_path) == "/execution/units":
            texts += [t[0] for t in batch.column("TextLog:text").to_pylist()]
        if str(chunk.entity_path) == "/plan" and "GraphNodes:colors" in batch.schema.names:
            plan_rows += batch.num_rows  # the plan's colours change as units run
    assert texts == [
        "u2 pick_up leg#3: started",
        "u2 pick_up leg#3: success",
        "u3 align leg#3: started",
        "u3 align leg#3: success",
    ]
    assert plan_rows == 5


def test_a_record_whose_robot_meshes_are_missing_is_refused(recorded, cli, tmp_path):
    _, out, _ = recorded
    record = tmp_path / "rec"
    shutil.copytree(out / "rec", record)
    urdf = record / "robot.urdf"
    urdf.write_text(urdf.read_text().replace("package://airo_models/", "package://no_such_pkg/"))
    res = cli("view", record, "-o", tmp_path / "x.rrd")
    assert res.code == 2 and "no_such_pkg" in res.err and len(res.err.strip().splitlines()) == 1
    assert not (tmp_path / "x.rrd").exists()


def test_an_unreachable_target_names_the_unit_and_the_pose(cli, tmp_path):
    def far_robot(scene):
        upside_down(scene)
        scene["robot"]["base_pose"]["position"] = [0.0, 1.6, 0.0]

    scene = cell_folder(tmp_path, far_robot)
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps(sub_plan({"u2", "u3"}).model_dump(mode="json")))
    out = tmp_path / "trace.json"
    res = cli("execute", plan, "--sim", "pybullet", "--scene", scene, "-o", out)
    assert res.code == 1, res
    assert "u2" in res.err and "leg#3" in res.err and "at (" in res.err
    trace = json.loads(out.read_text())
    assert trace["units"][0]["status"] == "failure" and trace["units"][1]["status"] == "invalid"


def test_pybullet_options_are_checked(cli, tmp_path):
    res = cli("execute", PLAN, "--pose-noise", "lots", "-o", tmp_path / "t.json")
    assert res.code == 2 and "--pose-noise" in res.err
    res = cli("execute", PLAN, "--planner", "prm", "-o", tmp_path / "t.json")
    assert res.code == 2 and "planner" in res.err and "rrtconnect" in res.err
    res = cli("execute", PLAN, "--pose-source", "camera", "-o", tmp_path / "t.json")
    assert res.code == 2 and "pose source" in res.err and "estimator" in res.err
    assert len(res.err.strip().splitlines()) == 1
    (tmp_path / "file").write_text("")
    res = cli("execute", PLAN, "--record", tmp_path / "file", "-o", tmp_path / "t.json")
    assert res.code == 2 and "folder" in res.err and len(res.err.strip().splitlines()) == 1
    assert not (tmp_path / "t.json").exists()


@pytest.mark.slow
def test_the_demo_plan_assembles_the_side_table(cli, tmp_path):
    out = tmp_path / "trace.json"
    res = cli("execute", PLAN, "--sim", "pybullet", "--seed", "0", "-o", out)
    assert res.code == 0, res
    final = read_final_state(tmp_path / "final_state.json")
    furniture = load_furniture(FURNITURE)
    for leg in furniture.legs:
        position, rotation = pose_error(
            relative_pose(final["table_top"], final[leg.id]), leg.T_top_part
        )
        assert position < 0.01 and rotation < math.radians(5), leg.id
    assert final["table_top"][2, 2] > 0.99  # standing on its legs again


@pytest.mark.slow
def test_the_demo_plan_assembles_the_side_table_with_the_estimator(cli, tmp_path):
    pytest.importorskip("torch")
    out = tmp_path / "trace.json"
    res = cli(
        "execute", PLAN, "--sim", "pybullet", "--seed", "2", "--pose-source", "estimator",
        "-o", out,
    )  # fmt: skip
    assert res.code == 0, res
    trace = json.loads(out.read_text())
    assert "estimated on the setup camera" in trace["pose_source"]
    counts = trace["extra"]["observations"]
    assert counts["images"] > 10 and sum(counts["legs_along_axis"].values()) > 0
    final = read_final_state(tmp_path / "final_state.json")
    for leg in load_furniture(FURNITURE).legs:
        position, rotation = pose_error(
            relative_pose(final["table_top"], final[leg.id]), leg.T_top_part
        )
        assert position < 0.005 and rotation < math.radians(3), leg.id
